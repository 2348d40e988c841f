// Request decoders (docs/api.md): every body of the API except the batch request's
// (decode_simulate.cpp). They never throw: a value or the ApiError that a handler sends as is.
#include <charconv>
#include <cmath>
#include <regex>
#include <set>

#include "codec.hpp"
#include "decode_support.hpp"

namespace quadlab {

using namespace decode;  // NOLINT: the wire layer's own helpers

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
    const Message& m = DisturbanceMessage();
    if (auto e = CheckKeys(j, path, m)) return *e;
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
    if (auto e = ReadNumber(j, path, m.At("magnitude"), magnitude)) return *e;
    if (auto e = ReadNumber(j, path, m.At("start"), start)) return *e;
    if (auto e = ReadNumber(j, path, m.At("duration"), duration)) return *e;
    if (auto e = ReadNumber(j, path, m.At("frequency"), frequency)) return *e;
    if (auto e = ReadNumber(j, path, m.At("sample_time"), sample_time)) return *e;
    if (auto e = ReadNumber(j, path, m.At("tau"), tau)) return *e;
    s.magnitude = magnitude.value_or(*m.At("magnitude").def);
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
    const Message m = ReferenceMessage(lim);
    if (auto e = CheckKeys(j, "", m)) return *e;
    ReferencePatch r;
    if (auto e = ReadNumber(j, "", m.At("x"), r.x)) return *e;
    if (auto e = ReadNumber(j, "", m.At("y"), r.y)) return *e;
    if (auto e = ReadNumber(j, "", m.At("z"), r.z)) return *e;
    if (auto e = ReadNumber(j, "", m.At("yaw"), r.yaw)) return *e;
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
    const Message m = SessionSpecMessage(lim);
    if (auto e = CheckKeys(j, "", m)) return *e;
    SessionSpec s;
    std::optional<std::string> id, scenario;
    if (auto e = ReadString(j, "", "id", id)) return *e;
    if (id) {
      const std::string& pattern = m.At("id").pattern;
      static const std::regex re(pattern);
      if (!std::regex_match(*id, re))
        return MakeError(422, "invalid", "id must match " + pattern, "id");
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
    if (auto e = ReadUnsigned(j, "", m.At("seed"), seed)) return *e;
    if (seed) s.seed = *seed;
    std::optional<bool> realtime;
    if (auto e = ReadBool(j, "", "realtime", realtime)) return *e;
    if (realtime) s.realtime = *realtime;
    std::optional<double> ts;
    if (auto e = ReadNumber(j, "", m.At("time_scale"), ts)) return *e;
    if (ts) s.time_scale = *ts;
    if (auto e = ReadParams(j, lim, s.params)) return *e;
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
    const Message m = ControlMessage(lim);
    if (auto e = CheckKeys(j, "", m)) return *e;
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
      if (auto e = ReadUnsigned(j, "", m.At("to"), to)) return *e;
      c.revert_to = *to;
    }
    if (auto e = ReadNumber(j, "", m.At("time_scale"), c.time_scale)) return *e;
    if (c.action == A::kNone && !c.time_scale)
      return MakeError(422, "invalid", "action (or time_scale) is required", "action");
    if (j.contains("steps")) {
      if (c.action != A::kStep)
        return MakeError(422, "invalid", "steps is only valid with action \"step\"", "steps");
      std::optional<std::uint64_t> steps;
      if (auto e = ReadUnsigned(j, "", m.At("steps"), steps)) return *e;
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
    if (auto e = ReadUnsigned(j, "", m.At("seed"), seed)) return *e;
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
