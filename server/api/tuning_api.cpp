#include "tuning_api.hpp"

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

#include "tuning.hpp"

namespace quadlab {

namespace {
constexpr const char* kAttAxes[3] = {"roll", "pitch", "yaw"};
constexpr ControllerKind kTunable[2] = {ControllerKind::kPidAdrc, ControllerKind::kLadrc};
}  // namespace

Json BandwidthsJson(const Params& p) {
  Json out = Json::object();
  for (ControllerKind k : kTunable) {
    Json per = Json::object();
    for (int a = 0; a < 3; ++a) {
      const Bandwidths b = CurrentBandwidths(k, a, p);
      per[kAttAxes[a]] = Json{{"wo", Num(b.wo)}, {"wc", Num(b.wc)}, {"b0", Num(b.b0)}};
    }
    out[std::string(ControllerId(k))] = std::move(per);
  }
  return out;
}

Result<ParamPatchRequest> DecodeBandwidthRequest(std::string_view body, const Params& p) {
  auto parsed = ParseJsonBody(body);
  if (!parsed) return parsed.error();
  const Json& j = parsed.value();
  if (!j.is_object()) return MakeError(400, "bad_type", "the body must be a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "controller" && it.key() != "axes")
      return MakeError(400, "unknown_field", "unknown field '" + it.key().substr(0, 64) + "'",
                       it.key());
  const auto ci = j.find("controller");
  if (ci == j.end()) return MakeError(422, "invalid", "controller is required", "controller");
  if (!ci->is_string())
    return MakeError(400, "bad_type", "controller must be a string", "controller");
  const auto kind = ParseControllerId(ci->get<std::string>());
  if (!kind || (*kind != ControllerKind::kPidAdrc && *kind != ControllerKind::kLadrc))
    return MakeError(422, "invalid",
                     "tuning by bandwidth is for pid-adrc and ladrc, not '" +
                         ci->get<std::string>().substr(0, 64) + "'",
                     "controller");
  const auto ai = j.find("axes");
  if (ai == j.end() || !ai->is_object() || ai->empty())
    return MakeError(ai == j.end() || ai->is_object() ? 422 : 400,
                     ai == j.end() || ai->is_object() ? "invalid" : "bad_type",
                     "axes must be an object such as {\"roll\": {\"wo\": 30, \"wc\": 8}}", "axes");
  ParamPatchRequest req;
  for (auto it = ai->begin(); it != ai->end(); ++it) {
    int axis = -1;
    for (int a = 0; a < 3; ++a)
      if (it.key() == kAttAxes[a]) axis = a;
    const std::string path = "axes." + it.key().substr(0, 64);
    if (axis < 0)
      return MakeError(422, "unknown_axis",
                       "unknown axis '" + it.key().substr(0, 64) + "' (roll, pitch or yaw)", path);
    if (!it->is_object())
      return MakeError(400, "bad_type", path + " must be an object {wo, wc, b0}", path);
    if (it->empty())
      return MakeError(422, "invalid", path + " sets nothing: give wo, wc or b0", path);
    const Bandwidths now = CurrentBandwidths(*kind, axis, p);
    double v[3] = {now.wo, now.wc, now.b0};
    bool given[3] = {false, false, false};
    constexpr const char* kNames[3] = {"wo", "wc", "b0"};
    for (auto f = it->begin(); f != it->end(); ++f) {
      int idx = -1;
      for (int n = 0; n < 3; ++n)
        if (f.key() == kNames[n]) idx = n;
      const std::string fp = path + "." + f.key().substr(0, 64);
      if (idx < 0)
        return MakeError(400, "unknown_field",
                         "unknown field '" + f.key().substr(0, 64) + "' (wo, wc or b0)", fp);
      if (!f->is_number()) return MakeError(400, "bad_type", fp + " must be a number", fp);
      v[idx] = f->get<double>();
      given[idx] = true;
      if (!std::isfinite(v[idx]) || !(v[idx] > 0))
        return MakeError(422, "out_of_range", fp + " must be finite and > 0", fp);
    }
    for (int n = 0; n < 3; ++n)  // a field not given only stands in (its gains are dropped)
      if (!given[n] && !(v[n] > 0 && std::isfinite(v[n]))) v[n] = 1;
    try {
      // Only the gains of what was given: wo sets the ESO (beta or wo), wc the law (k1, k2 or
      // wc), b0 itself; so moving wo never rewrites a k1 that is no bandwidth design.
      for (auto& [key, val] : BandwidthPatch(*kind, axis, p, v[0], v[1], v[2])) {
        const std::string leaf = key.substr(key.rfind('.') + 1);
        const int of = leaf == "b0" ? 2 : (leaf == "wc" || leaf[0] == 'k') ? 1 : 0;
        if (given[of]) req.values.emplace_back(key, val);
      }
    } catch (const std::invalid_argument& e) {
      return MakeError(422, "invalid", e.what(), path);
    }
  }
  return req;
}

}  // namespace quadlab
