#include "codec.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <regex>
#include <set>

#include "simulate_fields.hpp"  // SimulateFields: the ranges of the batch request
#include "sweep.hpp"            // SweepSteps

namespace quadlab {

namespace {

constexpr double kMaxExactInteger = 9007199254740992.0;  // 2^53

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += ", ";
    out += v[i];
  }
  return out;
}

/// "a, b, c" of a list of ids (the enum <-> string tables).
template <class List>
std::string JoinIds(const List& ids) {
  std::string out;
  for (const auto& id : ids) {
    if (!out.empty()) out += ", ";
    out += std::string(id);
  }
  return out;
}

std::string FieldPath(std::string_view path, std::string_view key) {
  if (path.empty()) return std::string(key);
  std::string out(path);
  out += '.';
  out += key;
  return out;
}

std::string FormatRange(double lo, double hi) {
  std::string s = "[";
  AppendJsonNumber(s, lo);
  s += ", ";
  AppendJsonNumber(s, hi);
  s += "]";
  return s;
}

ApiError BadType(const std::string& field, std::string_view what) {
  return MakeError(400, "bad_type", field + " must be " + std::string(what), field);
}

ApiError OutOfRange(const std::string& field, double lo, double hi) {
  return MakeError(422, "out_of_range", field + " must be in " + FormatRange(lo, hi), field);
}

/// 400 unless every key of the object `j` is in `allowed`.
std::optional<ApiError> CheckKeys(const Json& j, std::string_view path,
                                  std::initializer_list<std::string_view> allowed) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (auto a : allowed) known = known || it.key() == a;
    if (!known) {
      std::vector<std::string> names(allowed.begin(), allowed.end());
      const std::string f = FieldPath(path, it.key());
      return MakeError(400, "bad_request",
                       "unknown field '" + f + "' (allowed: " + Join(names) + ")", f);
    }
  }
  return std::nullopt;
}

/// Reads an optional number in [lo, hi]. Absent (or null when null_is_absent) leaves `out`.
std::optional<ApiError> ReadNumber(const Json& j, std::string_view path, const char* key, double lo,
                                   double hi, std::optional<double>& out,
                                   bool null_is_absent = false) {
  auto it = j.find(key);
  if (it == j.end()) return std::nullopt;
  const std::string f = FieldPath(path, key);
  if (it->is_null() && null_is_absent) return std::nullopt;
  if (!it->is_number()) return BadType(f, "a number");
  const double v = it->get<double>();
  if (!std::isfinite(v)) return MakeError(422, "not_finite", f + " must be finite", f);
  if (v < lo || v > hi) return OutOfRange(f, lo, hi);
  out = v;
  return std::nullopt;
}

/// Reads an optional non-negative integer <= hi (an integral float up to 2^53 is accepted).
std::optional<ApiError> ReadUnsigned(const Json& j, std::string_view path, const char* key,
                                     std::uint64_t lo, std::uint64_t hi,
                                     std::optional<std::uint64_t>& out) {
  auto it = j.find(key);
  if (it == j.end()) return std::nullopt;
  const std::string f = FieldPath(path, key);
  if (!it->is_number()) return BadType(f, "an integer");
  std::uint64_t v = 0;
  if (it->is_number_unsigned()) {
    v = it->get<std::uint64_t>();
  } else if (it->is_number_integer()) {
    const auto s = it->get<std::int64_t>();
    if (s < 0) return OutOfRange(f, static_cast<double>(lo), static_cast<double>(hi));
    v = static_cast<std::uint64_t>(s);
  } else {
    const double d = it->get<double>();
    if (!std::isfinite(d) || d != std::floor(d) || std::fabs(d) > kMaxExactInteger)
      return MakeError(422, "not_integer", f + " must be an integer", f);
    if (d < 0) return OutOfRange(f, static_cast<double>(lo), static_cast<double>(hi));
    v = static_cast<std::uint64_t>(d);
  }
  if (v < lo || v > hi) return OutOfRange(f, static_cast<double>(lo), static_cast<double>(hi));
  out = v;
  return std::nullopt;
}

std::optional<ApiError> ReadString(const Json& j, std::string_view path, const char* key,
                                   std::optional<std::string>& out) {
  auto it = j.find(key);
  if (it == j.end()) return std::nullopt;
  const std::string f = FieldPath(path, key);
  if (!it->is_string()) return BadType(f, "a string");
  out = it->get<std::string>();
  return std::nullopt;
}

std::optional<ApiError> ReadBool(const Json& j, std::string_view path, const char* key,
                                 std::optional<bool>& out) {
  auto it = j.find(key);
  if (it == j.end()) return std::nullopt;
  const std::string f = FieldPath(path, key);
  if (!it->is_boolean()) return BadType(f, "true or false");
  out = it->get<bool>();
  return std::nullopt;
}

std::vector<std::string> ScenarioIds() {
  std::vector<std::string> ids;
  for (const auto& s : Scenarios()) ids.push_back(s.id);
  return ids;
}

std::vector<std::string> ControllerIds() {
  std::vector<std::string> ids;
  for (auto k : kAllControllers) ids.emplace_back(ControllerId(k));
  return ids;
}

std::optional<ApiError> CheckScenario(const std::string& id, const std::string& field) {
  if (id.size() > 64 || FindScenario(id) == nullptr) {
    return MakeError(
        422, "invalid",
        "unknown scenario '" + id.substr(0, 64) + "' (one of " + Join(ScenarioIds()) + ")", field);
  }
  return std::nullopt;
}

