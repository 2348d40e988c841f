#include "session.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "gainset.hpp"
#include "session_events.hpp"

namespace quadlab {

// ---------------------------------------------------------------------------------------------
// Session

Session::Session(std::string id, std::unique_ptr<Simulation> sim, const SessionSpec& spec,
                 const SessionOptions& opt)
    : id_(std::move(id)), opt_(opt), hub_(std::make_shared<SseHub>()), sim_(std::move(sim)) {
  realtime_ = spec.realtime;
  paused_ = !spec.realtime;
  time_scale_ = spec.time_scale;
  rtf_ = paused_ ? 0 : time_scale_;
  ResetHistoryLocked();
  PublishFrameLocked();
}

Session::~Session() { Stop(); }

void Session::Start() {
  std::lock_guard lk(m_);
  if (thread_.joinable() || stop_) return;
  thread_ = std::thread([this] { Run(); });
}

void Session::Stop() {
  {
    std::lock_guard lk(m_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable() && thread_.get_id() != std::this_thread::get_id()) thread_.join();
  hub_->Close();
}

void Session::Run() {
  using Clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / std::max(1.0, opt_.frame_rate)));
  // A command (wake_) publishes a frame at once instead of at the next tick, but not sooner
  // than a quarter period after the previous frame: commands reach the page within a few ms,
  // and a client spamming commands cannot multiply the frame rate by more than 4.
  const auto min_gap = period / 4;
  auto last = Clock::now();
  auto next = last + period;
  std::unique_lock lk(m_);
  while (!stop_) {
    cv_.wait_until(lk, next, [&] { return stop_ || wake_; });
    if (stop_) break;
    bool early = false;
    if (wake_ && Clock::now() < next) {
      const auto earliest = std::min(next, last + min_gap);
      cv_.wait_until(lk, earliest, [&] { return stop_; });
      if (stop_) break;
      early = Clock::now() < next;
    }
    wake_ = false;
    const auto now = Clock::now();
    const double wall = std::chrono::duration<double>(now - last).count();
    last = now;
    if (!early) {
      next += period;
      if (next <= now) next = now + period;  // missed ticks are skipped, not replayed
    }
    const bool running = !paused_ && !sim_->diverged();
    std::int64_t n = 0;
    if (running) {
      // Catch-up is capped: after a long stall the sim skips ahead in wall time, it does not
      // fast-forward through the backlog.
      budget_ += std::min(wall, opt_.max_catchup) * time_scale_;
      n = static_cast<std::int64_t>(std::floor(budget_ / sim_->dt() + 1e-9));
      budget_ -= static_cast<double>(n) * sim_->dt();
      AdvanceLocked(n);
    } else {
      budget_ = 0;
    }
    if (wall > 0 && running) {
      // Measured real-time factor: sim seconds per wall second, smoothed over ~0.5 s.
      const double inst = static_cast<double>(n) * sim_->dt() / wall;
      const double a = 1 - std::exp(-wall / 0.5);
      rtf_ += a * (inst - rtf_);
    }
    if (running || dirty_) PublishFrameLocked();
  }
}

void Session::WakeLocked() {
  dirty_ = true;
  wake_ = true;
  cv_.notify_all();  // the session thread re-checks once the caller releases m_
}

SessionStatus Session::StatusLocked() const {
  if (sim_->diverged()) return SessionStatus::kDiverged;
  if (paused_) return SessionStatus::kPaused;
  return sim_->any_failed() ? SessionStatus::kPartial : SessionStatus::kRunning;
}

void Session::AdvanceLocked(std::int64_t steps) {
  for (std::int64_t k = 0; k < steps && !sim_->diverged(); ++k) {
    if (sim_->Step()) RecordSamplesLocked();
    if (sim_->failed_count() != failed_seen_) {
      // A vehicle failed (diverged or ran away): one status event per failure, at once.
      failed_seen_ = sim_->failed_count();
      dirty_ = true;
      if (sim_->diverged()) {
        was_diverged_ = true;
        rtf_ = 0;
        PublishStatusLocked("diverged");
      } else {
        PublishStatusLocked("vehicle_failed");
      }
    }
  }
}

