// `quadlab run`: each flag's occurrences as its field of the request (the body of POST
// /api/simulate, SimulateField::Form), and the decoder's errors back in the words of the
// command line (cli_run_support.hpp).
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>

#include "cli_run_support.hpp"
#include "format.hpp"

namespace quadlab::run_cli {

namespace {

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

using Form = SimulateField::Form;

/// "K=V" split at the first '='; a usage error naming `flag` and `expected` otherwise.
std::pair<std::string, std::string> KeyValue(const std::string& flag, const std::string& kv,
                                             const char* expected) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos)
    throw UsageError(flag + ": expected " + expected + ", got '" + kv + "'");
  return {kv.substr(0, eq), kv.substr(eq + 1)};
}

/// The flag that set the field an error names ("sweep.uncertainty.mass" -> --uncertainty),
/// or "" when no single flag did.
std::string FlagOf(const ApiError& e) {
  const std::string& f = e.field;
  if (e.code == "invalid_params") return f.rfind("sweep.param_sets", 0) == 0 ? "--sweep" : "--set";
  if (f == "sweep") return "--sweep/--seeds";
  const SimulateField* best = nullptr;
  for (const SimulateField& d : SimulateFields()) {
    if (d.flag.empty() || f.compare(0, d.json.size(), d.json) != 0) continue;
    const char next = f.size() > d.json.size() ? f[d.json.size()] : '\0';
    if ((next == '\0' || next == '.' || next == '[') &&
        (!best || d.json.size() > best->json.size()))
      best = &d;
  }
  return best ? std::string(best->flag) : std::string();
}

}  // namespace

/// A finite number, the whole of `s`; else a usage error naming `what`.
double ParseNumber(const std::string& what, const std::string& s) {
  std::size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(s, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  if (pos != s.size() || s.empty() || !std::isfinite(v))
    throw UsageError(what + ": '" + s + "' is not a finite number");
  return v;
}

/// doc[path] for a dotted path ("sweep.seeds" -> doc["sweep"]["seeds"]).
Json& At(Json& doc, std::string_view path) {
  Json* j = &doc;
  for (std::size_t start = 0;;) {
    const std::size_t dot = path.find('.', start);
    j = &(*j)[std::string(path.substr(start, dot - start))];
    if (dot == std::string_view::npos) return *j;
    start = dot + 1;
  }
}

/// The JSON value of one field from its flag's occurrences (SimulateField::Form).
Json FieldValue(const SimulateField& f, const std::vector<std::string>& given) {
  const std::string flag(f.flag);
  const std::string& last = given.back();
  switch (f.form) {
    case Form::kString:
      return last;
    case Form::kNumber:
      return ParseNumber(flag, last);
    case Form::kInteger: {
      // Digits: an exact unsigned integer; anything else numeric goes to the decoder, which
      // names the range (or "must be an integer").
      std::uint64_t u = 0;
      const auto [p, ec] = std::from_chars(last.data(), last.data() + last.size(), u);
      if (!last.empty() && ec == std::errc() && p == last.data() + last.size()) return u;
      char* end = nullptr;
      const double v = std::strtod(last.c_str(), &end);
      if (last.empty() || *end != '\0' || !std::isfinite(v))
        throw UsageError(flag + ": '" + last + "' is not an integer");
      return v;
    }
    case Form::kList: {
      Json a = Json::array();
      for (const std::string& item : Split(last, ',')) a.push_back(item);
      return a;
    }
    case Form::kKeyValue: {
      Json o = Json::object();
      for (const std::string& kv : given) {
        const auto [k, v] = KeyValue(flag, kv, "KEY=VALUE");
        o[k] = ParseNumber(flag + " " + k, v);
      }
      return o;
    }
    case Form::kJson: {
      Json a = Json::array();
      for (const std::string& text : given) {
        auto j = ParseJsonBody(text);
        if (!j) throw UsageError(flag + ": " + j.error().message);
        a.push_back(j.value());
      }
      return a;
    }
    case Form::kGrid: {
      // The Cartesian product; each later flag varies slowest.
      std::vector<Json> grid{Json::object()};
      for (const std::string& kv : given) {
        const auto [key, values] = KeyValue(flag, kv, "KEY=V1,V2,...");
        std::vector<Json> next;
        for (const std::string& v : Split(values, ','))
          for (Json p : grid) {
            p[key] = ParseNumber(flag + " " + key, v);
            next.push_back(std::move(p));
          }
        if (next.empty()) throw UsageError(flag + " " + key + ": no values");
        grid = std::move(next);
      }
      return grid;
    }
    case Form::kWidths: {
      Json o = Json::object();
      for (const std::string& kv : Split(last, ',')) {
        const auto [k, v] = KeyValue(flag, kv, "NAME=WIDTH");
        o[k] = ParseNumber(flag + " " + k, v);
      }
      return o;
    }
    case Form::kSwitch:
      return true;
    case Form::kNone:
      break;
  }
  return nullptr;
}

/// A decoder's or runner's error in the words of the command line.
UsageError AsUsageError(const ApiError& e) {
  std::string msg = e.message;
  if (!e.errors.empty()) {  // invalid_params: every parameter's own message
    msg.clear();
    for (const ApiError& pe : e.errors) msg += (msg.empty() ? "" : "; ") + pe.message;
    msg += " (nothing applied)";
  }
  const std::string flag = FlagOf(e);
  return UsageError(flag.empty() ? msg : flag + ": " + msg);
}

/// The range of a field for its usage line, with the command line's limits ("" when the
/// request's other fields set it, and for a field without one: a name, a list, a switch).
std::string RangeText(const SimulateField& f, const DecodeLimits& lim) {
  double lo = f.lo, hi = f.hi;
  if (lo == 0 && hi == 0) return "";
  if (f.json == "duration") hi = lim.max_batch_duration;
  if (f.json == "sweep.seeds") hi = static_cast<double>(lim.max_sweep_members);
  if (f.json == "seed" || !std::isfinite(lo) || !std::isfinite(hi)) return "";
  return " (in [" + FormatG(lo, 6) + ", " + FormatG(hi, 6) + "])";
}

}  // namespace quadlab::run_cli