Result<std::vector<ControllerKind>> DecodeControllers(const Json& j, const std::string& field,
                                                      const DecodeLimits& lim) {
  if (!j.is_array()) return BadType(field, "an array of controller ids");
  if (j.empty()) return MakeError(422, "invalid", field + " must not be empty", field);
  if (j.size() > lim.max_controllers) {
    return MakeError(422, "out_of_range",
                     field + " has more than " + std::to_string(lim.max_controllers) + " entries",
                     field);
  }
  std::vector<ControllerKind> out;
  std::set<ControllerKind> seen;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string f = field + "[" + std::to_string(i) + "]";
    if (!j[i].is_string()) return BadType(f, "a controller id string");
    const auto& s = j[i].get_ref<const std::string&>();
    auto k = ParseControllerId(s);
    if (!k) {
      return MakeError(
          422, "invalid",
          "unknown controller '" + s.substr(0, 64) + "' (one of " + Join(ControllerIds()) + ")", f);
    }
    if (!seen.insert(*k).second)
      return MakeError(422, "invalid", "controller '" + s + "' listed twice", f);
    out.push_back(*k);
  }
  return out;
}

/// Runs `f` and turns any escaping exception into a 400 (decoders must never throw).
template <class T, class F>
Result<T> Guard(F&& f) {
  try {
    return f();
  } catch (const std::exception&) {
    return MakeError(400, "bad_request", "the request could not be decoded");
  } catch (...) {
    return MakeError(400, "bad_request", "the request could not be decoded");
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------

ApiError MakeError(int status, std::string code, std::string message, std::string field) {
  ApiError e;
  e.status = status;
  e.code = std::move(code);
  e.message = std::move(message);
  e.field = std::move(field);
  return e;
}

Json ErrorToJson(const ApiError& e) {
  Json inner = {{"code", e.code}, {"message", e.message}};
  if (!e.field.empty()) inner["field"] = e.field;
  if (!e.errors.empty()) {
    Json list = Json::array();
    for (const auto& d : e.errors) {
      Json item = {{"code", d.code}, {"message", d.message}};
      if (!d.field.empty()) item["field"] = d.field;
      list.push_back(std::move(item));
    }
    inner["errors"] = std::move(list);
  }
  return Json{{"error", std::move(inner)}};
}

std::string EncodeError(const ApiError& e) {
  return ErrorToJson(e).dump(-1, ' ', false, Json::error_handler_t::replace);
}

void AppendJsonNumber(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  AppendCsvNumber(out, v);
}

void AppendCsvNumber(std::string& out, double v) {
  if (!std::isfinite(v)) return;
  if (v == 0) v = 0;  // no "-0"
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

Json Num(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// ---------------------------------------------------------------------------------------------

const std::vector<std::string>& MetricNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const MetricField& f : kMetricFields) v.emplace_back(f.name);
    return v;
  }();
  return names;
}

Json AxisMetricsToJson(const AxisMetrics& m) {
  Json j = Json::object();
  for (const MetricField& f : kMetricFields) j[f.name] = Num(m.*f.member);
  j["segment_start"] = Num(m.segment_start);
  j["disturbance_onset"] = Num(m.disturbance_onset);
  return j;
}

Json MetricsToJson(const std::array<AxisMetrics, 6>& m) {
  Json j = Json::object();
  for (std::size_t a = 0; a < 6; ++a) j[std::string(kAxisNames[a])] = AxisMetricsToJson(m[a]);
  return j;
}

std::string EncodeMetricsJson(const std::array<AxisMetrics, 6>& m) {
  return MetricsToJson(m).dump();
}

BatchMeta MetaOf(const Simulation& sim, double duration) {
  BatchMeta m;
  m.scenario = sim.config().scenario;
  m.duration = duration;
  m.dt = sim.dt();
  m.sample_period = sim.sample_period();
  m.seed = sim.config().seed;
  m.divergence = sim.divergence_reason();
  m.status = sim.status();
  return m;
}

void AddFailureJson(Json& vehicle, const VehicleFailure& f) {
  vehicle["status"] = std::string(VehicleStatusId(f.status));
  vehicle["failure"] = f.failed() ? Json{{"t", Num(f.t)}, {"reason", f.reason}} : Json(nullptr);
}

std::string EncodeSeriesJson(const std::vector<SeriesResult>& runs, const BatchMeta& meta) {
  const auto& cols = SampleColumns();
  std::string out;
  std::size_t cells = 0;
  for (const auto& r : runs) cells += r.samples.size();
  out.reserve(512 + cells * cols.size() * 12);
  Json head = {{"scenario", meta.scenario},
               {"duration", Num(meta.duration)},
               {"dt", Num(meta.dt)},
               {"sample_period", Num(meta.sample_period)},
               {"seed", meta.seed},
               {"status", std::string(RunStatusId(meta.status))},
               {"reason", meta.divergence.empty() ? Json(nullptr) : Json(meta.divergence)},
               {"columns", cols}};
  // Write the head object without its closing brace, then the (large) vehicles array by hand.
  std::string h = head.dump(-1, ' ', false, Json::error_handler_t::replace);
  h.pop_back();
  out += h;
  out += ",\"vehicles\":[";
  for (std::size_t v = 0; v < runs.size(); ++v) {
    const auto& r = runs[v];
    if (v) out += ',';
    out += "{\"controller\":\"";
    out += ControllerId(r.kind);
    out += "\",";
    {
      Json f = Json::object();
      AddFailureJson(f, r.failure);
      std::string fs = f.dump(-1, ' ', false, Json::error_handler_t::replace);
      out.append(fs, 1, fs.size() - 2);  // "status":...,"failure":...
    }
    out += ",\"series\":{";
    for (std::size_t c = 0; c < cols.size(); ++c) {
      if (c) out += ',';
      out += '"';
      out += cols[c];
      out += "\":[";
      for (std::size_t i = 0; i < r.samples.size(); ++i) {
        if (i) out += ',';
        AppendJsonNumber(out, SampleValue(r.samples[i], c));
      }
      out += ']';
    }
    out += "},\"metrics\":";
    out += MetricsToJson(r.metrics).dump();
    out += '}';
  }
  out += "]}";
  return out;
}

std::string EncodeSeriesCsv(const std::vector<SeriesResult>& runs) {
  const auto& cols = SampleColumns();
  std::string out;
  std::size_t rows = 0;
  for (const auto& r : runs) rows += r.samples.size();
  out.reserve(256 + rows * cols.size() * 12);
  for (std::size_t c = 0; c < cols.size(); ++c) {
    if (c) out += ',';
    out += cols[c];
    if (c == 0) out += ",controller";
  }
  out += ",status,reason\n";
  for (const auto& r : runs) {
    const std::string_view id = ControllerId(r.kind);
    for (const auto& s : r.samples) {
      for (std::size_t c = 0; c < cols.size(); ++c) {
        if (c) out += ',';
        AppendCsvNumber(out, SampleValue(s, c));
        if (c == 0) {
          out += ',';
          out += id;
        }
      }
      out += ",,\n";
    }
    if (r.failure.failed()) {  // the closing row: when and why this vehicle's columns end
      AppendCsvNumber(out, r.failure.t);
      out += ',';
      out += id;
      out.append(cols.size() - 1, ',');
      out += ',';
      out += VehicleStatusId(r.failure.status);
      out += ",\"";
      for (char ch : r.failure.reason) {
        if (ch == '"') out += '"';  // RFC 4180 quoting
        out += ch;
      }
      out += "\"\n";
    }
  }
  return out;
}

Json SamplesToJson(ControllerKind kind, const std::vector<Sample>& samples) {
  const auto& cols = SampleColumns();
  Json j = Json::object();
  j["controller"] = std::string(ControllerId(kind));
  for (std::size_t c = 0; c < cols.size(); ++c) {
    Json col = Json::array();
    for (const auto& s : samples) col.push_back(Num(SampleValue(s, c)));
    j[cols[c]] = std::move(col);
  }
  return j;
}

// ---------------------------------------------------------------------------------------------

std::string_view StatusId(SessionStatus s) {
  switch (s) {
    case SessionStatus::kRunning:
      return "running";
    case SessionStatus::kPaused:
      return "paused";
    case SessionStatus::kDiverged:
      return "diverged";
    case SessionStatus::kPartial:
      return "partial";
  }
  return "running";
}

namespace {
Json StateToJson(const State& s) {
  return Json{{"x", Num(s.x)},       {"y", Num(s.y)},         {"z", Num(s.z)},
              {"vx", Num(s.vx)},     {"vy", Num(s.vy)},       {"vz", Num(s.vz)},
              {"roll", Num(s.roll)}, {"pitch", Num(s.pitch)}, {"yaw", Num(s.yaw)},
              {"p", Num(s.p)},       {"q", Num(s.q)},         {"r", Num(s.r)}};
}

Json ReferenceTrajectoryToJson(const ReferenceTrajectory& r) {
  static const char* kinds[] = {"setpoint", "circle", "figure-eight"};
  const int k = static_cast<int>(r.kind);
  return Json{{"kind", (k >= 0 && k < 3) ? kinds[k] : "setpoint"},
              {"x", Num(r.x)},
              {"y", Num(r.y)},
              {"z", Num(r.z)},
              {"yaw", Num(r.yaw)},
              {"radius", Num(r.radius)},
              {"period", Num(r.period)},
              {"start", Num(r.start)}};
}
}  // namespace

Json ReferenceToJson(const Reference& r) {
  return Json{{"x", Num(r.x)}, {"y", Num(r.y)}, {"z", Num(r.z)}, {"yaw", Num(r.yaw)}};
}

Json DisturbanceSpecToJson(const DisturbanceSpec& s) {
  return Json{{"kind", std::string(DisturbanceKindId(s.kind))},
              {"channel", std::string(ChannelId(s.channel))},
              {"magnitude", Num(s.magnitude)},
              {"start", Num(s.start)},
              {"duration", Num(s.duration)},
              {"frequency", Num(s.frequency)},
              {"sample_time", Num(s.sample_time)},
              {"tau", Num(s.tau)}};
}

Json DisturbancesToJson(const Simulation& sim) {
  const double t = sim.time();
  Json list = Json::array();
  for (const auto& d : sim.disturbances().items()) {
    Json j = DisturbanceSpecToJson(d.spec);
    j["id"] = d.id;
    // An impulse acts in the one step that contains its start: finished right after it.
    const bool one_shot = d.spec.kind == DisturbanceKind::kImpulse;
    const double end = one_shot ? d.spec.start : d.spec.start + d.spec.duration;
    const char* state = t < d.spec.start ? "scheduled"
                        : one_shot       ? (t > d.spec.start ? "finished" : "active")
                        : t < end        ? "active"
                                         : "finished";
    const bool active = std::string_view(state) == "active";
    j["active"] = active;
    j["state"] = state;
    j["end"] = std::isfinite(end) ? Num(end) : Json(nullptr);
    j["remaining"] = (active && !one_shot && std::isfinite(end)) ? Num(end - t) : Json(nullptr);
    list.push_back(std::move(j));
  }
  return list;
}

Json FrameToJson(const Simulation& sim, const FrameMeta& meta,
                 const std::vector<std::vector<Sample>>& samples) {
  Json j = Json::object();
  j["session"] = meta.session;
  j["seq"] = meta.seq;
  j["t"] = Num(sim.time());
  j["status"] = std::string(StatusId(meta.status));
  j["reason"] = meta.reason.empty() ? Json(nullptr) : Json(meta.reason);
  j["time_scale"] = Num(meta.time_scale);
  j["rtf"] = Num(meta.rtf);
  j["realtime"] = meta.realtime;
  j["scenario"] = sim.config().scenario;
  j["seed"] = sim.config().seed;
  j["dt"] = Num(sim.dt());
  j["sample_period"] = Num(sim.sample_period());
  j["reference"] = ReferenceToJson(sim.CurrentReference());
  j["reference_path"] = ReferenceTrajectoryToJson(sim.reference());
  Json vehicles = Json::array();
  const auto& vs = sim.vehicles();
  for (std::size_t i = 0; i < vs.size(); ++i) {
    const Vehicle& v = vs[i];
    Json vj = Json::object();
    vj["controller"] = std::string(ControllerId(v.kind));
    AddFailureJson(vj, v.failure);
    vj["landed"] = v.landed;
    vj["state"] = StateToJson(v.state);
    vj["attitude_ref"] = {{"roll", Num(v.out.roll_ref)},
                          {"pitch", Num(v.out.pitch_ref)},
                          {"yaw", Num(v.out.yaw_ref)}};
    vj["input"] = {{"u1", Num(v.out.u.u1)},
                   {"u2", Num(v.out.u.u2)},
                   {"u3", Num(v.out.u.u3)},
                   {"u4", Num(v.out.u.u4)}};
    vj["disturbance"] = {{"x", Num(v.dist.x)},         {"y", Num(v.dist.y)},
                         {"z", Num(v.dist.z)},         {"roll", Num(v.dist.roll)},
                         {"pitch", Num(v.dist.pitch)}, {"yaw", Num(v.dist.yaw)}};
    Json internals = Json::object();
    static const char* axes[] = {"roll", "pitch", "yaw"};
    for (int a = 0; a < 3; ++a) {
      const AxisInternals& ai = v.out.axis[a];
      internals[axes[a]] = {{"td_x1", Num(ai.td_x1)},    {"td_x2", Num(ai.td_x2)},
                            {"eso_z1", Num(ai.eso_z1)},  {"eso_z2", Num(ai.eso_z2)},
                            {"eso_z3", Num(ai.eso_z3)},  {"u0", Num(ai.u0)},
                            {"f_true", Num(v.f_true[a])}};
    }
    internals["smc"] = {{"s_x", Num(v.out.s_x)},
                        {"s_y", Num(v.out.s_y)},
                        {"s_z", Num(v.out.s_z)},
                        {"s_yaw", Num(v.out.s_yaw)}};
    vj["internals"] = std::move(internals);
    std::array<AxisMetrics, 6> m{};
    for (int a = 0; a < 6; ++a) m[a] = sim.Metrics(i, a);
    vj["metrics"] = MetricsToJson(m);
    vehicles.push_back(std::move(vj));
  }
  j["vehicles"] = std::move(vehicles);
  j["disturbances"] = DisturbancesToJson(sim);
  Json sj = Json::array();
  static const std::vector<Sample> kNone;
  for (std::size_t i = 0; i < vs.size(); ++i)
    sj.push_back(SamplesToJson(vs[i].kind, i < samples.size() ? samples[i] : kNone));
  j["samples"] = std::move(sj);
  return j;
}

std::string EncodeFrame(const Simulation& sim, const FrameMeta& meta,
                        const std::vector<std::vector<Sample>>& samples) {
  return FrameToJson(sim, meta, samples).dump(-1, ' ', false, Json::error_handler_t::replace);
}

std::string_view ParamKindId(ParamKind k) {
  switch (k) {
    case ParamKind::kReal:
      return "real";
    case ParamKind::kInteger:
      return "integer";
    case ParamKind::kBool:
      return "bool";
  }
  return "real";
}

Json ParamInfoToJson(const ParamInfo& info) {
  return Json{{"key", info.key},
              {"group", info.group},
              {"label", info.label},
              {"unit", info.unit},
              {"min", Num(info.min)},
              {"max", Num(info.max)},
              {"step", Num(info.step)},
              {"default", Num(info.def)},
              {"kind", std::string(ParamKindId(info.kind))},
              {"slider", info.slider == ParamSlider::kLog ? "log" : "linear"},
              {"slider_min", Num(info.slider_min)},
              {"doc", info.doc}};
}

Json ParamsToJson(const Params& p) {
  Json list = Json::array();
  for (const auto& info : ParamTable()) {
    Json j = ParamInfoToJson(info);
    j["value"] = Num(GetParam(p, info));
    list.push_back(std::move(j));
  }
  return list;
}

Json ScenariosToJson() {
  Json list = Json::array();
  for (const auto& s : Scenarios()) {
    Json d = Json::array();
    for (const auto& spec : s.disturbances) d.push_back(DisturbanceSpecToJson(spec));
    Json params = Json::object();
    for (const auto& [k, v] : s.params) params[k] = Num(v);
    list.push_back(Json{{"id", s.id},
                        {"name", s.name},
                        {"description", s.description},
                        {"duration", Num(s.duration)},
                        {"initial", StateToJson(s.initial)},
                        {"reference", ReferenceTrajectoryToJson(s.reference)},
                        {"disturbances", std::move(d)},
                        {"params", std::move(params)}});
  }
  return list;
}

Json ControllersToJson() {
  Json list = Json::array();
  for (auto k : kAllControllers) {
    list.push_back(Json{{"id", std::string(ControllerId(k))},
                        {"name", std::string(ControllerName(k))},
                        {"description", std::string(ControllerDescription(k))}});
  }
  return list;
}

// ---------------------------------------------------------------------------------------------
// Decoders

Result<Json> ParseJsonBody(std::string_view body, bool empty_is_object) {
  return Guard<Json>([&]() -> Result<Json> {
    bool blank = true;
    for (char c : body) blank = blank && (c == ' ' || c == '\t' || c == '\r' || c == '\n');
    if (blank) {
      if (empty_is_object) return Json::object();
      return MakeError(400, "bad_json", "the request body is empty; a JSON object is expected");
    }
    // nlohmann's lexer ends the input at a NUL byte: `{"z":1}\0` parsed as {"z":1} (issue 12).
    if (body.find('\0') != std::string_view::npos)
      return MakeError(400, "bad_json", "the request body contains a NUL byte");
    Json j = Json::parse(body.begin(), body.end(), nullptr, false);
    if (j.is_discarded()) return MakeError(400, "bad_json", "the request body is not valid JSON");
    return j;
  });
}

ApiError ParamErrorsToApiError(const std::vector<ParamError>& errors) {
  ApiError e = MakeError(422, "invalid_params",
                         std::to_string(errors.size()) + " invalid parameter" +
                             (errors.size() == 1 ? "" : "s") + "; nothing was changed");
  if (errors.size() == 1) e.field = errors[0].key;
  for (const auto& pe : errors) e.errors.push_back(MakeError(422, pe.code, pe.message, pe.key));
  return e;
}

Result<ParamPatchRequest> DecodeParamPatchJson(const Json& j, const DecodeLimits& lim) {
  return Guard<ParamPatchRequest>([&]() -> Result<ParamPatchRequest> {
    if (!j.is_object())
      return MakeError(400, "bad_type", "the body must be a JSON object {\"key\": value, ...}");
    if (j.size() > lim.max_params) {
      return MakeError(422, "out_of_range",
                       "more than " + std::to_string(lim.max_params) + " parameters in one patch");
    }
    ParamPatchRequest req;
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string& key = it.key();
      const std::string shown = key.substr(0, 100);
      const ParamInfo* info = FindParam(key);
      if (info == nullptr) {
        req.errors.push_back({shown, "unknown_parameter", "unknown parameter '" + shown + "'"});
        continue;
      }
      const Json& v = it.value();
      if (v.is_boolean()) {
        if (info->kind != ParamKind::kBool) {
          req.errors.push_back({key, "bad_type", key + " must be a number"});
          continue;
        }
        req.values.emplace_back(key, v.get<bool>() ? 1.0 : 0.0);
      } else if (v.is_number()) {
        const double d = v.get<double>();
        if (!std::isfinite(d)) {
          req.errors.push_back({key, "not_finite", key + " must be finite"});
          continue;
        }
        req.values.emplace_back(key, d);
      } else {
        req.errors.push_back({key, "bad_type",
                              key + (info->kind == ParamKind::kBool ? " must be true, false, 0 or 1"
                                                                    : " must be a number")});
      }
    }
    return req;
  });
}

