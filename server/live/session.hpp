// Live sessions (DESIGN.md §8): one simulation thread per session, paced by a steady clock, and
// the SSE hub that fans its frames out. No sockets here: the HTTP layer only reads the hub.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "gainset_store.hpp"
#include "messages.hpp"
#include "session_types.hpp"
#include "sim.hpp"

namespace quadlab {

/// Latest frame plus a short log of params/status events, each preformatted once as an SSE
/// message and shared by every client. A client that falls behind skips to the newest frame;
/// the event log is bounded, so nothing queues without bound.
class SseHub {
 public:
  struct Cursor {
    std::uint64_t frame_seq{0};  // last frame sent (0: none yet)
    std::uint64_t event_seq{0};  // last event sent
  };
  using Message = std::shared_ptr<const std::string>;

  /// `sse` is the complete SSE message ("event: frame\nid: N\ndata: ...\n\n").
  void PublishFrame(std::uint64_t seq, Message sse);
  void PublishEvent(Message sse);
  /// A cursor for a new client: the latest frame comes at once, older events never.
  Cursor NewCursor() const;
  /// Waits up to `timeout` for messages newer than `c`, appends them (events first, then the
  /// latest frame) to `out` and advances `c`. Returns false once the hub is closed.
  bool Wait(Cursor& c, std::chrono::milliseconds timeout, std::vector<Message>& out);
  void Close();
  bool closed() const;
  std::uint64_t frame_seq() const;

  static constexpr std::size_t kMaxEvents = 64;

 private:
  mutable std::mutex m_;
  std::condition_variable cv_;
  Message frame_;
  std::uint64_t frame_seq_{0};
  std::deque<std::pair<std::uint64_t, Message>> events_;
  std::uint64_t event_seq_{0};
  bool closed_{false};
};

/// Formats one SSE message: `event: <event>\n[id: <id>\n]data: <data>\n\n`.
std::string FormatSse(std::string_view event, std::string_view data, std::uint64_t id = 0);

struct SessionOptions {
  double history_seconds{120};       // ring buffer length (sim time)
  std::size_t max_disturbances{64};  // per session
  double frame_rate{60};             // Hz
  double max_catchup{0.25};          // wall seconds of lag made up at most; beyond: skipped
  DecodeLimits limits{};
};

/// The change history of a session: a bounded ring with an undo cursor. Records before the
/// cursor are applied, records from it on have been undone (redo re-applies them); a new
/// change drops the undone ones. Consecutive changes of the same keys from the same source
/// within `merge_window` merge into one record (one slider drag = one undo).
class ChangeHistory {
 public:
  static constexpr std::size_t kCapacity = 1000;
  static constexpr double kMergeWindow = 1.0;  // s

  /// Records the difference between `before` and `after` (no record if nothing changed).
  void Record(const Params& before, const Params& after, double t, const std::string& source,
              const std::string& note, bool mergeable,
              std::chrono::steady_clock::time_point now = std::chrono::steady_clock::now());
  /// The record undo would revert / redo would re-apply (nullptr if none).
  const ParamChange* UndoTarget() const;
  const ParamChange* RedoTarget() const;
  void MoveCursor(int delta) {
    cursor_ = static_cast<std::size_t>(static_cast<long>(cursor_) + delta);
  }
  /// The values of `current` as they were right after change `id` (0: before the first kept
  /// change); false if `id` is not an applied record in the ring.
  bool ValuesAt(std::uint64_t id, Params* current) const;
  void Clear();
  /// The kept records and the cursor (ParamHistory, session left empty).
  ParamHistory View() const;
  std::size_t size() const { return ring_.size(); }
  std::size_t cursor() const { return cursor_; }
  /// The role of whoever makes the next recorded change (issue 20); Record takes it and
  /// clears it. Records of different roles never merge.
  void SetRole(std::string role) { role_ = std::move(role); }

 private:
  std::string role_;
  std::deque<ParamChange> ring_;
  std::size_t cursor_{0};
  std::uint64_t next_id_{1};
};

/// One live simulation. Every public method is thread-safe; commands are applied under the
/// session mutex, so always between two physics steps. Answers are plain structs
/// (session_types.hpp); the handlers encode them (wire/session_codec.hpp).
class Session {
 public:
  /// `sim` is already built and validated (SessionManager::Create).
  Session(std::string id, std::unique_ptr<Simulation> sim, const SessionSpec& spec,
          const SessionOptions& opt);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  void Start();
  /// Stops the thread and closes the hub (open streams end). Idempotent.
  void Stop();

  const std::string& id() const { return id_; }
  std::shared_ptr<SseHub> hub() const { return hub_; }
  SessionInfo Info() const;
  double Time() const;

