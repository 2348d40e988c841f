// The wire format's errors, numbers and encoders (docs/api.md): pure functions, no sockets,
// no threads. The decoders are in decode.cpp and decode_simulate.cpp.
#include "codec.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace quadlab {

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

const std::string& SeriesCsvHeader() {
  static const std::string header = [] {
    const auto& cols = SampleColumns();
    std::string h;
    for (std::size_t c = 0; c < cols.size(); ++c) {
      if (c) h += ',';
      h += cols[c];
      if (c == 0) h += ",controller";
    }
    return h + ",status,reason\n";
  }();
  return header;
}

std::string EncodeSeriesCsv(const std::vector<SeriesResult>& runs) {
  const auto& cols = SampleColumns();
  std::string out;
  std::size_t rows = 0;
  for (const auto& r : runs) rows += r.samples.size();
  out.reserve(256 + rows * cols.size() * 12);
  out += SeriesCsvHeader();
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
  return DisturbancesToJson(sim.time(), sim.disturbances().items());
}

Json DisturbancesToJson(double t, const std::vector<ActiveDisturbance>& items) {
  Json list = Json::array();
  for (const auto& d : items) {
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

}  // namespace quadlab
