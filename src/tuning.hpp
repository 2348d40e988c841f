// Tuning by bandwidth (issue 16 §4): observer bandwidth wo, controller bandwidth wc and input
// gain b0 turned into the gains of one attitude axis, as a parameter patch (apply it with
// ApplyParamPatch: one change, validated as a whole, undoable as one).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "controllers.hpp"
#include "params.hpp"

namespace quadlab {

/// Gao's parameterisation: ESO beta = (3 wo, 3 wo^2, wo^3), kp = wc^2, kd = 2 wc.
///  ladrc:    ladrc.<axis>.wo, .wc, .b0 directly.
///  pid-adrc: the linear-zone equivalent, which puts the poles of the loop (while every fal
///            argument is inside |e| <= delta, where fal(e, a, delta) = e / delta^(1-a)) where
///            LADRC puts them: beta1 = 3 wo, beta2 = 3 wo^2 delta^(1-alpha1),
///            beta3 = wo^3 delta^(1-alpha2), k1 = wc^2 delta_c^(1-alpha3), k2 = 2 wc
///            delta_c^(1-alpha4), b0; with the current alphas, delta (ESO) and delta_c (NLSEF).
/// axis: 0 roll, 1 pitch, 2 yaw. Throws std::invalid_argument for another controller, a bad
/// axis, or wo, wc, b0 not finite and > 0 (the patch's own ranges are checked when applied).
std::vector<std::pair<std::string, double>> BandwidthPatch(ControllerKind k, int axis,
                                                           const Params& p, double wo, double wc,
                                                           double b0);

/// The bandwidths a gain set corresponds to (inverse of BandwidthPatch, from beta1 and k2 for
/// pid-adrc: wo = beta1 / 3, wc = k2 / (2 delta_c^(1-alpha4))): what the sliders show.
struct Bandwidths {
  double wo{0}, wc{0}, b0{0};
};
Bandwidths CurrentBandwidths(ControllerKind k, int axis, const Params& p);

}  // namespace quadlab
