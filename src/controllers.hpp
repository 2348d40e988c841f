// The controllers of QuadLab behind one interface: the paper's PID/ADRC (§3), its sliding-mode
// comparison (Eq. 16), and two baselines (cascaded PID, linear ADRC).
#pragma once

#include <array>
#include <limits>
#include <optional>
#include <string_view>
#include <variant>

#include "adrc.hpp"
#include "model.hpp"
#include "params.hpp"

namespace quadlab {

struct ControllerStateAccess;  // src/controller_state.cpp: the internal states as a vector

/// Position and yaw reference with feed-forward derivatives (zero for a set-point).
struct Reference {
  double x{0}, y{0}, z{0}, yaw{0};  // m, rad
  double vx{0}, vy{0}, vz{0};       // m/s
  double ax{0}, ay{0}, az{0};       // m/s^2
};

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Internal signals of one attitude axis (NaN where a controller has no such signal).
struct AxisInternals {
  double td_x1{kNaN}, td_x2{kNaN};                  // TD output: smoothed reference, its rate
  double eso_z1{kNaN}, eso_z2{kNaN}, eso_z3{kNaN};  // ESO: angle, rate, total disturbance
  double u0{kNaN};                                  // feedback law before compensation
};

/// What a controller computed in one update: the input and everything worth plotting.
struct ControllerOutput {
  Input u{};
  double roll_ref{0}, pitch_ref{0}, yaw_ref{0};         // attitude reference (rad)
  std::array<AxisInternals, 3> axis{};                  // roll, pitch, yaw
  double ax_cmd{0}, ay_cmd{0}, az_cmd{0};               // outer-loop desired accelerations (m/s^2)
  double s_x{kNaN}, s_y{kNaN}, s_z{kNaN}, s_yaw{kNaN};  // SMC sliding variables
};

enum class ControllerKind { kPidAdrc = 0, kSmc, kPid, kLadrc };
inline constexpr std::array<ControllerKind, 4> kAllControllers = {
    ControllerKind::kPidAdrc, ControllerKind::kSmc, ControllerKind::kPid, ControllerKind::kLadrc};
std::string_view ControllerId(ControllerKind k);           // "pid-adrc", "smc", "pid", "ladrc"
std::string_view ControllerName(ControllerKind k);         // human-readable
std::string_view ControllerDescription(ControllerKind k);  // one paragraph
std::optional<ControllerKind> ParseControllerId(std::string_view id);

/// PID with derivative on a supplied rate error and a clamped (anti-windup) integral.
struct Pid {
  double integral{0};  // integral of the error (unit * s)
  void Reset() { integral = 0; }
  /// e: error, de: error rate, h: step. The integral only grows while the unclamped output is
  /// inside [-out_limit, out_limit] or the error drives it back (conditional integration).
  double Update(const PidGains& g, double e, double de, double h, double out_limit);
};

/// Outer loop shared by pid-adrc, pid and ladrc: Eq. 11-13 plus the robust inverse for the
/// desired roll and pitch (docs/model.md §3).
class PositionLoop {
  friend struct ControllerStateAccess;

 public:
  void Reset() {
    px_.Reset();
    py_.Reset();
    pz_.Reset();
  }
  /// Fills out.u.u1, out.roll_ref, out.pitch_ref, out.yaw_ref, out.a*_cmd.
  void Update(const Params& p, const State& s, const Reference& ref, double h,
              ControllerOutput& out) {
    Update(p, s, TrigOf(s), ref, h, out);
  }
  /// The same with tr = TrigOf(s) already computed.
  void Update(const Params& p, const State& s, const AttitudeTrig& tr, const Reference& ref,
              double h, ControllerOutput& out);

 private:
  Pid px_, py_, pz_;
  // tan(tilt_max), memoised: it depends on a parameter only (recomputed when that changes).
  double tilt_max_{std::numeric_limits<double>::quiet_NaN()}, tan_tilt_max_{0};
};

/// The paper's controller: PID position loop, ADRC (TD + ESO + NLSEF) per attitude axis.
class PidAdrcController {
  friend struct ControllerStateAccess;

