#include "sweep.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

namespace quadlab {

namespace {

double UniformSym(std::uint64_t seed, std::uint64_t stream) {
  // A standard normal pushed through its CDF is uniform on (0, 1); map to (-1, 1).
  const double g = GaussianAt(seed, 0xC0FFEEull + stream, 0);
  return std::erf(g / std::sqrt(2.0));
}

std::int64_t PeriodSteps(double period, double base) {
  const double n = std::round(period / base);
  if (!(n >= 1) || std::fabs(n * base - period) > 1e-9 * std::max(1.0, period)) return -1;
  return static_cast<std::int64_t>(n);
}

}  // namespace

std::size_t SweepSize(const SweepSpec& s) {
  return std::max<std::size_t>(1, s.param_sets.size()) * std::max<std::size_t>(1, s.seeds);
}

std::string ValidateSweep(const SweepSpec& s) {
  try {
    Simulation sim(s.config);
    if (!std::isfinite(s.duration) || s.duration < 0) return "duration must be >= 0";
    Params base = sim.params();
    if (auto e = ApplyParamPatch(base, s.params); !e.empty()) return e[0].message;
    for (std::size_t i = 0; i < s.param_sets.size(); ++i) {
      Params p = base;
      if (auto e = ApplyParamPatch(p, s.param_sets[i]); !e.empty())
        return "param_sets[" + std::to_string(i) + "]: " + e[0].message;
    }
    // Member seeds are seed, seed + 1, ...: they must not wrap at 2^64 (issue 12).
    if (s.seeds > 1 && s.config.seed > UINT64_MAX - (s.seeds - 1))
      return "seed + seeds - 1 exceeds 2^64 - 1 (the member seeds would wrap)";
    const double r[] = {s.ranges.mass, s.ranges.inertia, s.ranges.drag, s.ranges.disturbance};
    for (double w : r)
      if (!std::isfinite(w) || w < 0 || w > kMaxUncertainty)
        return "uncertainty ranges must be in [0, 0.5]";
    if (PeriodSteps(s.envelope_period, s.config.sample_period) < 0)
      return "envelope_period must be a positive multiple of sample_period";
    const auto& cols = SampleColumns();
    for (const auto& c : s.envelope_columns)
      if (std::find(cols.begin(), cols.end(), c) == cols.end())
        return "unknown envelope column '" + c + "'";
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

double SweepSteps(std::size_t members, std::size_t controllers, double duration, double dt,
                  bool counterfactual) {
  return static_cast<double>(members) * static_cast<double>(controllers) *
         std::round(duration / dt) * (counterfactual ? 2.0 : 1.0);
}

SweepMember RunSweepMember(const SweepSpec& s, std::size_t index, const CancelFlag* cancel) {
  if (index >= SweepSize(s)) throw std::invalid_argument("sweep member index out of range");
  const std::size_t per_set = std::max<std::size_t>(1, s.seeds);
  SweepMember m;
  m.index = index;
  m.set = index / per_set;
  m.seed = s.config.seed + index % per_set;

  SimConfig cfg = s.config;
  cfg.seed = m.seed;
  Simulation sim(cfg);
  ParamPatch patch = s.params;
  if (!s.param_sets.empty())
    patch.insert(patch.end(), s.param_sets[m.set].begin(), s.param_sets[m.set].end());
  if (auto e = sim.Patch(patch); !e.empty()) throw std::invalid_argument(e[0].message);
  if (s.seeds > 0) {
    const PlantParams& pp = sim.params().plant;
    const double draws[3] = {s.ranges.mass * UniformSym(m.seed, 1),
                             s.ranges.inertia * UniformSym(m.seed, 2),
                             s.ranges.drag * UniformSym(m.seed, 3)};
    if (s.ranges.mass > 0) m.drawn.emplace_back("plant.dm", pp.dm + draws[0]);
    if (s.ranges.inertia > 0) m.drawn.emplace_back("plant.dI", pp.dI + draws[1]);
    if (s.ranges.drag > 0) m.drawn.emplace_back("plant.dK", pp.dK + draws[2]);
    if (auto e = sim.Patch(m.drawn); !e.empty()) throw std::invalid_argument(e[0].message);
  }
  sim.Reset();
  std::vector<DisturbanceSpec> dist = sim.scenario().disturbances;
  dist.insert(dist.end(), s.disturbances.begin(), s.disturbances.end());
  if (s.seeds > 0 && s.ranges.disturbance > 0) {
    const double scale = 1 + s.ranges.disturbance * UniformSym(m.seed, 4);
    for (auto& d : dist) d.magnitude *= scale;
  }
  sim.disturbances().ResetTo(dist);

  const double duration = s.duration > 0 ? s.duration : sim.scenario().duration;
  const auto steps = static_cast<std::int64_t>(std::llround(duration / sim.dt()));
  const std::int64_t every = PeriodSteps(s.envelope_period, sim.dt());
  if (every < 0) throw std::invalid_argument("envelope_period must be a multiple of dt");
  const auto& cols = SampleColumns();
  std::vector<std::size_t> col_idx;
  for (const auto& c : s.envelope_columns)
    col_idx.push_back(
        static_cast<std::size_t>(std::find(cols.begin(), cols.end(), c) - cols.begin()));
  const std::size_t nv = sim.vehicles().size();
  const auto npts = static_cast<std::size_t>(steps / every) + 1;
  m.traces.assign(nv, std::vector<std::vector<double>>(col_idx.size()));
  for (auto& v : m.traces)
    for (auto& c : v) c.reserve(npts);
  auto record = [&] {
    for (std::size_t i = 0; i < nv; ++i) {
      if (sim.vehicles()[i].failed()) {  // its trace ends where it failed
        for (std::size_t c = 0; c < col_idx.size(); ++c) m.traces[i][c].push_back(kNaN);
        continue;
      }
      const Sample smp = sim.MakeSample(i);
      for (std::size_t c = 0; c < col_idx.size(); ++c)
        m.traces[i][c].push_back(SampleValue(smp, col_idx[c]));
    }
  };
  record();
  std::unique_ptr<Counterfactual> cf;
  if (s.counterfactual) cf = std::make_unique<Counterfactual>(sim, duration);
  for (std::int64_t k = 1, to_record = every; k <= steps; ++k) {
    if (k % kCancelPollSteps == 0 && CancelRequested(cancel)) throw RunCancelled();
    if (!sim.diverged()) {
      sim.Step();
      if (cf) cf->Step(sim);
    }
    if (--to_record == 0) {  // k % every == 0, without a division every step
      record();
      to_record = every;
    }
  }
  m.status = sim.status();
  m.divergence = sim.divergence_reason();
  m.metrics.resize(nv);
  m.failures.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    for (int a = 0; a < 6; ++a) m.metrics[i][a] = sim.Metrics(i, a);
    if (cf) cf->Fill(i, m.metrics[i]);
    m.failures[i] = sim.vehicles()[i].failure;
  }
  return m;
}

Envelope ComputeEnvelope(const SweepSpec& s, const std::vector<SweepMember>& members) {
  Envelope env;
  if (members.empty()) return env;
  const std::size_t nv = members[0].traces.size();
  const std::size_t nc = s.envelope_columns.size();
  const std::size_t npts = nc ? members[0].traces[0][0].size() : 0;
  for (std::size_t k = 0; k < npts; ++k)
    env.t.push_back(static_cast<double>(k) * s.envelope_period);
  env.bands.assign(nv, std::vector<std::array<std::vector<double>, 5>>(nc));
  std::vector<double> column;
  column.reserve(members.size());
  for (std::size_t v = 0; v < nv; ++v)
    for (std::size_t c = 0; c < nc; ++c) {
      for (auto& b : env.bands[v][c]) b.resize(npts, kNaN);
      for (std::size_t k = 0; k < npts; ++k) {
        column.clear();
        for (const SweepMember& m : members) {
          const double x = m.traces[v][c][k];
          if (std::isfinite(x)) column.push_back(x);
        }
        if (column.empty()) continue;
        std::sort(column.begin(), column.end());
        for (std::size_t p = 0; p < 5; ++p)
          env.bands[v][c][p][k] = PercentileOfSorted(column, kEnvelopePercentiles[p]);
      }
    }
  return env;
}

double PercentileOfSorted(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return kNaN;
  // Linear interpolation between closest ranks.
  const double pos = p / 100.0 * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

std::vector<SummaryRow> SummarizeSweep(const SweepSpec& s,
                                       const std::vector<SweepMember>& members) {
  using M = double AxisMetrics::*;
  std::vector<std::pair<const char*, M>> names = {{"settling_time", &AxisMetrics::settling_time},
                                                  {"overshoot", &AxisMetrics::overshoot},
                                                  {"iae", &AxisMetrics::iae}};
  if (s.counterfactual) {
    names.emplace_back("peak_deviation", &AxisMetrics::peak_deviation);
    names.emplace_back("recovery_time", &AxisMetrics::recovery_time);
  } else {
    names.emplace_back("onset_peak_deviation", &AxisMetrics::onset_peak_deviation);
    names.emplace_back("onset_recovery_time", &AxisMetrics::onset_recovery_time);
  }
  std::vector<SummaryRow> rows;
  std::vector<double> vals;
  for (std::size_t v = 0; v < s.config.controllers.size(); ++v)
    for (int a = 0; a < 6; ++a)
      for (const auto& [name, field] : names) {
        vals.clear();
        for (const SweepMember& m : members) {
          const double x = m.metrics[v][a].*field;
          if (std::isfinite(x)) vals.push_back(x);
        }
        if (vals.empty()) continue;
        SummaryRow r;
        r.vehicle = v;
        r.axis = a;
        r.metric = name;
        r.n = vals.size();
        for (double x : vals) r.mean += x;
        r.mean /= static_cast<double>(vals.size());
        std::sort(vals.begin(), vals.end());
        r.p5 = PercentileOfSorted(vals, 5);
        r.p50 = PercentileOfSorted(vals, 50);
        r.p95 = PercentileOfSorted(vals, 95);
        rows.push_back(r);
      }
  return rows;
}

}  // namespace quadlab