void Session::RecordSamplesLocked() {
  const std::size_t nv = sim_->vehicles().size();
  for (std::size_t i = 0; i < nv; ++i) {
    if (sim_->vehicles()[i].failed()) continue;  // its history ends where it failed
    Sample s = sim_->MakeSample(i);
    auto& p = pending_[i];
    if (p.size() >= 4096) p.erase(p.begin(), p.begin() + 2048);  // bounded (long "step")
    p.push_back(s);
    auto& h = history_[i];
    h.push_back(s);
    while (h.size() > history_cap_) h.pop_front();
  }
}

FrameMeta Session::MetaLocked() const {
  FrameMeta m;
  m.session = id_;
  m.seq = seq_;
  m.status = StatusLocked();
  m.reason = sim_->divergence_reason();
  m.time_scale = time_scale_;
  const SessionStatus st = StatusLocked();
  m.rtf = st == SessionStatus::kRunning || st == SessionStatus::kPartial ? rtf_ : 0.0;
  m.realtime = realtime_;
  return m;
}

void Session::PublishFrameLocked() {
  ++seq_;
  // A frame carries at most the last 256 samples per vehicle (a long "step" is summarised;
  // the full record is in the history).
  constexpr std::size_t kMaxFrameSamples = 256;
  for (auto& p : pending_)
    if (p.size() > kMaxFrameSamples) p.erase(p.begin(), p.end() - kMaxFrameSamples);
  const std::string data = EncodeFrame(*sim_, MetaLocked(), pending_);
  hub_->PublishFrame(seq_, std::make_shared<const std::string>(FormatSse("frame", data, seq_)));
  for (auto& p : pending_) p.clear();
  dirty_ = false;
}

SessionState Session::StateLocked() const {
  SessionState s;
  s.session = id_;
  s.status = StatusLocked();
  if (sim_->any_failed()) s.reason = sim_->divergence_reason();
  for (const Vehicle& v : sim_->vehicles()) s.vehicles.push_back({v.kind, v.failure});
  s.t = sim_->time();
  s.time_scale = time_scale_;
  s.realtime = realtime_;
  s.scenario = sim_->config().scenario;
  s.seq = seq_;
  return s;
}

void Session::PublishStatusLocked(std::string_view why) {
  hub_->PublishEvent(std::make_shared<const std::string>(
      FormatSse("status", EncodeStatusEvent(StateLocked(), why))));
}

void Session::PublishParamsLocked() {
  hub_->PublishEvent(std::make_shared<const std::string>(
      FormatSse("params", EncodeParamsEvent(id_, sim_->params()))));
}

void Session::ResetHistoryLocked() {
  const std::size_t nv = sim_->vehicles().size();
  pending_.assign(nv, {});
  history_.assign(nv, {});
  history_cap_ = static_cast<std::size_t>(
      std::max(1.0, std::ceil(opt_.history_seconds / sim_->sample_period())));
  budget_ = 0;
  was_diverged_ = false;
  failed_seen_ = sim_->failed_count();
  dirty_ = true;
  // The sample at t = 0, so that history and plots start at the start.
  if (sim_->step_index() == 0) {
    for (std::size_t i = 0; i < nv; ++i) {
      Sample s = sim_->MakeSample(i);
      pending_[i].push_back(s);
      history_[i].push_back(s);
    }
  }
}

SessionInfo Session::Info() const {
  std::lock_guard lk(m_);
  SessionInfo s;
  s.id = id_;
  s.scenario = sim_->config().scenario;
  s.controllers = sim_->config().controllers;
  s.t = sim_->time();
  s.status = StatusLocked();
  s.time_scale = time_scale_;
  s.seed = sim_->config().seed;
  s.realtime = realtime_;
  s.streams = streams.load();
  s.touched = touched_;
  return s;
}

double Session::Time() const {
  std::lock_guard lk(m_);
  return sim_->time();
}

Params Session::CurrentParams() const {
  std::lock_guard lk(m_);
  NoteReadLocked();
  return sim_->params();
}

GainSetRecord Session::GainSetSnapshot() const {
  std::lock_guard lk(m_);
  GainSetRecord r;
  // (Appended in two steps: GCC 12 reports a false -Wrestrict for "," + std::string(...).)
  for (auto k : sim_->config().controllers) {
    if (!r.controllers.empty()) r.controllers += ',';
    r.controllers += ControllerId(k);
  }
  r.scenario = sim_->config().scenario;
  r.values = GainValuesOf(sim_->params());
  return r;
}

ParamHistory Session::ParamChanges() const {
  std::lock_guard lk(m_);
  ParamHistory h = changes_.View();
  h.session = id_;
  return h;
}