 public:
  void Reset(const Params& p, const State& s);
  ControllerOutput Update(const Params& p, const State& s, const Reference& ref, double h) {
    return Update(p, s, TrigOf(s), ref, h);
  }
  /// The same with tr = TrigOf(s) already computed (shared with the plant's first RK4 stage).
  ControllerOutput Update(const Params& p, const State& s, const AttitudeTrig& tr,
                          const Reference& ref, double h);
  /// The input the plant actually received for the last Update (after the actuator limits):
  /// the ESO's model y'' = z3 + b0 u must see that u, or z3 absorbs the saturation.
  void Applied(const Input& u) { u_prev_ = {u.u2, u.u3, u.u4}; }

 private:
  PositionLoop outer_;
  std::array<TrackingDifferentiator, 3> td_{};
  std::array<ExtendedStateObserver, 3> eso_{};
  std::array<double, 3> u_prev_{};  // input applied during the last step, fed to the ESO
  // delta^(1 - alpha_j) of the four fal calls of each axis (alpha1, alpha2 in the ESO, alpha3,
  // alpha4 in the NLSEF): memoised, they depend on parameters only.
  std::array<std::array<FalDivisor, 4>, 3> fal_div_{};
};

/// The paper's sliding-mode comparison, Eq. 16.
class SmcController {
 public:
  void Reset(const Params& p, const State& s);
  ControllerOutput Update(const Params& p, const State& s, const Reference& ref, double h) {
    return Update(p, s, TrigOf(s), ref, h);
  }
  /// The same with tr = TrigOf(s) already computed (shared with the plant's first RK4 stage).
  ControllerOutput Update(const Params& p, const State& s, const AttitudeTrig& tr,
                          const Reference& ref, double h);
  void Applied(const Input&) {}  // no observer: nothing to feed
};

/// Baseline: the same position loop, PID on attitude.
class CascadedPidController {
  friend struct ControllerStateAccess;

 public:
  void Reset(const Params& p, const State& s);
  ControllerOutput Update(const Params& p, const State& s, const Reference& ref, double h) {
    return Update(p, s, TrigOf(s), ref, h);
  }
  /// The same with tr = TrigOf(s) already computed (shared with the plant's first RK4 stage).
  ControllerOutput Update(const Params& p, const State& s, const AttitudeTrig& tr,
                          const Reference& ref, double h);
  void Applied(const Input&) {}  // no observer: nothing to feed

 private:
  PositionLoop outer_;
  std::array<Pid, 3> att_{};
};

/// Baseline: the same position loop, linear ADRC (Gao 2003) on attitude.
class LadrcController {
  friend struct ControllerStateAccess;

 public:
  void Reset(const Params& p, const State& s);
  ControllerOutput Update(const Params& p, const State& s, const Reference& ref, double h) {
    return Update(p, s, TrigOf(s), ref, h);
  }
  /// The same with tr = TrigOf(s) already computed (shared with the plant's first RK4 stage).
  ControllerOutput Update(const Params& p, const State& s, const AttitudeTrig& tr,
                          const Reference& ref, double h);
  /// The input the plant actually received (after the actuator limits), fed to the ESO.
  void Applied(const Input& u) { u_prev_ = {u.u2, u.u3, u.u4}; }

 private:
  PositionLoop outer_;
  std::array<LinearEso, 3> eso_{};
  std::array<double, 3> u_prev_{};  // input applied during the last step, fed to the ESO
};

/// A controller of any kind, dispatched without virtual calls.
class AnyController {
  friend struct ControllerStateAccess;

 public:
  explicit AnyController(ControllerKind k);
  ControllerKind kind() const { return kind_; }
  void Reset(const Params& p, const State& s);
  ControllerOutput Update(const Params& p, const State& s, const Reference& ref, double h) {
    return Update(p, s, TrigOf(s), ref, h);
  }
  /// The same with tr = TrigOf(s) already computed (shared with the plant's first RK4 stage).
  ControllerOutput Update(const Params& p, const State& s, const AttitudeTrig& tr,
                          const Reference& ref, double h);
  /// Tells the controller what the plant received for the last Update once the actuator
  /// limits (ApplyActuatorLimits) are applied; observers are fed that input, not the command.
  void Applied(const Input& u);

 private:
  ControllerKind kind_;
  std::variant<PidAdrcController, SmcController, CascadedPidController, LadrcController> impl_;
};

}  // namespace quadlab