Result<ParamPatchRequest> DecodeParamPatch(std::string_view body, const DecodeLimits& lim) {
  auto j = ParseJsonBody(body);
  if (!j) return j.error();
  return DecodeParamPatchJson(j.value(), lim);
}

Result<DisturbanceSpec> DecodeDisturbanceJson(const Json& j, double now, std::string_view path) {
  return Guard<DisturbanceSpec>([&]() -> Result<DisturbanceSpec> {
    const std::string where = path.empty() ? "the body" : std::string(path);
    if (!j.is_object()) return BadType(where, "a JSON object (a disturbance spec)");
    if (auto e = CheckKeys(j, path,
                           {"kind", "channel", "magnitude", "start", "duration", "frequency",
                            "sample_time", "tau"}))
      return *e;
    DisturbanceSpec s;
    std::optional<std::string> kind, channel;
    if (auto e = ReadString(j, path, "kind", kind)) return *e;
    if (auto e = ReadString(j, path, "channel", channel)) return *e;
    const std::string fk = FieldPath(path, "kind"), fc = FieldPath(path, "channel");
    if (!kind) return MakeError(422, "invalid", fk + " is required", fk);
    if (!channel) return MakeError(422, "invalid", fc + " is required", fc);
    auto k = ParseDisturbanceKind(*kind);
    if (!k) {
      return MakeError(422, "invalid", fk + " must be one of " + JoinIds(kDisturbanceKindIds), fk);
    }
    auto c = ParseChannel(*channel);
    if (!c) return MakeError(422, "invalid", fc + " must be one of " + JoinIds(kChannelIds), fc);
    s.kind = *k;
    s.channel = *c;
    const DisturbanceLimits dl{};
    std::optional<double> magnitude, start, duration, frequency, sample_time, tau;
    if (auto e = ReadNumber(j, path, "magnitude", -dl.max_magnitude, dl.max_magnitude, magnitude))
      return *e;
    if (auto e = ReadNumber(j, path, "start", 0, dl.max_start, start, true)) return *e;
    if (auto e = ReadNumber(j, path, "duration", 0, 1e9, duration, true)) return *e;
    if (auto e = ReadNumber(j, path, "frequency", 0, dl.max_frequency, frequency)) return *e;
    if (auto e =
            ReadNumber(j, path, "sample_time", dl.min_sample_time, dl.max_sample_time, sample_time))
      return *e;
    if (auto e = ReadNumber(j, path, "tau", dl.min_tau, dl.max_tau, tau)) return *e;
    s.magnitude = magnitude.value_or(1.0);
    s.start = start.value_or(std::isfinite(now) && now > 0 ? now : 0.0);
    s.duration = duration.value_or(s.kind == DisturbanceKind::kGust ? 2.0 : kForever);
    if (frequency) s.frequency = *frequency;
    if (sample_time) s.sample_time = *sample_time;
    if (tau) s.tau = *tau;
    std::string field;
    std::string msg = ValidateDisturbance(s, &field, dl);
    if (!msg.empty()) {
      const std::string f = field.empty() ? where : FieldPath(path, field);
      return MakeError(422, "invalid", path.empty() ? msg : std::string(path) + ": " + msg, f);
    }
    return s;
  });
}

