// Linear analysis of the closed loop (issue 16): linearisation of the simulator's exact discrete
// step map (controller + RK4 at h) around an operating point, its poles, frequency responses
// and loop margins. docs/analysis.md describes the method and its validation.
//
// Eigen is used inside src/analysis.cpp only: this header exposes plain vectors, so that
// translation units that include httplib (whose <resolv.h> defines `_res`, NOTES-deps) can use
// the analysis without including Eigen.
#pragma once

#include <complex>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "controllers.hpp"
#include "model.hpp"
#include "params.hpp"

namespace quadlab {

/// Why an analysis could not be done; `code` is one of
///   no_linearisation (a nonlinearity with no derivative at the point: SMC without a boundary
///   layer, fal with delta = 0), no_equilibrium (the hover equilibrium was not found),
///   diverged (non-finite linearisation), bad_grid, unknown_axis, bad_operating_point.
class AnalysisError : public std::invalid_argument {
 public:
  AnalysisError(std::string code, const std::string& message)
      : std::invalid_argument(message), code_(std::move(code)) {}
  const std::string& code() const { return code_; }

 private:
  std::string code_;
};

/// Axis indices used throughout: 0 x, 1 y, 2 z, 3 roll, 4 pitch, 5 yaw (as kAxisNames).
inline constexpr int kAnalysisAxes = 6;

/// The linear model x[k+1] = A x[k] + B w[k], y[k] = C x[k] + D w[k] (deviations from the
/// operating point), matrices row-major.
///   x: the 12 plant states (x y z vx vy vz roll pitch yaw p q r), then the controller's
///      internal states (ControllerStateNames).
///   w: dist_x .. dist_yaw (the disturbance channels, m/s^2 and rad/s^2), then break_x ..
///      break_yaw: a loop-breaking input added at each axis's plant input (U1 for z, U2..U4 for
///      roll, pitch, yaw; the commanded acceleration of the position loop for x and y).
///   y: x y z roll pitch yaw, then loop_x .. loop_yaw: the signal at each break point (the
///      plant input including the break input), from which the loop transfer is found.
struct LinearModel {
  ControllerKind kind{ControllerKind::kPidAdrc};
  double h{0.001};
  int n{0}, m{0}, p{0};
  std::vector<std::string> state_names, input_names, output_names;
  std::vector<double> A, B, C, D;  // n x n, n x m, p x n, p x m
  std::vector<double> x0;          // operating point (n)
  std::vector<double> state_step;  // central-difference perturbation per state (n)
  std::vector<double> input_step;  // per input (m)
  double a(int i, int j) const { return A[static_cast<std::size_t>(i) * n + j]; }
};

/// Where to linearise. Default: the hover equilibrium at `reference` (x, y, z, yaw; found by
/// Newton iteration on x = Phi(x), starting from the vehicle at rest there). With `plant` (and,
/// for controllers with states, `controller`) given, the point is taken as is: if it is not an
/// equilibrium the model is a local approximation of the motion through it.
struct OperatingPointSpec {
  Reference reference{};
  std::optional<State> plant;
  std::optional<std::vector<double>> controller;
};

/// The operating point actually used.
struct OperatingPoint {
  State plant{};
  std::vector<double> controller;  // internal states (ControllerStateNames order)
  Reference reference{};
  bool equilibrium{false};  // found (or verified) as a fixed point of the step map
  double residual{0};       // max |Phi(x) - x| at the point
  int newton_iterations{0};
};

/// Builds the linear model at `op` (no search). Throws AnalysisError.
LinearModel Linearize(const Params& p, ControllerKind k, double h, const OperatingPoint& op);

/// Finds or checks the operating point (see OperatingPointSpec). Throws AnalysisError.
OperatingPoint FindOperatingPoint(const Params& p, ControllerKind k, double h,
                                  const OperatingPointSpec& spec);

struct PoleInfo {
  std::complex<double> z;  // discrete pole
  bool has_s{true};        // false for z = 0 (a pure delay: s = ln(z)/h is -infinity)
  std::complex<double> s;  // continuous equivalent ln(z)/h
  double wn{0}, zeta{0};   // |s|, -Re(s)/|s|
  std::vector<std::string> dominant_states;  // largest participation factors, best first
  std::vector<double> participation;         // matching, each in (0, 1], normalised sum 1
};

/// Eigenvalues of A (Eigen::EigenSolver) with participation factors, sorted by |z| descending.
std::vector<PoleInfo> Poles(const LinearModel& lm);

struct FrequencyResponse {
  std::vector<double> w, mag_db, phase_deg;  // rad/s, dB, degrees (unwrapped)
};

struct LoopResult {
  int axis{0};
  FrequencyResponse L;  // loop transfer broken at the plant input
  // Margins (NaN when there is no crossing on the grid: infinite margin).
  double gain_margin_db{std::numeric_limits<double>::quiet_NaN()};   // >= 0 dB
  double phase_crossover{std::numeric_limits<double>::quiet_NaN()};  // rad/s, phase = -180
  // Gain-reduction margin (< 0 dB) of a conditionally stable loop: a phase crossing where
  // |L| > 1, below which gain the loop goes unstable; NaN when there is none.
  double gain_margin_low_db{std::numeric_limits<double>::quiet_NaN()};
  double phase_crossover_low{std::numeric_limits<double>::quiet_NaN()};
  double phase_margin_deg{std::numeric_limits<double>::quiet_NaN()};
  double crossover{std::numeric_limits<double>::quiet_NaN()};  // rad/s, |L| = 1
  double ms{0};                                                // sensitivity peak max |1 / (1 + L)|
};

/// Log grid of `points` frequencies from w_min to w_max (rad/s).
std::vector<double> LogGrid(double w_min, double w_max, int points);

/// G(e^{jwh}) of one input -> output pair of the model over the grid.
FrequencyResponse Response(const LinearModel& lm, int input, int output,
                           const std::vector<double>& w);

/// The loop of one axis broken at its plant input, with its margins.
LoopResult Loop(const LinearModel& lm, int axis, const std::vector<double>& w);

/// Margins of a loop transfer sampled on a grid (used by Loop; exposed for tests).
void Margins(const std::vector<double>& w, const std::vector<std::complex<double>>& L,
             LoopResult& out);

/// One nonlinearity's argument at the operating point against its linear zone.
struct LinearZoneItem {
  std::string name;  // e.g. "roll.eso_fal" (fal of the ESO error), "roll.td_fhan", "smc.s_x"
  double value{0};   // |argument| at the point
  double limit{0};   // half-width of the zone in which the function is linear
  bool inside{true};
};

struct AnalysisOptions {
  std::vector<int> axes{0, 1, 2, 3, 4, 5};  // loops and disturbance responses to compute
  double w_min{0.01}, w_max{1000};          // rad/s; w_max is capped below pi/h
  int points{200};
};

inline constexpr int kMaxAnalysisPoints = 5000;

struct AnalysisResult {
  ControllerKind kind{ControllerKind::kPidAdrc};
  OperatingPoint op;
  LinearModel model;
  std::vector<PoleInfo> poles;
  double spectral_radius{0};
  bool stable{false};  // every |z| < 1
  std::vector<LoopResult> loops;
  std::vector<std::pair<int, FrequencyResponse>> disturbance;  // axis -> |T_d->y| of its channel
  std::vector<LinearZoneItem> linear_zone;
  bool local_approximation{false};  // some nonlinearity outside its zone, or not an equilibrium
  std::vector<std::string> notes;
};

/// Everything for one controller: operating point, linearisation, poles, loops, disturbance
/// responses, linear zones. Throws AnalysisError on bad input (nothing else is changed).
AnalysisResult Analyze(const Params& p, ControllerKind k, double h, const OperatingPointSpec& op,
                       const AnalysisOptions& opt);

/// Linear-zone report at an operating point (part of Analyze).
std::vector<LinearZoneItem> LinearZones(const Params& p, ControllerKind k, double h,
                                        const OperatingPoint& op);

}  // namespace quadlab
