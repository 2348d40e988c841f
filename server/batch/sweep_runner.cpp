#include "sweep_runner.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

namespace quadlab {

std::vector<SweepMember> RunSweepParallel(const SweepSpec& spec, unsigned threads,
                                          const CancelFlag* cancel) {
  const std::size_t n = SweepSize(spec);
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = static_cast<unsigned>(std::min<std::size_t>(threads, n));
  std::vector<SweepMember> out(n);
  std::atomic<std::size_t> next{0};
  std::atomic<bool> cancelled{false};  // some member was skipped or stopped
  std::exception_ptr error;
  std::mutex error_mu;
  auto work = [&] {
    for (std::size_t i = next++; i < n; i = next++) {
      if (CancelRequested(cancel)) {  // between members
        cancelled = true;
        next = n;
        break;
      }
      try {
        out[i] = RunSweepMember(spec, i, cancel);
      } catch (const RunCancelled&) {
        cancelled = true;
        next = n;
        break;
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mu);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (cancelled) throw RunCancelled();
  if (error) std::rethrow_exception(error);
  return out;
}

Json SweepToJson(const SweepSpec& spec, const std::vector<SweepMember>& members,
                 const Envelope& env) {
  Json j;
  j["scenario"] = spec.config.scenario;
  j["duration"] = Num(spec.duration);
  j["size"] = members.size();
  j["counterfactual"] = spec.counterfactual;
  Json controllers = Json::array();
  for (ControllerKind k : spec.config.controllers) controllers.push_back(ControllerId(k));
  j["controllers"] = controllers;

  Json ms = Json::array();
  for (const SweepMember& m : members) {
    Json jm;
    jm["index"] = m.index;
    jm["set"] = m.set;
    jm["seed"] = m.seed;
    Json drawn = Json::object();
    for (const auto& [k, v] : m.drawn) drawn[k] = Num(v);
    jm["drawn"] = drawn;
    jm["status"] = std::string(RunStatusId(m.status));
    jm["failed"] = m.failed();  // some vehicle diverged or ran away
    jm["reason"] = m.divergence.empty() ? Json(nullptr) : Json(m.divergence);
    Json per = Json::array();
    for (std::size_t v = 0; v < m.metrics.size(); ++v) {
      Json jv = {{"controller", ControllerId(spec.config.controllers[v])}};
      AddFailureJson(jv, v < m.failures.size() ? m.failures[v] : VehicleFailure{});
      jv["metrics"] = MetricsToJson(m.metrics[v]);
      per.push_back(std::move(jv));
    }
    jm["vehicles"] = per;
    ms.push_back(std::move(jm));
  }
  j["members"] = std::move(ms);

  // Distribution of the main metrics over the members (src/sweep.hpp, SummarizeSweep).
  Json summary = Json::array();
  for (const SummaryRow& r : SummarizeSweep(spec, members))
    summary.push_back({{"controller", ControllerId(spec.config.controllers[r.vehicle])},
                       {"axis", kAxisNames[r.axis]},
                       {"metric", r.metric},
                       {"n", r.n},
                       {"mean", Num(r.mean)},
                       {"p5", Num(r.p5)},
                       {"p50", Num(r.p50)},
                       {"p95", Num(r.p95)}});
  j["summary"] = std::move(summary);

  Json e;
  Json t = Json::array();
  for (double x : env.t) t.push_back(Num(x));
  e["t"] = std::move(t);
  e["percentiles"] = kEnvelopePercentiles;
  Json vehicles = Json::array();
  for (std::size_t v = 0; v < env.bands.size(); ++v) {
    Json cols = Json::object();
    for (std::size_t c = 0; c < spec.envelope_columns.size(); ++c) {
      Json bands = Json::object();
      for (std::size_t p = 0; p < 5; ++p) {
        Json series = Json::array();
        for (double x : env.bands[v][c][p]) series.push_back(Num(x));
        // (not "p" + to_string(...): GCC 12 warns a false -Wrestrict on that concatenation)
        std::string key = std::to_string(static_cast<int>(kEnvelopePercentiles[p]));
        key.insert(key.begin(), 'p');
        bands[key] = std::move(series);
      }
      cols[spec.envelope_columns[c]] = std::move(bands);
    }
    vehicles.push_back(
        {{"controller", ControllerId(spec.config.controllers[v])}, {"columns", std::move(cols)}});
  }
  e["vehicles"] = std::move(vehicles);
  j["envelope"] = std::move(e);
  return j;
}

}  // namespace quadlab