Result<DisturbanceSpec> DecodeDisturbance(std::string_view body, double now) {
  auto j = ParseJsonBody(body);
  if (!j) return j.error();
  return DecodeDisturbanceJson(j.value(), now);
}

Result<ReferencePatch> DecodeReferenceJson(const Json& j, const DecodeLimits& lim) {
  return Guard<ReferencePatch>([&]() -> Result<ReferencePatch> {
    if (!j.is_object()) return BadType("the body", "a JSON object {\"x\",\"y\",\"z\",\"yaw\"}");
    if (auto e = CheckKeys(j, "", {"x", "y", "z", "yaw"})) return *e;
    ReferencePatch r;
    const double m = lim.max_reference;
    if (auto e = ReadNumber(j, "", "x", -m, m, r.x)) return *e;
    if (auto e = ReadNumber(j, "", "y", -m, m, r.y)) return *e;
    if (auto e = ReadNumber(j, "", "z", -m, m, r.z)) return *e;
    if (auto e = ReadNumber(j, "", "yaw", -100, 100, r.yaw)) return *e;
    return r;
  });
}

Result<ReferencePatch> DecodeReference(std::string_view body, const DecodeLimits& lim) {
  auto j = ParseJsonBody(body);
  if (!j) return j.error();
  return DecodeReferenceJson(j.value(), lim);
}

