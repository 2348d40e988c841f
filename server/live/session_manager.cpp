// The live sessions by id (session.hpp), and building a patched simulation.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "gainset.hpp"
#include "session.hpp"

namespace quadlab {

// ---------------------------------------------------------------------------------------------
// Helpers

std::optional<ApiError> ApplyPatchRequest(Params& p, const ParamPatchRequest& req) {
  Params copy = p;
  std::vector<ParamError> errors = req.errors;
  auto range = ApplyParamPatch(copy, req.values);
  errors.insert(errors.end(), range.begin(), range.end());
  if (!errors.empty()) return ParamErrorsToApiError(errors);
  p = copy;
  return std::nullopt;
}

Result<std::unique_ptr<Simulation>> BuildSimulation(const SimConfig& cfg,
                                                    const ParamPatchRequest& params) {
  std::unique_ptr<Simulation> sim;
  try {
    sim = std::make_unique<Simulation>(cfg);
  } catch (const std::invalid_argument& e) {
    return MakeError(422, "invalid", e.what());
  }
  if (!params.values.empty() || !params.errors.empty()) {
    Params p = sim->params();
    if (auto e = ApplyPatchRequest(p, params)) return *e;
    sim = std::make_unique<Simulation>(cfg, p);  // controllers start from the patched values
  }
  return sim;
}

// ---------------------------------------------------------------------------------------------
// SessionManager

SessionManager::SessionManager(SessionOptions opt, std::size_t max_sessions)
    : opt_(std::move(opt)), max_sessions_(std::max<std::size_t>(1, max_sessions)) {}

SessionManager::~SessionManager() { StopAll(); }

void SessionManager::CreateDefault() {
  SessionSpec spec;
  spec.id = "default";
  spec.scenario = "paper-4.1";
  spec.controllers = {ControllerKind::kPidAdrc};
  auto r = Create(spec);
  if (!r) throw std::runtime_error("cannot create the default session: " + r.error().message);
}

Result<std::shared_ptr<Session>> SessionManager::Create(const SessionSpec& spec) {
  SimConfig cfg;
  cfg.scenario = spec.scenario;
  cfg.controllers = spec.controllers;
  cfg.seed = spec.seed;
  auto sim = BuildSimulation(cfg, spec.params);
  if (!sim) return sim.error();
  std::lock_guard lk(m_);
  if (sessions_.size() >= max_sessions_) {
    return MakeError(503, "limit_reached",
                     "at most " + std::to_string(max_sessions_) +
                         " sessions; delete one first (DELETE /api/sessions/{id})");
  }
  std::string id = spec.id;
  if (id.empty()) {
    do id = "s" + std::to_string(next_id_++);
    while (sessions_.count(id));
  } else if (sessions_.count(id)) {
    return MakeError(409, "conflict", "session '" + id + "' already exists", "id");
  }
  auto s = std::make_shared<Session>(id, std::move(sim.value()), spec, opt_);
  s->Start();
  sessions_[id] = s;
  return s;
}

std::shared_ptr<Session> SessionManager::Find(const std::string& id) const {
  std::lock_guard lk(m_);
  auto it = sessions_.find(id);
  return it == sessions_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<Session>> SessionManager::List() const {
  std::lock_guard lk(m_);
  std::vector<std::shared_ptr<Session>> out;
  for (const auto& [id, s] : sessions_) out.push_back(s);
  return out;
}

std::optional<ApiError> SessionManager::Delete(const std::string& id) {
  std::shared_ptr<Session> s;
  {
    std::lock_guard lk(m_);
    auto it = sessions_.find(id);
    if (it == sessions_.end())
      return MakeError(404, "not_found", "no session '" + id.substr(0, 64) + "'", "id");
    if (id == "default")
      return MakeError(409, "conflict", "the default session cannot be deleted", "id");
    s = it->second;
    sessions_.erase(it);
  }
  s->Stop();
  return std::nullopt;
}

void SessionManager::StopAll() {
  std::vector<std::shared_ptr<Session>> all;
  {
    std::lock_guard lk(m_);
    for (auto& [id, s] : sessions_) all.push_back(s);
  }
  for (auto& s : all) s->Stop();
}

}  // namespace quadlab
