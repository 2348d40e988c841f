// What a live session answers, as plain structs (no JSON here): the handlers in api/ encode them
// with wire/session_codec.hpp, the session thread its SSE events with wire/session_events.hpp.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "disturbances.hpp"
#include "messages.hpp"
#include "sim.hpp"

namespace quadlab {

/// What a session answers for the list endpoint.
struct SessionInfo {
  std::string id, scenario;
  std::vector<ControllerKind> controllers;
  double t{0};
  SessionStatus status{SessionStatus::kRunning};
  double time_scale{1};
  std::uint64_t seed{1};
  bool realtime{true};
  std::size_t streams{0};
  bool touched{false};  // changed by any request since the session was created
};

/// The status object of a session (schema Status): the answer of POST .../control and the
/// data of an SSE status event.
struct SessionState {
  struct Vehicle {
    ControllerKind kind{ControllerKind::kPidAdrc};
    VehicleFailure failure;
  };
  std::string session;
  SessionStatus status{SessionStatus::kRunning};
  std::optional<std::string> reason;  // the failures' reasons; none (null) while none failed
  std::vector<Vehicle> vehicles;
  double t{0};
  double time_scale{1};
  bool realtime{true};
  std::string scenario;
  std::uint64_t seq{0};
};

/// The answer of POST .../control: the new status; `reset` with if_unused only (whether the
/// session was reset).
struct ControlOutcome {
  SessionState state;
  std::optional<bool> reset;
};

/// An accepted parameter change: every key of the patch that names a parameter, with its new
/// value, in the patch's order.
struct PatchOutcome {
  std::string session;
  std::vector<std::pair<std::string, double>> changed;
};

/// The set-point after POST .../reference.
struct ReferenceOutcome {
  std::string session;
  Reference reference;
};

/// The disturbances of a session at its time `t` (id, spec, state derived from t).
struct DisturbanceList {
  double t{0};
  std::vector<ActiveDisturbance> items;
};

/// One accepted parameter change (issue 15): who, when, and every key's old -> new value.
struct ParamChange {
  struct Key {
    std::string key;
    double before, after;
  };
  std::uint64_t id{0};
  double t{0};              // sim time (s)
  std::int64_t wall_ms{0};  // Unix time (ms)
  std::string source;       // X-QuadLab-Source (page, script, ...), gainset, load, revert
  std::string note;         // e.g. the gain set's name
  std::string role;         // operator | local (no token in force) | "" (the server itself)
  std::vector<Key> keys;
  std::chrono::steady_clock::time_point last;  // of the latest merged change
};

/// GET .../params/history: the kept changes, oldest first; those from `cursor` on are undone.
struct ParamHistory {
  std::string session;
  std::size_t capacity{0};
  std::size_t cursor{0};
  std::vector<ParamChange> changes;
};

}  // namespace quadlab