Reference ApplyReferencePatch(Reference base, const ReferencePatch& p) {
  Reference r;  // a set-point: derivatives zero
  r.x = p.x.value_or(base.x);
  r.y = p.y.value_or(base.y);
  r.z = p.z.value_or(base.z);
  r.yaw = p.yaw.value_or(base.yaw);
  return r;
}

Result<SessionSpec> DecodeSessionSpec(std::string_view body, const DecodeLimits& lim) {
  auto parsed = ParseJsonBody(body, true);
  if (!parsed) return parsed.error();
  const Json& j = parsed.value();
  return Guard<SessionSpec>([&]() -> Result<SessionSpec> {
    if (!j.is_object()) return BadType("the body", "a JSON object");
    if (auto e = CheckKeys(
            j, "", {"id", "scenario", "controllers", "seed", "realtime", "time_scale", "params"}))
      return *e;
    SessionSpec s;
    std::optional<std::string> id, scenario;
    if (auto e = ReadString(j, "", "id", id)) return *e;
    if (id) {
      static const std::regex re("[A-Za-z0-9_-]{1,32}");
      if (!std::regex_match(*id, re))
        return MakeError(422, "invalid", "id must match [A-Za-z0-9_-]{1,32}", "id");
      s.id = *id;
    }
    if (auto e = ReadString(j, "", "scenario", scenario)) return *e;
    if (scenario) {
      if (auto e = CheckScenario(*scenario, "scenario")) return *e;
      s.scenario = *scenario;
    }
    if (auto it = j.find("controllers"); it != j.end()) {
      auto c = DecodeControllers(*it, "controllers", lim);
      if (!c) return c.error();
      s.controllers = c.value();
    }
    std::optional<std::uint64_t> seed;
    if (auto e = ReadUnsigned(j, "", "seed", 0, UINT64_MAX, seed)) return *e;
    if (seed) s.seed = *seed;
    std::optional<bool> realtime;
    if (auto e = ReadBool(j, "", "realtime", realtime)) return *e;
    if (realtime) s.realtime = *realtime;
    std::optional<double> ts;
    if (auto e = ReadNumber(j, "", "time_scale", lim.min_time_scale, lim.max_time_scale, ts))
      return *e;
    if (ts) s.time_scale = *ts;
    if (auto it = j.find("params"); it != j.end()) {
      auto p = DecodeParamPatchJson(*it, lim);
      if (!p) {
        ApiError e = p.error();
        if (e.field.empty()) e.field = "params";
        return e;
      }
      s.params = p.value();
    }
    return s;
  });
}

