// JSON of a live session's answers and events (session_codec.hpp, session_events.hpp). Member
// order is part of the wire format (tests/golden): each object is built in the order the
// session's answers have always had.
#include "session_codec.hpp"

#include "gainset_store.hpp"  // IsoTime
#include "session_events.hpp"

namespace quadlab {

Json SessionInfoToJson(const SessionInfo& s) {
  Json c = Json::array();
  for (auto k : s.controllers) c.push_back(std::string(ControllerId(k)));
  return Json{{"id", s.id},
              {"scenario", s.scenario},
              {"controllers", std::move(c)},
              {"t", Num(s.t)},
              {"status", std::string(StatusId(s.status))},
              {"time_scale", Num(s.time_scale)},
              {"seed", s.seed},
              {"realtime", s.realtime},
              {"streams", s.streams},
              {"touched", s.touched}};
}

Json SessionStateToJson(const SessionState& s) {
  Json vehicles = Json::array();
  for (const SessionState::Vehicle& v : s.vehicles) {
    Json vj = {{"controller", std::string(ControllerId(v.kind))}};
    AddFailureJson(vj, v.failure);
    vehicles.push_back(std::move(vj));
  }
  return Json{{"session", s.session},
              {"status", std::string(StatusId(s.status))},
              {"reason", s.reason ? Json(*s.reason) : Json(nullptr)},
              {"vehicles", std::move(vehicles)},
              {"t", Num(s.t)},
              {"time_scale", Num(s.time_scale)},
              {"realtime", s.realtime},
              {"scenario", s.scenario},
              {"seq", s.seq}};
}

Json ControlOutcomeToJson(const ControlOutcome& o) {
  Json j = SessionStateToJson(o.state);
  if (o.reset) j["reset"] = *o.reset;
  return j;
}

Json PatchOutcomeToJson(const PatchOutcome& o) {
  Json changed = Json::object();
  for (const auto& [k, v] : o.changed) changed[k] = Num(v);
  return Json{{"session", o.session}, {"changed", std::move(changed)}};
}

Json ReferenceOutcomeToJson(const ReferenceOutcome& o) {
  return Json{{"session", o.session}, {"reference", ReferenceToJson(o.reference)}};
}

Json DisturbanceListToJson(const DisturbanceList& d) { return DisturbancesToJson(d.t, d.items); }

Json ParamHistoryToJson(const ParamHistory& h) {
  Json list = Json::array();
  for (std::size_t i = 0; i < h.changes.size(); ++i) {
    const ParamChange& c = h.changes[i];
    Json keys = Json::object();
    for (const auto& k : c.keys) keys[k.key] = Json{{"old", Num(k.before)}, {"new", Num(k.after)}};
    list.push_back(Json{{"id", c.id},
                        {"t", Num(c.t)},
                        {"wall", IsoTime(c.wall_ms)},
                        {"source", c.source},
                        {"note", c.note},
                        {"role", c.role},
                        {"undone", i >= h.cursor},
                        {"changes", std::move(keys)}});
  }
  Json j = Json{{"capacity", h.capacity},
                {"can_undo", h.cursor > 0},
                {"can_redo", h.cursor < h.changes.size()},
                {"changes", std::move(list)}};
  j["session"] = h.session;
  return j;
}

std::string EncodeStatusEvent(const SessionState& s, std::string_view why) {
  Json j = SessionStateToJson(s);
  j["event"] = std::string(why);
  return j.dump();
}

std::string EncodeParamsEvent(const std::string& session, const Params& p) {
  Json values = Json::object();
  for (const auto& info : ParamTable()) values[info.key] = Num(GetParam(p, info));
  Json j = {{"session", session}, {"values", std::move(values)}};
  return j.dump();
}

}  // namespace quadlab
