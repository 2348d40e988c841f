// Performance metrics (DESIGN.md §5), accumulated sample by sample so that the batch runner,
// the CLI and the live dashboard share one implementation.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace quadlab {

/// NaN means "not applicable" or "not reached yet" (null on the wire).
struct AxisMetrics {
  double rise_time, settling_time, overshoot, steady_state_error;  // s, s, %, SI
  double iae, ise, itae, effort, tv;                               // error and input integrals
  // After the last deterministic disturbance onset (docs/model.md §7):
  double peak_deviation, recovery_time;    // counterfactual: the run minus the same run without
                                           // that disturbance (batch runs only; else NaN)
  double peak_error, error_recovery_time;  // raw: |ref - y| itself, residual settling included
  double onset_peak_deviation, onset_recovery_time;  // relative to the error at the onset
  // When the step segment started and the last disturbance onset (NaN: none), session time (s):
  // settling_time counts from segment_start, so a client can restate it from the onset.
  double segment_start{std::numeric_limits<double>::quiet_NaN()};
  double disturbance_onset{std::numeric_limits<double>::quiet_NaN()};
};

/// The metrics by name, in the wire format's order (every encoder, the OpenAPI schema and the
/// sweep summary read this list). segment_start and disturbance_onset are times, not metrics.
struct MetricField {
  const char* name;
  double AxisMetrics::*member;
};
inline constexpr std::array<MetricField, 15> kMetricFields = {{
    {"rise_time", &AxisMetrics::rise_time},
    {"settling_time", &AxisMetrics::settling_time},
    {"overshoot", &AxisMetrics::overshoot},
    {"steady_state_error", &AxisMetrics::steady_state_error},
    {"iae", &AxisMetrics::iae},
    {"ise", &AxisMetrics::ise},
    {"itae", &AxisMetrics::itae},
    {"effort", &AxisMetrics::effort},
    {"tv", &AxisMetrics::tv},
    {"peak_deviation", &AxisMetrics::peak_deviation},
    {"recovery_time", &AxisMetrics::recovery_time},
    {"peak_error", &AxisMetrics::peak_error},
    {"error_recovery_time", &AxisMetrics::error_recovery_time},
    {"onset_peak_deviation", &AxisMetrics::onset_peak_deviation},
    {"onset_recovery_time", &AxisMetrics::onset_recovery_time},
}};

/// Step-response and error metrics of one axis since the last reference change.
///  rise_time: 10 % -> 90 % of the step; settling_time: from the segment start to the last exit
///  from the band (fraction of the step); overshoot: % of the step beyond the target;
///  steady_state_error: ref - y at the latest sample; iae/ise/itae: integrals of |e|, e^2,
///  (t - t0)|e|; effort: integral of u^2; tv: sum |u_k - u_{k-1}|; after the last disturbance
///  onset t_d: peak_error = max |e| and error_recovery_time = from t_d to the last exit of |e|
///  from the recovery band (0 if never left; the raw figures, which count the settling error
///  that was already there), onset_peak_deviation = max |e - e(t_d)| and onset_recovery_time
///  likewise for |e - e(t_d)| (relative to the error at the onset: what a live session can
///  measure). peak_deviation and recovery_time stay NaN here: the counterfactual figures need a
///  second run (Counterfactual, sim.hpp). Step metrics are NaN when the step is below 1e-9.
class AxisMetricsAccumulator {
 public:
  /// Starts a new segment at t0 from value y0 towards the set-point `target`.
  void Start(double t0, double y0, double target, double band, double recovery_tol);
  /// Adds one sample at time t: measured y, error e = ref - y (wrapped for yaw), input u, and
  /// integration weight h (s). Pass u = NaN for an axis without its own input.
  void Add(double t, double y, double e, double u, double h) {
    const double ae = std::fabs(e);
    iae_ += ae * h;
    ise_ += e * e * h;
    itae_ += (t - t0_) * ae * h;
    if (std::isfinite(u)) {
      effort_ += u * u * h;
      if (std::isfinite(u_last_)) tv_ += std::fabs(u - u_last_);
      u_last_ = u;
    }
    if (has_step_) {
      if (rising_) {
        const double frac = (y - y0_) / step_;  // progress along the step
        if (std::isnan(t10_) && frac >= 0.1) t10_ = t;
        if (std::isnan(t90_) && frac >= 0.9) t90_ = t;
        rising_ = std::isnan(t10_) || std::isnan(t90_);
      }
      // The overshoot is a non-decreasing function of y in the step's direction (rounded
      // subtraction, division and product are monotonic), so its maximum is its value at the
      // extreme y: the same number as taking the maximum sample by sample.
      if (step_ > 0 ? y > y_ext_ : y < y_ext_) y_ext_ = y;
      if (ae > band_abs_) t_out_band_ = t;
    }
    if (!std::isnan(t_dist_)) {
      peak_ = std::max(peak_, ae);
      if (ae > recovery_tol_) t_out_recovery_ = t;
      const double ad = std::fabs(e - e_onset_);
      onset_peak_ = std::max(onset_peak_, ad);
      if (ad > recovery_tol_) t_out_onset_ = t;
    }
    t_last_ = t;
    e_last_ = e;
  }
  /// Marks a disturbance onset at t: peak deviation and recovery are measured from here on.
  void OnDisturbance(double t);
  AxisMetrics Result() const;
  double target() const { return target_; }

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double t0_{0}, y0_{0}, target_{0}, band_{0.02}, recovery_tol_{0.0175};
  double t_last_{kNaN}, e_last_{kNaN};
  double t10_{kNaN}, t90_{kNaN};
  double step_{0};           // target - y0
  bool has_step_{false};     // |step| > 1e-9
  bool rising_{true};        // 10 % or 90 % not reached yet
  double band_abs_{0};       // band |step|
  double y_ext_{-kInf};      // extreme y in the step's direction (max if step > 0, else min)
  double t_out_band_{kNaN};  // last time |e| > band |step|
  double iae_{0}, ise_{0}, itae_{0}, effort_{0}, tv_{0};
  double u_last_{kNaN};
  double t_dist_{kNaN}, peak_{0}, t_out_recovery_{kNaN};
  double e_onset_{0}, onset_peak_{0}, t_out_onset_{kNaN};
};

/// Peak and recovery of a deviation signal d(t) (the run minus its counterfactual) after an
/// onset at t_on: peak = max |d|, recovery = from t_on to the last exit of |d| from the band
/// (0 if never left, NaN if still out at the last sample).
class DeviationAccumulator {
 public:
  void Start(double t_on, double tol) {
    *this = DeviationAccumulator{};
    t_on_ = t_on;
    tol_ = tol;
  }
  void Add(double t, double d) {
    const double ad = std::fabs(d);
    if (!(ad <= peak_)) peak_ = ad;  // NaN propagates
    if (!(ad <= tol_)) t_out_ = t;
    t_last_ = t;
  }
  double peak() const { return std::isnan(t_last_) ? kNaN : peak_; }
  double recovery() const {
    if (std::isnan(t_last_)) return kNaN;
    if (std::isnan(t_out_)) return 0;
    return t_out_ < t_last_ ? t_out_ - t_on_ : kNaN;
  }

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double t_on_{kNaN}, tol_{0.0175}, peak_{0}, t_out_{kNaN}, t_last_{kNaN};
};

}  // namespace quadlab
