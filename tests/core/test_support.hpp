// Small helpers shared by the core tests (header only; tests/core/*.cpp are the test units).
#pragma once

#include <algorithm>
#include <cstddef>
#include <numbers>
#include <string>
#include <vector>

#include "sim.hpp"

namespace quadlab::test {

inline constexpr double kDeg = std::numbers::pi / 180.0;

/// Index of a series column by name (-1 if absent).
inline int ColumnIndex(const std::string& name) {
  const auto& cols = SampleColumns();
  const auto it = std::find(cols.begin(), cols.end(), name);
  return it == cols.end() ? -1 : static_cast<int>(it - cols.begin());
}

/// Values of one named column over the samples with t in [t0, t1].
inline std::vector<double> Window(const std::vector<Sample>& samples, const std::string& name,
                                  double t0, double t1) {
  const int c = ColumnIndex(name);
  std::vector<double> out;
  if (c < 0) return out;
  for (const Sample& s : samples)
    if (s.t >= t0 - 1e-9 && s.t <= t1 + 1e-9) out.push_back(SampleValue(s, c));
  return out;
}

inline double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

inline double MaxAbs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

inline double PeakToPeak(const std::vector<double>& v) {
  if (v.empty()) return 0;
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *hi - *lo;
}

/// The sample closest to time t.
inline const Sample& SampleAt(const std::vector<Sample>& samples, double t) {
  std::size_t best = 0;
  for (std::size_t i = 0; i < samples.size(); ++i)
    if (std::abs(samples[i].t - t) < std::abs(samples[best].t - t)) best = i;
  return samples[best];
}

}  // namespace quadlab::test
