// Every tunable number of QuadLab, as plain structs with defaults, and the one parameter table
// (DESIGN.md §6) that drives validation, the API schema and the page's sliders.
#pragma once

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "adrc.hpp"
#include "model.hpp"

namespace quadlab {

struct PidGains {
  double kp{0}, ki{0}, kd{0};
  double i_limit{0};  // anti-windup clamp on the integral's contribution (same unit as output)
  double i_zone{std::numeric_limits<double>::infinity()};  // integrate only while |e| < i_zone
};

/// Outer position loop, paper Eq. 11-13 (gains not given in the paper: docs/model.md).
struct OuterLoopParams {
  PidGains x{0.6, 0.05, 1.4, 0.5, 0.5};
  PidGains y{0.6, 0.05, 1.4, 0.5, 0.5};
  PidGains z{2.0, 0.3, 3.0, 1.0, 0.5};
  double tilt_max{0.5236};  // clamp on desired roll and pitch (rad), 30 deg
  double u1_max{30.0};      // clamp on U1 (m/s^2)
};

/// One attitude axis of the paper's ADRC (Eq. 5-8); paper gains, plus the four it leaves open.
struct AdrcAxisParams {
  double r{1.5};    // TD acceleration limit (the paper's "r", its Eq. 5 "l")
  double h0{0.01};  // TD filter factor (s), h0 >= h
  EsoGains eso{};   // beta1..3, alpha1, alpha2, delta, b0
  double k1{6}, k2{8};
  double alpha3{0.75}, alpha4{1.0};
  double delta_c{0.01};  // linear zone of the NLSEF's fal (Han: distinct from the ESO's delta)
};

/// Sliding-mode controller, paper Eq. 16 (after Xu & Ozguner 2006).
struct SmcParams {
  double alpha1{0.5}, eps1{0.5}, k1{5};  // altitude surface S_z = k1 e_z + de_z
  double alpha4{1}, eps4{2}, k4{5};      // yaw surface
  double c1{40}, c2{60}, c3{25};         // under-actuated x-theta / y-phi surface
  double M{10};                          // switching gain (rad/s^2 scale)
  double lambda{0.5};                    // proportional reaching gain (not given in the paper)
  double boundary{0};                    // boundary layer width; 0 = sgn (the paper)
};

/// Linear ADRC baseline (Gao 2003): observer and controller bandwidths per axis.
struct LadrcAxisParams {
  double wo{30}, wc{6}, b0{1};
};

/// Attitude PID of the cascaded-PID baseline (derivative on the measured rate).
/// Anti-windup as in the position loop: integral clamp (i_limit), integral separation (i_zone)
/// and conditional integration against the output limit u_max, which also clamps the output.
struct AttPidAxisParams {
  PidGains gains{36, 2, 12, 2, 0.1};
  double u_max{100};  // output limit (rad/s^2)
};

/// When a vehicle counts as failed although its numbers are still finite (a runaway): it left
/// the box of +/- box metres around the reference on some axis, or its roll or pitch exceeded
/// tilt. A failed vehicle stops there; the others fly on.
struct FailureLimits {
  double box{1000};     // m
  double tilt{1.5708};  // rad (90 deg)
};

struct MetricsParams {
  double band{0.02};            // settling band, fraction of the step
  double recovery_tol{0.0175};  // recovery band after a disturbance (absolute, SI: rad or m)
};

/// All tunable parameters of one session. Axis index: 0 roll, 1 pitch, 2 yaw.
struct Params {
  PlantParams plant{};
  OuterLoopParams pid{};
  std::array<AdrcAxisParams, 3> adrc{};
  double adrc_printed_law{0};  // 1: Eq. 8 as printed, u = u0 - z3/b0; 0: Han's (u0 - z3)/b0
  SmcParams smc{};
  std::array<LadrcAxisParams, 3> ladrc{};
  std::array<AttPidAxisParams, 3> att_pid{};
  MetricsParams metrics{};
  FailureLimits limits{};
};

enum class ParamKind { kReal, kInteger, kBool };

/// How a slider maps its travel onto a parameter's range. kLog: logarithmic from slider_min
/// (> 0) to max, where a linear slider would put the default in the bottom 5 % of its travel
/// (max >= 20 x default: beta3 0..100000 around 1000); slider_min = default^2 / max puts the
/// default mid-travel, so it can be fine-tuned; values below slider_min are typed in.
enum class ParamSlider { kLinear, kLog };

/// One row of the parameter table.
struct ParamInfo {
  std::string key;    // e.g. "adrc.roll.beta1"
  std::string group;  // e.g. "ADRC roll"
  std::string label;  // e.g. "beta1 (ESO)"
  std::string unit;   // e.g. "1/s", "" when dimensionless
  double min, max, step, def;
  std::string doc;
  ParamKind kind;
  double& (*ref)(Params&);  // where the value lives
  ParamSlider slider{ParamSlider::kLinear};
  double slider_min{0};  // kLog: the value at the slider's left end (> 0); kLinear: min
};

/// The table, in display order (built once).
const std::vector<ParamInfo>& ParamTable();
/// Row for a key, or nullptr.
const ParamInfo* FindParam(std::string_view key);
/// Current value of a parameter (key must exist).
double GetParam(const Params& p, const ParamInfo& info);

struct ParamError {
  std::string key;
  std::string code;  // unknown_parameter | out_of_range | not_finite | not_integer | invalid
  std::string message;
};

/// Validates a set of changes as a whole: if any is bad, nothing is applied and every error
/// is returned (one per bad key); otherwise all are applied and the list is empty.
std::vector<ParamError> ApplyParamPatch(Params& p,
                                        const std::vector<std::pair<std::string, double>>& patch);

}  // namespace quadlab