std::uint64_t Session::param_version() const {
  std::lock_guard lk(m_);
  return param_version_;
}

void Session::SetValuesLocked(const Params& values, const std::string& source,
                              const std::string& note) {
  const Params before = sim_->params();
  sim_->params() = values;
  changes_.Record(before, values, sim_->time(), source, note, false);
  ++param_version_;
  PublishParamsLocked();
}

Result<PatchOutcome> Session::PatchParams(const ParamPatchRequest& req, const std::string& source,
                                          const std::string& role) {
  std::lock_guard lk(m_);
  return PatchParamsLocked(req, source, role);
}

Result<PatchOutcome> Session::PatchParamsFrom(
    const std::function<Result<ParamPatchRequest>(const Params&)>& make, const std::string& source,
    const std::string& role) {
  std::lock_guard lk(m_);
  auto req = make(sim_->params());
  if (!req) return req.error();
  return PatchParamsLocked(req.value(), source, role);
}

Result<PatchOutcome> Session::PatchParamsLocked(const ParamPatchRequest& req,
                                                const std::string& source,
                                                const std::string& role) {
  changes_.SetRole(role);
  const Params before = sim_->params();
  if (auto e = ApplyPatchRequest(sim_->params(), req)) return *e;
  // A gain-set apply is one change of its own; page and script edits merge into drags.
  const bool is_gainset = source.rfind("gainset:", 0) == 0;
  changes_.Record(before, sim_->params(), sim_->time(), is_gainset ? "gainset" : source,
                  is_gainset ? source.substr(8) : std::string(), !is_gainset);
  ++param_version_;
  PatchOutcome out;
  out.session = id_;
  for (const auto& [k, v] : req.values) {
    if (const ParamInfo* info = FindParam(k))
      out.changed.emplace_back(k, GetParam(sim_->params(), *info));
  }
  touched_ = true;
  PublishParamsLocked();
  WakeLocked();
  return out;
}

ReferenceOutcome Session::SetReference(const ReferencePatch& r) {
  std::lock_guard lk(m_);
  const Reference ref = ApplyReferencePatch(sim_->CurrentReference(), r);
  ReferenceTrajectory traj;
  traj.kind = ReferenceTrajectory::Kind::kSetpoint;
  traj.x = ref.x;
  traj.y = ref.y;
  traj.z = ref.z;
  traj.yaw = ref.yaw;
  sim_->SetReference(traj);
  touched_ = true;
  WakeLocked();
  return ReferenceOutcome{id_, sim_->CurrentReference()};
}

DisturbanceList Session::Disturbances() const {
  std::lock_guard lk(m_);
  NoteReadLocked();
  return DisturbanceList{sim_->time(), sim_->disturbances().items()};
}

Result<std::uint64_t> Session::AddDisturbance(const DisturbanceSpec& s) {
  std::lock_guard lk(m_);
  if (sim_->disturbances().items().size() >= opt_.max_disturbances) {
    return MakeError(503, "limit_reached",
                     "at most " + std::to_string(opt_.max_disturbances) +
                         " disturbances per session; clear some first");
  }
  const std::uint64_t id = sim_->disturbances().Add(s);
  touched_ = true;
  WakeLocked();
  return id;
}

bool Session::RemoveDisturbance(std::uint64_t id) {
  std::lock_guard lk(m_);
  const bool ok = sim_->disturbances().Remove(id);
  if (ok) {
    touched_ = true;
    WakeLocked();
  }
  return ok;
}

void Session::ClearDisturbances() {
  std::lock_guard lk(m_);
  sim_->disturbances().Clear();
  touched_ = true;
  WakeLocked();
}