namespace {

/// The "sweep" member; `s` is the rest of the request (duration, sample period, controllers).
Result<SweepRequest> DecodeSweepJson(const Json& j, const SimulateSpec& s,
                                     const DecodeLimits& lim) {
  if (!j.is_object()) return BadType("sweep", "an object");
  if (auto e = CheckKeys(j, "sweep",
                         {"param_sets", "seeds", "uncertainty", "envelope_period",
                          "envelope_columns", "counterfactual"}))
    return *e;
  if (s.reference)
    return MakeError(422, "invalid", "reference cannot be combined with sweep", "reference");
  SweepRequest w;
  if (auto it = j.find("param_sets"); it != j.end()) {
    if (!it->is_array()) return BadType("sweep.param_sets", "an array of parameter objects");
    if (it->size() > lim.max_sweep_members) {
      return MakeError(
          422, "out_of_range",
          "sweep.param_sets has more than " + std::to_string(lim.max_sweep_members) + " entries",
          "sweep.param_sets");
    }
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string f = "sweep.param_sets[" + std::to_string(i) + "]";
      auto p = DecodeParamPatchJson((*it)[i], lim);
      if (!p) {
        ApiError e = p.error();
        e.field = f;
        e.message = f + ": " + e.message;
        return e;
      }
      // Unknown keys, wrong types and ranges: one 422 listing every error of this set.
      Params check;
      std::vector<ParamError> errors = p.value().errors;
      auto range = ApplyParamPatch(check, p.value().values);
      errors.insert(errors.end(), range.begin(), range.end());
      if (!errors.empty()) {
        ApiError e = ParamErrorsToApiError(errors);
        e.field = f;
        e.message = f + ": " + e.message;
        return e;
      }
      w.param_sets.push_back(p.value().values);
    }
  }
  std::optional<std::uint64_t> seeds;
  if (auto e = ReadUnsigned(j, "sweep", "seeds", 0, lim.max_sweep_members, seeds)) return *e;
  if (seeds) w.seeds = static_cast<std::size_t>(*seeds);
  if (auto it = j.find("uncertainty"); it != j.end()) {
    if (!it->is_object()) return BadType("sweep.uncertainty", "an object");
    for (auto u = it->begin(); u != it->end(); ++u) {
      bool known = false;
      for (const UncertaintyField& f : kUncertaintyFields) known = known || u.key() == f.name;
      if (!known) {
        std::vector<std::string> names;
        for (const UncertaintyField& f : kUncertaintyFields) names.emplace_back(f.name);
        const std::string f = "sweep.uncertainty." + u.key();
        return MakeError(400, "bad_request",
                         "unknown field '" + f + "' (allowed: " + Join(names) + ")", f);
      }
    }
    const SimulateField& f = SimulateFieldAt("sweep.uncertainty");
    for (const UncertaintyField& u : kUncertaintyFields) {
      std::optional<double> v;
      if (auto e = ReadNumber(*it, "sweep.uncertainty", u.name, f.lo, f.hi, v)) return *e;
      if (v) w.ranges.*u.member = *v;
    }
    if (w.seeds == 0 && w.ranges.any())
      return MakeError(422, "invalid", "sweep.uncertainty needs sweep.seeds >= 1", "sweep.seeds");
  }
  if (w.param_sets.empty() && w.seeds == 0)
    return MakeError(422, "invalid", "sweep needs param_sets or seeds (or both)", "sweep");
  {
    std::optional<bool> cf;
    if (auto e = ReadBool(j, "sweep", "counterfactual", cf)) return *e;
    w.counterfactual = cf.value_or(false);
  }
  if (w.members() > lim.max_sweep_members) {
    return MakeError(422, "out_of_range",
                     "the sweep has " + std::to_string(w.members()) + " members (param_sets x " +
                         "seeds); at most " + std::to_string(lim.max_sweep_members),
                     "sweep");
  }
  // The budget counts steps (issue 12): at dt = 1e-4 a member costs ten times what it costs at
  // the default 0.001; the twin runs of counterfactual metrics are as dear as the members.
  const double cost = SweepSteps(w.members(), s.config.controllers.size(), s.duration, s.config.dt,
                                 w.counterfactual);
  if (cost > lim.max_sweep_steps) {
    return MakeError(422, "out_of_range",
                     "members x controllers x duration / dt" +
                         std::string(w.counterfactual ? " x 2 (counterfactual)" : "") + " is " +
                         std::to_string(std::llround(cost)) + " steps; at most " +
                         std::to_string(std::llround(lim.max_sweep_steps)) +
                         " per request (fewer members, a shorter duration or a larger dt)",
                     "sweep");
  }
  std::optional<double> period;
  if (auto e = ReadNumber(j, "sweep", "envelope_period", s.config.sample_period,
                          std::max(s.config.sample_period, s.duration), period))
    return *e;
  if (period) w.envelope_period = *period;
  const double ratio = w.envelope_period / s.config.dt;
  if (std::fabs(ratio - std::round(ratio)) > 1e-6 * ratio) {
    return MakeError(422, "invalid", "sweep.envelope_period must be an integer multiple of dt",
                     "sweep.envelope_period");
  }
  if (auto it = j.find("envelope_columns"); it != j.end()) {
    if (!it->is_array()) return BadType("sweep.envelope_columns", "an array of column names");
    const auto& cols = SampleColumns();
    if (it->size() > cols.size()) {
      return MakeError(422, "out_of_range", "sweep.envelope_columns has too many entries",
                       "sweep.envelope_columns");
    }
    w.envelope_columns.clear();
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string f = "sweep.envelope_columns[" + std::to_string(i) + "]";
      if (!(*it)[i].is_string()) return BadType(f, "a column name");
      const auto& c = (*it)[i].get_ref<const std::string&>();
      if (std::find(cols.begin(), cols.end(), c) == cols.end())
        return MakeError(422, "invalid", "unknown column '" + c.substr(0, 64) + "'", f);
      w.envelope_columns.push_back(c);
    }
  }
  return w;
}

}  // namespace