  /// The snapshot (GET /api/sessions/{id}): f(sim, meta) under the session mutex with the
  /// frame's meta, to be encoded by the caller with the samples of no frame (EncodeFrame).
  template <class F>
  void WithFrame(F&& f) const {
    std::lock_guard<std::mutex> lock(m_);
    NoteReadLocked();
    f(static_cast<const Simulation&>(*sim_), MetaLocked());
  }
  /// The current parameter values.
  Params CurrentParams() const;
  /// All or nothing; on success publishes `event: params` and returns the changed values.
  /// `source` names who made the change (X-QuadLab-Source: page, script, gainset, ...).
  /// `role`: the caller's (operator, local), kept in the change history (issue 20).
  Result<PatchOutcome> PatchParams(const ParamPatchRequest& req, const std::string& source = "api",
                                   const std::string& role = "");
  /// PatchParams with the patch made from the current parameters under the same lock (no
  /// change can slip in between): tuning by bandwidth reads the alphas and deltas it matches.
  Result<PatchOutcome> PatchParamsFrom(
      const std::function<Result<ParamPatchRequest>(const Params&)>& make,
      const std::string& source = "api", const std::string& role = "");
  /// The current controller values with the session's controllers and scenario (a gain set
  /// without a name).
  GainSetRecord GainSetSnapshot() const;
  ReferenceOutcome SetReference(const ReferencePatch& r);
  DisturbanceList Disturbances() const;
  Result<std::uint64_t> AddDisturbance(const DisturbanceSpec& s);
  bool RemoveDisturbance(std::uint64_t id);
  void ClearDisturbances();
  /// GET .../params/history: the change history and its undo cursor (docs/api.md).
  ParamHistory ParamChanges() const;
  /// Counts every accepted parameter change (the autosaver saves when it moves).
  std::uint64_t param_version() const;
  /// pause / resume / reset / step / load / time_scale / undo / redo / revert. Returns the new
  /// status.
  Result<ControlOutcome> Control(const ControlRequest& c, const std::string& role = "");
  /// Recorded samples with t > since, per vehicle, with current metrics; and the run's meta.
  std::vector<SeriesResult> History(double since, BatchMeta* meta) const;

  std::atomic<std::size_t> streams{0};  // open SSE streams (bookkeeping for the list)

  /// How long a read (params, disturbances, history, snapshot) counts as "in use" for a reset
  /// with `if_unused`.
  static constexpr std::chrono::seconds kReadKeepsInUse{10};

  /// Runs f(const Simulation&) under the session mutex, i.e. between two physics steps: a
  /// consistent view of parameters, reference and vehicle states (POST /api/analyze).
  template <class F>
  void WithSimulation(F&& f) const {
    std::lock_guard<std::mutex> lock(m_);
    f(static_cast<const Simulation&>(*sim_));
  }

 private:
  void Run();
  // Everything below with m_ held.
  SessionStatus StatusLocked() const;
  void AdvanceLocked(std::int64_t steps);
  void RecordSamplesLocked();
  void PublishFrameLocked();
  void WakeLocked();  // dirty_ and wake the session thread
  void PublishStatusLocked(std::string_view why);
  void PublishParamsLocked();
  /// Applies `values` (already valid) as one recorded change from `source`.
  Result<PatchOutcome> PatchParamsLocked(const ParamPatchRequest& req, const std::string& source,
                                         const std::string& role);
  void SetValuesLocked(const Params& values, const std::string& source, const std::string& note);
  void ResetHistoryLocked();
  SessionState StateLocked() const;
  FrameMeta MetaLocked() const;

  const std::string id_;
  const SessionOptions opt_;
  std::shared_ptr<SseHub> hub_;

  mutable std::mutex m_;
  std::condition_variable cv_;
  std::unique_ptr<Simulation> sim_;
  bool paused_{false};
  bool realtime_{true};
  bool was_diverged_{false};
  std::size_t failed_seen_{0};  // failed vehicles already announced by a status event
  bool dirty_{true};            // something changed: publish a frame even when paused
  bool wake_{false};            // a command came: publish the next frame now, not at the next tick
  double time_scale_{1};
  double rtf_{0};
  double budget_{0};  // sim seconds owed to the wall clock
  std::uint64_t seq_{0};
  std::vector<std::vector<Sample>> pending_;  // per vehicle, since the last frame
  std::vector<std::deque<Sample>> history_;   // per vehicle ring buffer
  std::size_t history_cap_{12000};
  ChangeHistory changes_;
  std::uint64_t param_version_{0};

  bool stop_{false};
  std::thread thread_;

  // Use, for `reset` with `if_unused` (a page restarting a default session nobody touched).
  bool touched_{false};  // a successful change by any request since creation
  mutable std::chrono::steady_clock::time_point last_read_{};  // the latest read request
  void NoteReadLocked() const { last_read_ = std::chrono::steady_clock::now(); }
};

/// The sessions of one server, with their limits.
class SessionManager {
 public:
  SessionManager(SessionOptions opt, std::size_t max_sessions);
  ~SessionManager();

  /// Creates `default` (paper-4.1, pid-adrc, real time) and starts it.
  void CreateDefault();
  Result<std::shared_ptr<Session>> Create(const SessionSpec& spec);
  std::shared_ptr<Session> Find(const std::string& id) const;
  std::vector<std::shared_ptr<Session>> List() const;
  /// 404 unknown, 409 for `default`.
  std::optional<ApiError> Delete(const std::string& id);
  /// Stops every session (their streams end); used at shutdown.
  void StopAll();
  const SessionOptions& options() const { return opt_; }
  std::size_t max_sessions() const { return max_sessions_; }

 private:
  const SessionOptions opt_;
  const std::size_t max_sessions_;
  mutable std::mutex m_;
  std::map<std::string, std::shared_ptr<Session>> sessions_;
  std::uint64_t next_id_{1};
};

/// Applies a decoded patch to `p` all or nothing: the decode errors and the table's range errors
/// are merged into one 422 (nothing changed) or p is updated.
std::optional<ApiError> ApplyPatchRequest(Params& p, const ParamPatchRequest& req);

/// Builds a simulation from a config and a patch (422 on a bad config or patch).
Result<std::unique_ptr<Simulation>> BuildSimulation(const SimConfig& cfg,
                                                    const ParamPatchRequest& params);

}  // namespace quadlab