Result<ControlOutcome> Session::Control(const ControlRequest& c, const std::string& role) {
  using A = ControlRequest::Action;
  std::lock_guard lk(m_);
  changes_.SetRole(role);
  if (c.if_unused) {
    // Only a session nobody uses: never changed by a request, no other stream than the
    // caller's, no read for a while. Such a reset does not count as a change either.
    const bool recent_read = last_read_ != std::chrono::steady_clock::time_point{} &&
                             std::chrono::steady_clock::now() - last_read_ < kReadKeepsInUse;
    const bool unused = !touched_ && streams.load() <= 1 && !recent_read;
    if (unused) {
      sim_->Reset();
      ResetHistoryLocked();
      if (!paused_) rtf_ = time_scale_;
      WakeLocked();
      PublishStatusLocked("reset");
    }
    return ControlOutcome{StateLocked(), unused};
  }
  if ((c.action == A::kResume || c.action == A::kStep) && sim_->diverged()) {
    return MakeError(409, "conflict",
                     "session diverged (" + sim_->divergence_reason() + "); reset it first",
                     "action");
  }
  if (c.action == A::kLoad) {
    // Build first: a rejected load changes nothing.
    SimConfig cfg = sim_->config();
    const bool same_scenario = !c.scenario || *c.scenario == cfg.scenario;
    if (c.scenario) cfg.scenario = *c.scenario;
    if (c.controllers) cfg.controllers = *c.controllers;
    if (c.seed) cfg.seed = *c.seed;
    std::unique_ptr<Simulation> next;
    try {
      // Same scenario: keep the tuned parameters; a new scenario brings its own.
      next = same_scenario ? std::make_unique<Simulation>(cfg, sim_->params())
                           : std::make_unique<Simulation>(cfg);
    } catch (const std::invalid_argument& e) {
      return MakeError(422, "invalid", e.what());
    }
    const Params before = sim_->params();
    sim_ = std::move(next);
    ResetHistoryLocked();
    changes_.Record(before, sim_->params(), 0.0, "load", cfg.scenario, false);
    ++param_version_;
    PublishParamsLocked();
  }
  if (c.action == A::kUndo || c.action == A::kRedo || c.action == A::kRevert) {
    Params target = sim_->params();
    std::string note;
    if (c.action == A::kRevert) {
      if (!changes_.ValuesAt(c.revert_to, &target))
        return MakeError(404, "not_found",
                         "no applied change " + std::to_string(c.revert_to) + " in the history",
                         "to");
      // Returning to a point is itself one change (so it can be undone).
      note = "to #" + std::to_string(c.revert_to);
      SetValuesLocked(target, "revert", note);
    } else {
      const bool undo = c.action == A::kUndo;
      const ParamChange* rec = undo ? changes_.UndoTarget() : changes_.RedoTarget();
      if (!rec)
        return MakeError(409, "conflict", undo ? "nothing to undo" : "nothing to redo", "action");
      for (const auto& k : rec->keys) FindParam(k.key)->ref(target) = undo ? k.before : k.after;
      sim_->params() = target;
      changes_.MoveCursor(undo ? -1 : +1);
      ++param_version_;
      PublishParamsLocked();
    }
  }
  touched_ = true;  // every other accepted control request is a change
  if (c.time_scale) time_scale_ = *c.time_scale;
  switch (c.action) {
    case A::kPause:
      paused_ = true;
      rtf_ = 0;
      break;
    case A::kResume:
      if (paused_) {
        paused_ = false;
        budget_ = 0;
        rtf_ = time_scale_;
      }
      break;
    case A::kReset:
      sim_->Reset();
      ResetHistoryLocked();
      if (!paused_) rtf_ = time_scale_;
      break;
    case A::kStep:
      paused_ = true;
      rtf_ = 0;
      AdvanceLocked(c.steps);
      break;
    case A::kLoad:
    case A::kNone:
    case A::kUndo:
    case A::kRedo:
    case A::kRevert:
      break;
  }
  WakeLocked();
  const std::string why =
      c.action == A::kNone ? std::string("time_scale") : std::string(ActionId(c.action));
  PublishStatusLocked(why);
  return ControlOutcome{StateLocked(), std::nullopt};
}

std::vector<SeriesResult> Session::History(double since, BatchMeta* meta) const {
  std::lock_guard lk(m_);
  NoteReadLocked();
  std::vector<SeriesResult> out;
  const auto& vs = sim_->vehicles();
  for (std::size_t i = 0; i < vs.size() && i < history_.size(); ++i) {
    SeriesResult r{vs[i].kind, {}, {}};
    const auto& h = history_[i];
    auto it = std::upper_bound(h.begin(), h.end(), since,
                               [](double t, const Sample& s) { return t < s.t; });
    r.samples.assign(it, h.end());
    for (int a = 0; a < 6; ++a) r.metrics[a] = sim_->Metrics(i, a);
    r.failure = vs[i].failure;
    out.push_back(std::move(r));
  }
  if (meta) *meta = MetaOf(*sim_, sim_->time());
  return out;
}

}  // namespace quadlab
