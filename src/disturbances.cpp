#include "disturbances.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "format.hpp"

namespace quadlab {

namespace {

// splitmix64 finaliser: a good 64-bit mix, used as a counter-based generator.
std::uint64_t Mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
double Uniform01(std::uint64_t bits) {  // (0, 1], never 0 so log() is safe
  return (static_cast<double>(bits >> 11) + 1.0) * 0x1.0p-53;
}
}  // namespace

std::string_view DisturbanceKindId(DisturbanceKind k) {
  return kDisturbanceKindIds[static_cast<std::size_t>(k)];
}
std::optional<DisturbanceKind> ParseDisturbanceKind(std::string_view id) {
  for (std::size_t i = 0; i < kDisturbanceKindIds.size(); ++i)
    if (kDisturbanceKindIds[i] == id) return static_cast<DisturbanceKind>(i);
  return std::nullopt;
}
std::string_view ChannelId(Channel c) { return kChannelIds[static_cast<std::size_t>(c)]; }
std::optional<Channel> ParseChannel(std::string_view id) {
  for (std::size_t i = 0; i < kChannelIds.size(); ++i)
    if (kChannelIds[i] == id) return static_cast<Channel>(i);
  return std::nullopt;
}

std::string ValidateDisturbance(const DisturbanceSpec& s, std::string* field,
                                const DisturbanceLimits& lim) {
  auto bad = [&](const char* f, std::string msg) {
    if (field) *field = f;
    return msg;
  };
  if (!std::isfinite(s.magnitude) || std::fabs(s.magnitude) > lim.max_magnitude)
    return bad("magnitude", "magnitude must be finite, within +-" + FormatG(lim.max_magnitude));
  if ((s.kind == DisturbanceKind::kNoise || s.kind == DisturbanceKind::kDryden) && s.magnitude < 0)
    return bad("magnitude", "magnitude (standard deviation) must be >= 0");
  if (!std::isfinite(s.start) || s.start < 0 || s.start > lim.max_start)
    return bad("start", "start must be in [0, " + FormatG(lim.max_start) + "] s");
  if (std::isnan(s.duration) || s.duration <= 0)
    return bad("duration", "duration must be > 0 s (or null for until cleared)");
  if (s.kind == DisturbanceKind::kGust && !std::isfinite(s.duration))
    return bad("duration", "a gust needs a finite duration (its length)");
  if (!std::isfinite(s.frequency) || s.frequency < 0 || s.frequency > lim.max_frequency)
    return bad("frequency", "frequency must be in [0, " + FormatG(lim.max_frequency) + "] Hz");
  if (!std::isfinite(s.sample_time) || s.sample_time < lim.min_sample_time ||
      s.sample_time > lim.max_sample_time)
    return bad("sample_time", "sample_time must be in [" + FormatG(lim.min_sample_time) + ", " +
                                  FormatG(lim.max_sample_time) + "] s");
  if (!std::isfinite(s.tau) || s.tau < lim.min_tau || s.tau > lim.max_tau)
    return bad("tau",
               "tau must be in [" + FormatG(lim.min_tau) + ", " + FormatG(lim.max_tau) + "] s");
  return {};
}

double GaussianAt(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  const std::uint64_t a = Mix(seed ^ Mix(stream ^ Mix(index)));
  const std::uint64_t b = Mix(a);
  // Box-Muller, one of the pair.
  return std::sqrt(-2.0 * std::log(Uniform01(a))) * std::cos(2 * std::numbers::pi * Uniform01(b));
}

std::uint64_t DisturbanceSet::Add(const DisturbanceSpec& s) {
  items_.push_back({next_id_, s, -1, 0.0});
  return next_id_++;
}

bool DisturbanceSet::Remove(std::uint64_t id) {
  for (auto it = items_.begin(); it != items_.end(); ++it)
    if (it->id == id) {
      items_.erase(it);
      return true;
    }
  return false;
}

void DisturbanceSet::ResetTo(const std::vector<DisturbanceSpec>& keep) {
  items_.clear();
  next_id_ = 1;
  for (const auto& s : keep) Add(s);
}

void DisturbanceSet::Rewind() {
  for (ActiveDisturbance& a : items_) {
    a.last_sample = -1;
    a.value = 0;
    a.noise_valid = false;
  }
}

Disturbance DisturbanceSet::Evaluate(std::int64_t k, double h) {
  Disturbance d;
  const double t = static_cast<double>(k) * h;
  for (ActiveDisturbance& a : items_) {
    const DisturbanceSpec& s = a.spec;
    // Active on [start, start + duration); the step containing `start` is the first.
    const double since = t - s.start;
    if (since < -0.5 * h || since >= s.duration - 0.5 * h) continue;
    double v = 0;
    switch (s.kind) {
      case DisturbanceKind::kStep:
        v = s.magnitude;
        break;
      case DisturbanceKind::kImpulse:
        v = since < 0.5 * h ? s.magnitude / h : 0.0;  // delta v = magnitude in one step
        break;
      case DisturbanceKind::kGust:
        v = 0.5 * s.magnitude * (1 - std::cos(2 * std::numbers::pi * since / s.duration));
        break;
      case DisturbanceKind::kSine:
        v = s.magnitude * std::sin(2 * std::numbers::pi * s.frequency * since);
        break;
      case DisturbanceKind::kNoise: {
        const auto idx =
            static_cast<std::uint64_t>(std::floor(std::max(since, 0.0) / s.sample_time + 1e-9));
        if (!a.noise_valid || a.noise_index != idx) {  // a new sample: same value as before
          a.noise_value = GaussianAt(seed_, a.id, idx);
          a.noise_index = idx;
          a.noise_valid = true;
        }
        v = s.magnitude * a.noise_value;
        break;
      }
      case DisturbanceKind::kDryden: {
        // First-order Dryden form: x+ = phi x + sigma sqrt(1 - phi^2) n, phi = exp(-Ts / tau):
        // stationary rms sigma, correlation time tau, held for sample_time.
        const auto idx =
            static_cast<std::int64_t>(std::floor(std::max(since, 0.0) / s.sample_time + 1e-9));
        const double phi = std::exp(-s.sample_time / s.tau);
        const double w = std::sqrt(1 - phi * phi);
        while (a.last_sample < idx) {
          ++a.last_sample;
          const double n = GaussianAt(seed_, a.id, static_cast<std::uint64_t>(a.last_sample));
          a.value = a.last_sample == 0 ? n : phi * a.value + w * n;
        }
        v = s.magnitude * a.value;
        break;
      }
    }
    At(d, s.channel) += v;
  }
  return d;
}

bool DisturbanceSet::OnsetInStep(std::int64_t k, double h) const {
  const double t = static_cast<double>(k) * h;
  for (const ActiveDisturbance& a : items_) {
    if (a.spec.kind == DisturbanceKind::kNoise || a.spec.kind == DisturbanceKind::kDryden) continue;
    const double since = t - a.spec.start;
    if (since >= -0.5 * h && since < 0.5 * h) return true;
  }
  return false;
}

}  // namespace quadlab