Result<SimulateSpec> DecodeSimulateSpec(std::string_view body, const DecodeLimits& lim) {
  auto parsed = ParseJsonBody(body, true);
  if (!parsed) return parsed.error();
  const Json& j = parsed.value();
  return Guard<SimulateSpec>([&]() -> Result<SimulateSpec> {
    if (!j.is_object()) return BadType("the body", "a JSON object");
    if (auto e = CheckKeys(j, "",
                           {"scenario", "controllers", "duration", "params", "disturbances", "seed",
                            "sample_period", "dt", "reference", "sweep"}))
      return *e;
    SimulateSpec s;
    std::optional<std::string> scenario;
    if (auto e = ReadString(j, "", "scenario", scenario)) return *e;
    if (scenario) {
      if (auto e = CheckScenario(*scenario, "scenario")) return *e;
      s.config.scenario = *scenario;
    }
    if (auto it = j.find("controllers"); it != j.end()) {
      auto c = DecodeControllers(*it, "controllers", lim);
      if (!c) return c.error();
      s.config.controllers = c.value();
    }
    std::optional<std::uint64_t> seed;
    if (auto e = ReadUnsigned(j, "", "seed", 0, UINT64_MAX, seed)) return *e;
    if (seed) s.config.seed = *seed;
    std::optional<double> dt, sp, duration;
    const SimulateField &fdt = SimulateFieldAt("dt"), &fsp = SimulateFieldAt("sample_period");
    if (auto e = ReadNumber(j, "", "dt", fdt.lo, fdt.hi, dt)) return *e;
    if (dt) s.config.dt = *dt;
    if (auto e = ReadNumber(j, "", "sample_period", fsp.lo, fsp.hi, sp)) return *e;
    if (sp) s.config.sample_period = *sp;
    const double ratio = s.config.sample_period / s.config.dt;
    if (ratio < 1 - 1e-9 || std::fabs(ratio - std::round(ratio)) > 1e-6 * ratio) {
      return MakeError(422, "invalid", "sample_period must be an integer multiple of dt",
                       "sample_period");
    }
    if (auto e = ReadNumber(j, "", "duration", 0, lim.max_batch_duration, duration)) return *e;
    const Scenario* sc = FindScenario(s.config.scenario);
    s.duration = (duration && *duration > 0) ? *duration : (sc ? sc->duration : 20.0);
    if (s.duration > lim.max_batch_duration) {
      return MakeError(422, "out_of_range",
                       "duration must be in " + FormatRange(0, lim.max_batch_duration), "duration");
    }
    const double samples = std::floor(s.duration / s.config.sample_period + 1e-9) + 1;
    if (samples > static_cast<double>(lim.max_batch_samples)) {
      return MakeError(422, "out_of_range",
                       "duration / sample_period gives more than " +
                           std::to_string(lim.max_batch_samples) +
                           " samples per vehicle; raise sample_period or shorten duration",
                       "duration");
    }
    if (j.find("sweep") == j.end()) {
      // A single run's budget in steps (a sweep has its own, below).
      const double steps =
          SweepSteps(1, s.config.controllers.size(), s.duration, s.config.dt, false);
      if (steps > lim.max_run_steps) {
        return MakeError(422, "out_of_range",
                         "controllers x duration / dt is " + std::to_string(std::llround(steps)) +
                             " steps; at most " + std::to_string(std::llround(lim.max_run_steps)) +
                             " per run (a shorter duration, a larger dt or fewer controllers)",
                         "duration");
      }
    }
    if (auto it = j.find("params"); it != j.end()) {
      auto p = DecodeParamPatchJson(*it, lim);
      if (!p) {
        ApiError e = p.error();
        if (e.field.empty()) e.field = "params";
        return e;
      }
      s.params = p.value();
    }
    if (auto it = j.find("disturbances"); it != j.end()) {
      if (!it->is_array()) return BadType("disturbances", "an array of disturbance specs");
      if (it->size() > lim.max_disturbances) {
        return MakeError(422, "out_of_range",
                         "more than " + std::to_string(lim.max_disturbances) + " disturbances",
                         "disturbances");
      }
      for (std::size_t i = 0; i < it->size(); ++i) {
        auto d = DecodeDisturbanceJson((*it)[i], 0.0, "disturbances[" + std::to_string(i) + "]");
        if (!d) return d.error();
        s.disturbances.push_back(d.value());
      }
    }
    if (auto it = j.find("reference"); it != j.end()) {
      auto r = DecodeReferenceJson(*it, lim);
      if (!r) {
        ApiError e = r.error();
        if (!e.field.empty()) e.field = "reference." + e.field;
        e.message = "reference: " + e.message;
        return e;
      }
      s.reference = r.value();
    }
    if (auto it = j.find("sweep"); it != j.end()) {
      auto sw = DecodeSweepJson(*it, s, lim);
      if (!sw) return sw.error();
      s.sweep = std::move(sw.value());
    }
    return s;
  });
}

