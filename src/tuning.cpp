#include "tuning.hpp"

#include <cmath>
#include <stdexcept>

namespace quadlab {

namespace {
constexpr const char* kAttitudeAxis[] = {"roll", "pitch", "yaw"};
}

std::vector<std::pair<std::string, double>> BandwidthPatch(ControllerKind k, int axis,
                                                           const Params& p, double wo, double wc,
                                                           double b0) {
  if (axis < 0 || axis > 2) throw std::invalid_argument("axis must be roll, pitch or yaw");
  for (double v : {wo, wc, b0})
    if (!(v > 0) || !std::isfinite(v))
      throw std::invalid_argument("wo, wc and b0 must be finite and > 0");
  const std::string a = kAttitudeAxis[axis];
  if (k == ControllerKind::kLadrc)
    return {{"ladrc." + a + ".wo", wo}, {"ladrc." + a + ".wc", wc}, {"ladrc." + a + ".b0", b0}};
  if (k != ControllerKind::kPidAdrc)
    throw std::invalid_argument("tuning by bandwidth is for pid-adrc and ladrc");
  const AdrcAxisParams& g = p.adrc[axis];
  const double d = g.eso.delta, dc = g.delta_c;  // the ESO's and the NLSEF's linear zones
  if (!(d > 0) || !(dc > 0))
    throw std::invalid_argument(
        "adrc." + a + ".delta and .delta_c must be > 0: fal needs a linear zone to match");
  const std::string k0 = "adrc." + a + ".";
  return {{k0 + "beta1", 3 * wo},
          {k0 + "beta2", 3 * wo * wo * std::pow(d, 1 - g.eso.alpha1)},
          {k0 + "beta3", wo * wo * wo * std::pow(d, 1 - g.eso.alpha2)},
          {k0 + "k1", wc * wc * std::pow(dc, 1 - g.alpha3)},
          {k0 + "k2", 2 * wc * std::pow(dc, 1 - g.alpha4)},
          {k0 + "b0", b0}};
}

Bandwidths CurrentBandwidths(ControllerKind k, int axis, const Params& p) {
  if (axis < 0 || axis > 2) throw std::invalid_argument("axis must be roll, pitch or yaw");
  if (k == ControllerKind::kLadrc) return {p.ladrc[axis].wo, p.ladrc[axis].wc, p.ladrc[axis].b0};
  if (k != ControllerKind::kPidAdrc)
    throw std::invalid_argument("tuning by bandwidth is for pid-adrc and ladrc");
  const AdrcAxisParams& g = p.adrc[axis];
  const double dc = g.delta_c > 0 ? g.delta_c : 1.0;
  return {g.eso.beta1 / 3, g.k2 / (2 * std::pow(dc, 1 - g.alpha4)), g.eso.b0};
}

}  // namespace quadlab
