// A recorded-request harness for value-level server tests: each exchange with an in-process
// server is kept whole (request and answer) so that a test can compare the answer field by
// field with the core's own values for the same run, and a golden test can compare it with a
// recorded answer. Loopback only.
#pragma once

#include <httplib.h>

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "codec.hpp"
#include "sim.hpp"

namespace quadlab::testrec {

struct Exchange {
  std::string method, path, body;  // what was sent
  int status{-1};                  // what came back (-1: no answer)
  std::string content_type, response;
  Json json() const { return Json::parse(response, nullptr, false); }
};

inline Exchange Send(int port, std::string method, std::string path, std::string body = "") {
  Exchange x;
  x.method = std::move(method);
  x.path = std::move(path);
  x.body = std::move(body);
  httplib::Client cli("127.0.0.1", port);
  cli.set_read_timeout(60, 0);
  auto r = [&] {
    if (x.method == "POST") return cli.Post(x.path.c_str(), x.body, "application/json");
    if (x.method == "PATCH") return cli.Patch(x.path.c_str(), x.body, "application/json");
    if (x.method == "DELETE") return cli.Delete(x.path.c_str());
    return cli.Get(x.path.c_str());
  }();
  if (r) {
    x.status = r->status;
    x.content_type = r->get_header_value("Content-Type");
    x.response = r->body;
  }
  return x;
}

// ---------------------------------------------------------------- the core's values, by name

/// Every series column, named and read from the Sample's fields here, independently of the
/// core's own column table (src/sim.cpp) and of the codec: a swap in either shows up.
struct Field {
  const char* name;
  double (*get)(const Sample&);
};
#define QL_F(n, e)                                  \
  Field {                                           \
    n, +[](const Sample& s) -> double { return e; } \
  }
#define QL_AX(p, i)                                                             \
  QL_F(p "_td_x1", s.axis[i].td_x1), QL_F(p "_td_x2", s.axis[i].td_x2),         \
      QL_F(p "_eso_z1", s.axis[i].eso_z1), QL_F(p "_eso_z2", s.axis[i].eso_z2), \
      QL_F(p "_eso_z3", s.axis[i].eso_z3), QL_F(p "_u0", s.axis[i].u0),         \
      QL_F(p "_f_true", s.f_true[i])
inline const std::vector<Field>& SampleFields() {
  static const std::vector<Field> f = {QL_F("t", s.t),
                                       QL_F("x", s.s.x),
                                       QL_F("y", s.s.y),
                                       QL_F("z", s.s.z),
                                       QL_F("vx", s.s.vx),
                                       QL_F("vy", s.s.vy),
                                       QL_F("vz", s.s.vz),
                                       QL_F("roll", s.s.roll),
                                       QL_F("pitch", s.s.pitch),
                                       QL_F("yaw", s.s.yaw),
                                       QL_F("p", s.s.p),
                                       QL_F("q", s.s.q),
                                       QL_F("r", s.s.r),
                                       QL_F("x_ref", s.x_ref),
                                       QL_F("y_ref", s.y_ref),
                                       QL_F("z_ref", s.z_ref),
                                       QL_F("roll_ref", s.roll_ref),
                                       QL_F("pitch_ref", s.pitch_ref),
                                       QL_F("yaw_ref", s.yaw_ref),
                                       QL_F("u1", s.u.u1),
                                       QL_F("u2", s.u.u2),
                                       QL_F("u3", s.u.u3),
                                       QL_F("u4", s.u.u4),
                                       QL_F("dist_x", s.d.x),
                                       QL_F("dist_y", s.d.y),
                                       QL_F("dist_z", s.d.z),
                                       QL_F("dist_roll", s.d.roll),
                                       QL_F("dist_pitch", s.d.pitch),
                                       QL_F("dist_yaw", s.d.yaw),
                                       QL_AX("roll", 0),
                                       QL_AX("pitch", 1),
                                       QL_AX("yaw", 2)};
  return f;
}
#undef QL_AX
#undef QL_F

/// The metrics of one axis, by their wire names.
struct MetricField {
  const char* name;
  double AxisMetrics::*member;
};
inline const std::vector<MetricField>& MetricFields() {
  static const std::vector<MetricField> f = {
      {"rise_time", &AxisMetrics::rise_time},
      {"settling_time", &AxisMetrics::settling_time},
      {"overshoot", &AxisMetrics::overshoot},
      {"steady_state_error", &AxisMetrics::steady_state_error},
      {"iae", &AxisMetrics::iae},
      {"ise", &AxisMetrics::ise},
      {"itae", &AxisMetrics::itae},
      {"effort", &AxisMetrics::effort},
      {"tv", &AxisMetrics::tv},
      {"peak_deviation", &AxisMetrics::peak_deviation},
      {"recovery_time", &AxisMetrics::recovery_time},
      {"peak_error", &AxisMetrics::peak_error},
      {"error_recovery_time", &AxisMetrics::error_recovery_time},
      {"onset_peak_deviation", &AxisMetrics::onset_peak_deviation},
      {"onset_recovery_time", &AxisMetrics::onset_recovery_time},
      {"segment_start", &AxisMetrics::segment_start},
      {"disturbance_onset", &AxisMetrics::disturbance_onset}};
  return f;
}
inline constexpr const char* kAxes[6] = {"x", "y", "z", "roll", "pitch", "yaw"};

/// Empty if the JSON value is exactly `want` (null for a non-finite value); else what differs.
inline std::string Differs(const Json& got, double want) {
  if (!std::isfinite(want)) return got.is_null() ? "" : "want null, got " + got.dump();
  if (!got.is_number()) return "want " + std::to_string(want) + ", got " + got.dump();
  const double g = got.get<double>();
  if (g == want) return "";
  std::ostringstream o;
  o.precision(17);
  o << "want " << want << ", got " << g;
  return o.str();
}

/// Compares a {"x":{...},...,"yaw":{...}} metrics object with the core's, name by name.
/// Returns the number of mismatches (each reported through `report`).
template <class Report>
int CompareMetrics(const Json& j, const std::array<AxisMetrics, 6>& m, Report report) {
  int bad = 0;
  for (int a = 0; a < 6; ++a)
    for (const MetricField& f : MetricFields()) {
      const Json& v = j.contains(kAxes[a]) && j[kAxes[a]].contains(f.name) ? j[kAxes[a]][f.name]
                                                                           : Json("missing");
      const std::string d = Differs(v, m[a].*f.member);
      if (!d.empty()) ++bad, report(std::string(kAxes[a]) + "." + f.name + ": " + d);
    }
  return bad;
}

/// Parses one CSV line (no quoting: QuadLab's CSV has none).
inline std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

/// A CSV cell as a number (NaN for an empty cell).
inline double CsvValue(const std::string& cell) {
  if (cell.empty()) return std::nan("");
  return std::strtod(cell.c_str(), nullptr);
}

}  // namespace quadlab::testrec
