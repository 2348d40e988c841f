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
}

void AxisMetricsAccumulator::Add(double t, double y, double e, double u, double h) {
  const double ae = std::fabs(e);
  iae_ += ae * h;
  ise_ += e * e * h;
  itae_ += (t - t0_) * ae * h;
  if (std::isfinite(u)) {
    effort_ += u * u * h;
    if (std::isfinite(u_last_)) tv_ += std::fabs(u - u_last_);
    u_last_ = u;
  }
  const double step = target_ - y0_;
  if (std::fabs(step) > 1e-9) {
    const double frac = (y - y0_) / step;  // progress along the step
    if (std::isnan(t10_) && frac >= 0.1) t10_ = t;
    if (std::isnan(t90_) && frac >= 0.9) t90_ = t;
    max_beyond_ = std::max(max_beyond_, (frac - 1.0) * 100.0);
    if (ae > band_ * std::fabs(step)) t_out_band_ = t;
  }
  if (!std::isnan(t_dist_)) {
    peak_ = std::max(peak_, ae);
    if (ae > recovery_tol_) t_out_recovery_ = t;
  }
  t_last_ = t;
  e_last_ = e;
}

void AxisMetricsAccumulator::OnDisturbance(double t) {
  t_dist_ = t;
  peak_ = 0;
  t_out_recovery_ = kNaN;
}

AxisMetrics AxisMetricsAccumulator::Result() const {
  AxisMetrics m{kNaN, kNaN, kNaN, kNaN, iae_, ise_, itae_, kNaN, kNaN, kNaN, kNaN};
  if (std::isfinite(u_last_)) {
    m.effort = effort_;
    m.tv = tv_;
  }
  m.steady_state_error = e_last_;
  if (std::fabs(target_ - y0_) > 1e-9 && !std::isnan(t_last_)) {
    if (!std::isnan(t10_) && !std::isnan(t90_)) m.rise_time = t90_ - t10_;
    m.overshoot = max_beyond_;
    // Settled once inside the band after the last exit; never left the band: 0.
    if (std::isnan(t_out_band_)) {
      m.settling_time = 0;
    } else if (t_out_band_ < t_last_) {
      m.settling_time = t_out_band_ - t0_;
    }
  }
  if (!std::isnan(t_dist_) && !std::isnan(t_last_) && t_last_ >= t_dist_) {
    m.peak_deviation = peak_;
    if (std::isnan(t_out_recovery_)) {
      m.recovery_time = 0;
    } else if (t_out_recovery_ < t_last_) {
      m.recovery_time = t_out_recovery_ - t_dist_;
    }
  }
  return m;
}

}  // namespace quadlab
