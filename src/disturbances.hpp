// Disturbance signals (DESIGN.md §4): deterministic for a given seed, evaluated once per physics
// step and held over it, so every vehicle of a comparison sees the very same realisation.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "model.hpp"

namespace quadlab {

enum class DisturbanceKind { kStep = 0, kImpulse, kGust, kSine, kNoise, kDryden };
/// The wire names of the kinds and channels, in enum order (the one list of each).
inline constexpr std::array<std::string_view, 6> kDisturbanceKindIds = {
    "step", "impulse", "gust", "sine", "noise", "dryden"};
inline constexpr std::array<std::string_view, 6> kChannelIds = {"x",    "y",     "z",
                                                                "roll", "pitch", "yaw"};
std::string_view DisturbanceKindId(DisturbanceKind k);  // "step", "impulse", "gust", ...
std::optional<DisturbanceKind> ParseDisturbanceKind(std::string_view id);
std::string_view ChannelId(Channel c);  // "x", "y", "z", "roll", "pitch", "yaw"
std::optional<Channel> ParseChannel(std::string_view id);

inline constexpr double kForever = std::numeric_limits<double>::infinity();

/// What a disturbance is. Units follow the channel: m/s^2 (x, y, z) or rad/s^2 (roll...).
///  step:    magnitude from start for duration
///  impulse: a velocity change of `magnitude` (m/s or rad/s) in the one physics step at start
///  gust:    magnitude/2 (1 - cos(2 pi (t - start)/duration)), one bump of length duration
///  sine:    magnitude sin(2 pi frequency (t - start))
///  noise:   white Gaussian, standard deviation magnitude, a new sample every sample_time
///  dryden:  Dryden-spectrum (first-order) coloured noise of rms magnitude, correlation time tau
struct DisturbanceSpec {
  DisturbanceKind kind{DisturbanceKind::kStep};
  Channel channel{Channel::kRoll};
  double magnitude{1};
  double start{0};            // s
  double duration{kForever};  // s (gust: the bump's length)
  double frequency{1};        // Hz (sine)
  double sample_time{0.01};   // s (noise, dryden)
  double tau{1.0};            // s (dryden correlation time L/V)
};

/// Limits used to validate a spec (also exported by the API schema).
struct DisturbanceLimits {
  double max_magnitude{1000};
  double max_frequency{100};
  double min_sample_time{0.001}, max_sample_time{1};
  double min_tau{0.01}, max_tau{100};
  double max_start{1e6};
};
/// Empty if the spec is valid, else a message naming the bad field (written to *field).
std::string ValidateDisturbance(const DisturbanceSpec& s, std::string* field = nullptr,
                                const DisturbanceLimits& lim = {});

struct ActiveDisturbance {
  std::uint64_t id;
  DisturbanceSpec spec;
  // Dryden filter state (advanced sequentially, reset with the set).
  std::int64_t last_sample{-1};
  double value{0};
  // Noise: the sample held over the current sample_time, so that GaussianAt (log, sqrt, cos)
  // runs once per sample instead of once per physics step. Invalid after set_seed.
  bool noise_valid{false};
  std::uint64_t noise_index{0};
  double noise_value{0};
};

/// The disturbances of one simulation.
class DisturbanceSet {
 public:
  explicit DisturbanceSet(std::uint64_t seed = 1) : seed_(seed) {}
  std::uint64_t Add(const DisturbanceSpec& s);  // returns the new id (1, 2, ...)
  bool Remove(std::uint64_t id);
  void Clear() { items_.clear(); }
  /// Back to t = 0: filter states cleared, ids restart, list replaced by `keep`.
  void ResetTo(const std::vector<DisturbanceSpec>& keep);
  /// Back to t = 0 with the same list and ids: filter and sample states cleared.
  void Rewind();
  const std::vector<ActiveDisturbance>& items() const { return items_; }
  std::uint64_t seed() const { return seed_; }
  void set_seed(std::uint64_t s) {
    seed_ = s;
    for (ActiveDisturbance& a : items_) a.noise_valid = false;  // held samples are the old seed's
  }

  /// The disturbance held over the step [t, t + h), t = k h.
  Disturbance Evaluate(std::int64_t k, double h);
  /// True if some deterministic (non-noise) disturbance starts in the step [k h, (k+1) h).
  bool OnsetInStep(std::int64_t k, double h) const;

 private:
  std::uint64_t seed_;
  std::uint64_t next_id_{1};
  std::vector<ActiveDisturbance> items_;
};

/// Standard normal sample that depends only on (seed, stream, index): counter-based, so noise
/// does not depend on the order in which signals are evaluated.
double GaussianAt(std::uint64_t seed, std::uint64_t stream, std::uint64_t index);

}  // namespace quadlab
