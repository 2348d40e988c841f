// The routes of the live sessions (/api/sessions and below: snapshot, parameters and their
// history, tuning by bandwidth, reference, disturbances, control, history, events), part of
// the route table (Api::BuildRoutes, api.cpp). Each handler decodes (wire/), calls the session
// (live/, which answers plain structs) and encodes its answer (wire/session_codec.hpp).
#include <charconv>

#include "api.hpp"
#include "session_codec.hpp"
#include "tuning_api.hpp"

namespace quadlab {

void Api::BuildSessionRoutes() {
  using Q = const ApiRequest&;
  AddRoutes({
      {.method = "GET",
       .path = "/api/sessions",
       .operation_id = "listSessions",
       .summary = "Live sessions",
       .handler =
           [](Api& a, Q) {
             Json list = Json::array();
             for (const auto& s : a.sessions_.List()) list.push_back(SessionInfoToJson(s->Info()));
             return JsonResponse(200, list);
           }},
      {.method = "POST",
       .path = "/api/sessions",
       .operation_id = "createSession",
       .summary = "Create a live session",
       .request = "SessionSpec",
       .success = 201,
       .handler =
           [](Api& a, Q q) {
             auto spec = DecodeSessionSpec(q.body, a.limits());
             if (!spec) return ErrorResponse(spec.error());
             auto s = a.sessions_.Create(spec.value());
             if (!s) return ErrorResponse(s.error());
             auto res = JsonResponse(201, Json{{"id", s.value()->id()},
                                               {"session", SessionInfoToJson(s.value()->Info())}});
             res.headers.emplace_back("Location", "/api/sessions/" + s.value()->id());
             return res;
           }},
      {.method = "GET",
       .path = "/api/sessions/{id}",
       .operation_id = "getSession",
       .summary = "Snapshot (the frame schema, without samples)",
       .response = "Frame",
       .on_session =
           [](Api&, Q, Session& s) {
             // The latest frame, encoded fresh with the samples of no frame.
             std::string body;
             s.WithFrame([&](const Simulation& sim, const FrameMeta& meta) {
               body = EncodeFrame(sim, meta, {});
             });
             return BodyResponse(std::move(body));
           }},
      {.method = "DELETE",
       .path = "/api/sessions/{id}",
       .operation_id = "deleteSession",
       .summary = "Delete a session (not `default`)",
       .handler =
           [](Api& a, Q q) {
             const std::string id = q.captures.at(0);
             if (auto e = a.sessions_.Delete(id)) return ErrorResponse(*e);
             return JsonResponse(200, Json{{"id", id}, {"deleted", true}});
           }},
      {.method = "GET",
       .path = "/api/sessions/{id}/params",
       .operation_id = "getParams",
       .summary = "The parameter table with the current values",
       .response = "ParamList",
       .on_session = [](Api&, Q,
                        Session& s) { return JsonResponse(200, ParamsToJson(s.CurrentParams())); }},
      {.method = "GET",
       .path = "/api/sessions/{id}/params/history",
       .operation_id = "paramHistory",
       .summary = "Accepted parameter changes (last 1000; source from X-QuadLab-Source, drags "
                  "merged), with the undo cursor",
       .response = "ParamHistory",
       .on_session =
           [](Api&, Q, Session& s) {
             return JsonResponse(200, ParamHistoryToJson(s.ParamChanges()));
           }},
      {.method = "PATCH",
       .path = "/api/sessions/{id}/params",
       .operation_id = "patchParams",
       .summary = "Change parameters: all applied, or none and 422 listing every error",
       .request = "ParamPatch",
       .on_session =
           [](Api& a, Q q, Session& s) {
             auto patch = DecodeParamPatch(q.body, a.limits());
             if (!patch) return ErrorResponse(patch.error());
             auto out = s.PatchParams(patch.value(), SourceOf(q, "api"), ActorRole(q));
             if (!out) return ErrorResponse(out.error());
             return JsonResponse(200, PatchOutcomeToJson(out.value()));
           }},
      {.method = "GET",
       .path = "/api/sessions/{id}/params/bandwidth",
       .operation_id = "getBandwidths",
       .summary = "The observer and controller bandwidths (wo, wc) and b0 the current ADRC and "
                  "LADRC attitude gains correspond to (src/tuning.hpp)",
       .response = "Bandwidths",
       .on_session =
           [](Api&, Q, Session& s) {
             Json bw;
             s.WithSimulation([&](const Simulation& sim) { bw = BandwidthsJson(sim.params()); });
             return JsonResponse(200, Json{{"session", s.id()}, {"bandwidths", std::move(bw)}});
           }},
      {.method = "POST",
       .path = "/api/sessions/{id}/params/bandwidth",
       .operation_id = "tuneByBandwidth",
       .summary = "Tune by bandwidth: wo, wc, b0 per attitude axis turned into the ADRC or LADRC "
                  "gains (beta = 3wo, 3wo^2, wo^3; kp = wc^2, kd = 2wc; linear-zone equivalent "
                  "for fal) and applied as ONE parameter change (one undo)",
       .request = "BandwidthRequest",
       .response = "BandwidthResult",
       .on_session =
           [](Api&, Q q, Session& s) {
             const std::string body(q.body);
             auto out =
                 s.PatchParamsFrom([&](const Params& p) { return DecodeBandwidthRequest(body, p); },
                                   SourceOf(q, "api"), ActorRole(q));
             if (!out) return ErrorResponse(out.error());
             Json j = PatchOutcomeToJson(out.value());
             s.WithSimulation(
                 [&](const Simulation& sim) { j["bandwidths"] = BandwidthsJson(sim.params()); });
             return JsonResponse(200, j);
           }},
      {.method = "POST",
       .path = "/api/sessions/{id}/reference",
       .operation_id = "setReference",
       .summary = "Set-point {x, y, z, yaw} (any subset)",
       .request = "Reference",
       .on_session =
           [](Api& a, Q q, Session& s) {
             auto ref = DecodeReference(q.body, a.limits());
             if (!ref) return ErrorResponse(ref.error());
             return JsonResponse(200, ReferenceOutcomeToJson(s.SetReference(ref.value())));
           }},
      {.method = "GET",
       .path = "/api/sessions/{id}/disturbances",
       .operation_id = "listDisturbances",
       .summary = "Disturbances of the session",
       .on_session =
           [](Api&, Q, Session& s) {
             return JsonResponse(200, DisturbanceListToJson(s.Disturbances()));
           }},
      {.method = "POST",
       .path = "/api/sessions/{id}/disturbances",
       .operation_id = "addDisturbance",
       .summary = "Add a disturbance (no start: now)",
       .request = "DisturbanceSpec",
       .success = 201,
       .on_session =
           [](Api&, Q q, Session& s) {
             auto spec = DecodeDisturbance(q.body, s.Time());
             if (!spec) return ErrorResponse(spec.error());
             auto id = s.AddDisturbance(spec.value());
             if (!id) return ErrorResponse(id.error());
             return JsonResponse(201, Json{{"id", id.value()}});
           }},
      {.method = "DELETE",
       .path = "/api/sessions/{id}/disturbances",
       .operation_id = "clearDisturbances",
       .summary = "Clear every disturbance",
       .on_session =
           [](Api&, Q, Session& s) {
             s.ClearDisturbances();
             return JsonResponse(200, Json{{"cleared", true}});
           }},
      {.method = "DELETE",
       .path = "/api/sessions/{id}/disturbances/{did}",
       .operation_id = "deleteDisturbance",
       .summary = "Remove one disturbance",
       .on_session =
           [](Api&, Q q, Session& s) {
             const std::string& text = q.captures.at(1);
             std::uint64_t did = 0;
             auto rc = std::from_chars(text.data(), text.data() + text.size(), did);
             if (rc.ec != std::errc() || !s.RemoveDisturbance(did))
               return ErrorResponse(MakeError(404, "not_found", "no disturbance " + text, "did"));
             return JsonResponse(200, Json{{"id", did}, {"deleted", true}});
           }},
      {.method = "POST",
       .path = "/api/sessions/{id}/control",
       .operation_id = "control",
       .summary = "pause | resume | reset | step (steps) | load (scenario, controllers, seed) | "
                  "undo | redo | revert (to: a change id); time_scale",
       .request = "Control",
       .response = "Status",
       .on_session =
           [](Api& a, Q q, Session& s) {
             auto c = DecodeControl(q.body, a.limits());
             if (!c) return ErrorResponse(c.error());
             auto out = s.Control(c.value(), ActorRole(q));
             if (!out) return ErrorResponse(out.error());
             return JsonResponse(200, ControlOutcomeToJson(out.value()));
           }},
      {.method = "GET",
       .path = "/api/sessions/{id}/history",
       .operation_id = "history",
       .summary = "Recorded samples (ring buffer), JSON or CSV",
       .response = "Series",
       .query = {"format", "since"},
       .on_session =
           [](Api&, Q q, Session& s) {
             auto fmt = FormatOf(q);
             if (!fmt) return ErrorResponse(fmt.error());
             auto it = q.query.find("since");
             auto since = DecodeSince(it == q.query.end() ? std::string_view() : it->second);
             if (!since) return ErrorResponse(since.error());
             BatchMeta meta;
             const auto runs = s.History(since.value(), &meta);
             return SeriesResponse(fmt.value(), runs, meta);
           }},
      {.method = "GET",
       .path = "/api/sessions/{id}/events",
       .operation_id = "events",
       .summary = "Server-Sent Events: frame (~60 Hz, id = seq), params, status; heartbeats",
       .content_type = "text/event-stream",
       .streaming = true},
  });
}

}  // namespace quadlab