std::string_view ActionId(ControlRequest::Action a) {
  for (const auto& [id, action] : kControlActions)
    if (action == a) return id;
  return "none";
}

Result<ControlRequest> DecodeControl(std::string_view body, const DecodeLimits& lim) {
  auto parsed = ParseJsonBody(body);
  if (!parsed) return parsed.error();
  const Json& j = parsed.value();
  return Guard<ControlRequest>([&]() -> Result<ControlRequest> {
    using A = ControlRequest::Action;
    if (!j.is_object()) return BadType("the body", "a JSON object");
    if (auto e = CheckKeys(j, "",
                           {"action", "steps", "time_scale", "scenario", "controllers", "seed",
                            "if_unused", "to"}))
      return *e;
    ControlRequest c;
    std::optional<std::string> action;
    if (auto e = ReadString(j, "", "action", action)) return *e;
    if (action) {
      bool known = false;
      for (const auto& [id, a] : kControlActions)
        if (*action == id) c.action = a, known = true;
      if (!known) {
        std::vector<std::string_view> ids;
        for (const auto& entry : kControlActions) ids.push_back(entry.first);
        return MakeError(422, "invalid", "action must be one of " + JoinIds(ids), "action");
      }
    }
    if (j.contains("to") != (c.action == A::kRevert))
      return MakeError(422, "invalid", "\"to\" (a change id) goes with action \"revert\" only",
                       "to");
    if (c.action == A::kRevert) {
      std::optional<std::uint64_t> to;
      if (auto e = ReadUnsigned(j, "", "to", 0, UINT64_MAX, to)) return *e;
      c.revert_to = *to;
    }
    if (auto e =
            ReadNumber(j, "", "time_scale", lim.min_time_scale, lim.max_time_scale, c.time_scale))
      return *e;
    if (c.action == A::kNone && !c.time_scale)
      return MakeError(422, "invalid", "action (or time_scale) is required", "action");
    if (j.contains("steps")) {
      if (c.action != A::kStep)
        return MakeError(422, "invalid", "steps is only valid with action \"step\"", "steps");
      std::optional<std::uint64_t> steps;
      if (auto e =
              ReadUnsigned(j, "", "steps", 1, static_cast<std::uint64_t>(lim.max_steps), steps))
        return *e;
      c.steps = static_cast<std::int64_t>(*steps);
    }
    const bool load_fields =
        j.contains("scenario") || j.contains("controllers") || j.contains("seed");
    if (load_fields && c.action != A::kLoad) {
      return MakeError(
          422, "invalid", "scenario, controllers and seed are only valid with action \"load\"",
          j.contains("scenario") ? "scenario"
                                 : (j.contains("controllers") ? "controllers" : "seed"));
    }
    std::optional<std::string> scenario;
    if (auto e = ReadString(j, "", "scenario", scenario)) return *e;
    if (scenario) {
      if (auto e = CheckScenario(*scenario, "scenario")) return *e;
      c.scenario = scenario;
    }
    if (auto it = j.find("controllers"); it != j.end()) {
      auto k = DecodeControllers(*it, "controllers", lim);
      if (!k) return k.error();
      c.controllers = k.value();
    }
    std::optional<std::uint64_t> seed;
    if (auto e = ReadUnsigned(j, "", "seed", 0, UINT64_MAX, seed)) return *e;
    c.seed = seed;
    if (j.contains("if_unused")) {
      if (c.action != A::kReset || c.time_scale)
        return MakeError(422, "invalid", "if_unused is only valid with action \"reset\" alone",
                         "if_unused");
      std::optional<bool> b;
      if (auto e = ReadBool(j, "", "if_unused", b)) return *e;
      c.if_unused = b.value_or(false);
    }
    return c;
  });
}

Result<double> DecodeSince(std::string_view text) {
  if (text.empty()) return -kForever;
  double v = 0;
  auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v))
    return MakeError(400, "bad_request", "since must be a finite number of seconds", "since");
  return v;
}

}  // namespace quadlab
