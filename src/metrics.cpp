#include "metrics.hpp"

#include <algorithm>
#include <cmath>

namespace quadlab {

void AxisMetricsAccumulator::Start(double t0, double y0, double target, double band,
                                   double recovery_tol) {
  *this = AxisMetricsAccumulator{};
  t0_ = t0;
  y0_ = y0;
  target_ = target;
  band_ = band;
  recovery_tol_ = recovery_tol;
  step_ = target - y0;
  has_step_ = std::fabs(step_) > 1e-9;
  band_abs_ = band * std::fabs(step_);
  y_ext_ = step_ > 0 ? -kInf : kInf;
}

void AxisMetricsAccumulator::OnDisturbance(double t) {
  t_dist_ = t;
  peak_ = 0;
  t_out_recovery_ = kNaN;
  // The error at the onset: that of the last sample (before anything was added, the error of
  // the segment's start).
  e_onset_ = std::isnan(e_last_) ? target_ - y0_ : e_last_;
  onset_peak_ = 0;
  t_out_onset_ = kNaN;
}

AxisMetrics AxisMetricsAccumulator::Result() const {
  AxisMetrics m{kNaN, kNaN, kNaN, kNaN, iae_, ise_, itae_, kNaN, kNaN,
                kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN,  kNaN};
  if (std::isfinite(u_last_)) {
    m.effort = effort_;
    m.tv = tv_;
  }
  m.steady_state_error = e_last_;
  m.segment_start = t0_;
  m.disturbance_onset = t_dist_;
  if (std::fabs(target_ - y0_) > 1e-9 && !std::isnan(t_last_)) {
    if (!std::isnan(t10_) && !std::isnan(t90_)) m.rise_time = t90_ - t10_;
    // max(0, overshoot of every sample): the maximum is that of the extreme sample.
    m.overshoot = std::max(0.0, ((y_ext_ - y0_) / step_ - 1.0) * 100.0);
    // Settled once inside the band after the last exit; never left the band: 0.
    if (std::isnan(t_out_band_)) {
      m.settling_time = 0;
    } else if (t_out_band_ < t_last_) {
      m.settling_time = t_out_band_ - t0_;
    }
  }
  if (!std::isnan(t_dist_) && !std::isnan(t_last_) && t_last_ >= t_dist_) {
    m.peak_error = peak_;
    if (std::isnan(t_out_recovery_)) {
      m.error_recovery_time = 0;
    } else if (t_out_recovery_ < t_last_) {
      m.error_recovery_time = t_out_recovery_ - t_dist_;
    }
    m.onset_peak_deviation = onset_peak_;
    if (std::isnan(t_out_onset_)) {
      m.onset_recovery_time = 0;
    } else if (t_out_onset_ < t_last_) {
      m.onset_recovery_time = t_out_onset_ - t_dist_;
    }
  }
  return m;
}

}  // namespace quadlab
