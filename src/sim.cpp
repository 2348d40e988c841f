#include "sim.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "format.hpp"

namespace quadlab {

namespace {

struct Column {
  const char* name;
  double (*get)(const Sample&);
};

#define QL_COL(n, expr)                                \
  {                                                    \
    n, +[](const Sample& s) -> double { return expr; } \
  }
#define QL_AXIS_COLS(prefix, i)                                                               \
  QL_COL(prefix "_td_x1", s.axis[i].td_x1), QL_COL(prefix "_td_x2", s.axis[i].td_x2),         \
      QL_COL(prefix "_eso_z1", s.axis[i].eso_z1), QL_COL(prefix "_eso_z2", s.axis[i].eso_z2), \
      QL_COL(prefix "_eso_z3", s.axis[i].eso_z3), QL_COL(prefix "_u0", s.axis[i].u0),         \
      QL_COL(prefix "_f_true", s.f_true[i])

const Column kColumns[] = {
    QL_COL("t", s.t),
    QL_COL("x", s.s.x),
    QL_COL("y", s.s.y),
    QL_COL("z", s.s.z),
    QL_COL("vx", s.s.vx),
    QL_COL("vy", s.s.vy),
    QL_COL("vz", s.s.vz),
    QL_COL("roll", s.s.roll),
    QL_COL("pitch", s.s.pitch),
    QL_COL("yaw", s.s.yaw),
    QL_COL("p", s.s.p),
    QL_COL("q", s.s.q),
    QL_COL("r", s.s.r),
    QL_COL("x_ref", s.x_ref),
    QL_COL("y_ref", s.y_ref),
    QL_COL("z_ref", s.z_ref),
    QL_COL("roll_ref", s.roll_ref),
    QL_COL("pitch_ref", s.pitch_ref),
    QL_COL("yaw_ref", s.yaw_ref),
    QL_COL("u1", s.u.u1),
    QL_COL("u2", s.u.u2),
    QL_COL("u3", s.u.u3),
    QL_COL("u4", s.u.u4),
    QL_COL("dist_x", s.d.x),
    QL_COL("dist_y", s.d.y),
    QL_COL("dist_z", s.d.z),
    QL_COL("dist_roll", s.d.roll),
    QL_COL("dist_pitch", s.d.pitch),
    QL_COL("dist_yaw", s.d.yaw),
    QL_AXIS_COLS("roll", 0),
    QL_AXIS_COLS("pitch", 1),
    QL_AXIS_COLS("yaw", 2),
};

}  // namespace

std::string_view VehicleStatusId(VehicleStatus s) {
  switch (s) {
    case VehicleStatus::kOk:
      return "ok";
    case VehicleStatus::kDiverged:
      return "diverged";
    case VehicleStatus::kRunaway:
      return "runaway";
  }
  return "ok";
}

std::string_view RunStatusId(RunStatus s) {
  switch (s) {
    case RunStatus::kOk:
      return "ok";
    case RunStatus::kPartial:
      return "partial";
    case RunStatus::kDiverged:
      return "diverged";
  }
  return "ok";
}

const std::vector<std::string>& SampleColumns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const Column& c : kColumns) n.emplace_back(c.name);
    return n;
  }();
  return names;
}

double SampleValue(const Sample& s, std::size_t column) { return kColumns[column].get(s); }

Simulation::Simulation(const SimConfig& cfg) : Simulation(cfg, Params{}) {
  const auto errors = ApplyParamPatch(params_, scenario_->params);
  if (!errors.empty()) throw std::invalid_argument("scenario parameters: " + errors[0].message);
}

Simulation::Simulation(const SimConfig& cfg, const Params& params)
    : cfg_(cfg), scenario_(FindScenario(cfg.scenario)), params_(params), dist_(cfg.seed) {
  if (!scenario_) throw std::invalid_argument("unknown scenario '" + cfg.scenario + "'");
  if (cfg.controllers.empty()) throw std::invalid_argument("at least one controller is needed");
  if (!(cfg.dt >= 1e-4 && cfg.dt <= 0.01))
    throw std::invalid_argument("dt must be in [0.0001, 0.01] s");
  const double n = std::round(cfg.sample_period / cfg.dt);
  if (!(n >= 1 && n <= 1e6) || std::fabs(n * cfg.dt - cfg.sample_period) > 1e-9)
    throw std::invalid_argument("sample_period must be a positive integer multiple of dt (" +
                                FormatG(cfg.dt) + " s)");
  sample_every_ = static_cast<std::int64_t>(n);
  vehicles_.reserve(cfg.controllers.size());
  for (ControllerKind k : cfg.controllers) vehicles_.emplace_back(k);
  ref_ = scenario_->reference;
  dist_.ResetTo(scenario_->disturbances);
  Reset();
}

void Simulation::Reset() {
  k_ = 0;
  to_sample_ = sample_every_;
  divergence_.clear();
  failed_ = 0;
  ref_.start = 0;  // a path restarts with the run
  dist_.Rewind();  // the same disturbances (and noise realisation) from t = 0
  for (Vehicle& v : vehicles_) {
    v.state = scenario_->initial;
    v.controller.Reset(params_, v.state);
    v.out = ControllerOutput{};
    v.out.yaw_ref = ref_.yaw;
    v.dist = Disturbance{};
    v.f_true = {0, 0, 0};
    v.failure = VehicleFailure{};
    v.landed = ApplyGround(params_.plant, v.state);
  }
  RestartMetrics();
}

std::vector<ParamError> Simulation::Patch(
    const std::vector<std::pair<std::string, double>>& patch) {
  return ApplyParamPatch(params_, patch);
}

void Simulation::SetReference(const ReferenceTrajectory& r) {
  ref_ = r;
  ref_.start = time();
  RestartMetrics();
}

void Simulation::RestartMetrics() {
  const double t = time();
  const Reference r = ref_.At(t);
  for (Vehicle& v : vehicles_) {
    const State& s = v.state;
    const double y0[6] = {s.x, s.y, s.z, s.roll, s.pitch, s.yaw};
    const double target[6] = {r.x, r.y, r.z, 0.0, 0.0, s.yaw + WrapPi(r.yaw - s.yaw)};
    for (int a = 0; a < 6; ++a)
      v.metrics[a].Start(t, y0[a], target[a], params_.metrics.band, params_.metrics.recovery_tol);
  }
}

namespace {
double EsoInputGain(const Params& p, ControllerKind k, int axis) {
  switch (k) {
    case ControllerKind::kPidAdrc:
      return p.adrc[axis].eso.b0;
    case ControllerKind::kLadrc:
      return p.ladrc[axis].b0;
    default:
      return 1.0;  // the nominal input gain of Eq. 1
  }
}
}  // namespace

bool Simulation::Step() {
  if (diverged()) return false;
  const double h = cfg_.dt;
  const double t = time();
  const Reference ref = ref_.At(t);
  const Disturbance d = dist_.Evaluate(k_, h);
  const bool onset = dist_.OnsetInStep(k_, h);
  const PlantParams& pp = params_.plant;
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    Vehicle& v = vehicles_[i];
    if (v.failed()) continue;  // frozen where it failed
    // Trig of the attitude once: the controller and the first RK4 stage see the same state.
    const AttitudeTrig tr = TrigOf(v.state);
    v.out = v.controller.Update(params_, v.state, tr, ref, h);
    v.out.u = ApplyActuatorLimits(pp, v.out.u);
    v.controller.Applied(v.out.u);  // the ESO sees what the plant gets, not the command
    const State k1 = Derivative(pp, v.state, tr, v.out.u, d);
    const double ua[3] = {v.out.u.u2, v.out.u.u3, v.out.u.u4};
    const double acc[3] = {k1.p, k1.q, k1.r};
    for (int a = 0; a < 3; ++a) v.f_true[a] = acc[a] - EsoInputGain(params_, v.kind, a) * ua[a];
    const State next = Rk4Step(pp, v.state, k1, v.out.u, d, h);
    v.dist = d;
    if (!IsFinite(next)) {  // keeps the last finite state
      Fail(i, VehicleStatus::kDiverged, t, "non-finite state");
      continue;
    }
    v.state = next;
    v.landed = ApplyGround(pp, v.state);
  }
  ++k_;
  const double tn = time();
  for (Vehicle& v : vehicles_) {
    if (v.failed()) continue;  // its metrics end where it failed
    if (onset)
      for (auto& m : v.metrics) m.OnDisturbance(t);
    const State& s = v.state;
    const Input& u = v.out.u;
    const double y[6] = {s.x, s.y, s.z, s.roll, s.pitch, s.yaw};
    const double e[6] = {ref.x - s.x,
                         ref.y - s.y,
                         ref.z - s.z,
                         v.out.roll_ref - s.roll,
                         v.out.pitch_ref - s.pitch,
                         WrapPi(v.out.yaw_ref - s.yaw)};
    const double uu[6] = {kNaN, kNaN, u.u1, u.u2, u.u3, u.u4};
    for (int a = 0; a < 6; ++a) v.metrics[a].Add(tn, y[a], e[a], uu[a], h);
  }
  CheckFailures();
  // A countdown instead of k_ % sample_every_ (an integer division every step).
  if (--to_sample_ > 0) return false;
  to_sample_ = sample_every_;
  return true;
}

void Simulation::Fail(std::size_t i, VehicleStatus st, double t, const std::string& what) {
  Vehicle& v = vehicles_[i];
  v.failure.status = st;
  v.failure.t = t;
  v.failure.reason = "vehicle " + std::to_string(i) + " (" + std::string(ControllerId(v.kind)) +
                     "): " + std::string(VehicleStatusId(st)) + ": " + what +
                     " at t = " + FormatG(t) + " s";
  ++failed_;
  divergence_.clear();
  for (const Vehicle& w : vehicles_)
    if (w.failed()) divergence_ += (divergence_.empty() ? "" : "; ") + w.failure.reason;
}

void Simulation::CheckFailures() {
  const double t = time();
  const Reference r = ref_.At(t);
  const FailureLimits& fl = params_.limits;
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    if (vehicles_[i].failed()) continue;
    const State& s = vehicles_[i].state;
    const char* what = nullptr;
    if (std::fabs(s.x) > limits_.max_position || std::fabs(s.y) > limits_.max_position ||
        std::fabs(s.z) > limits_.max_position)
      what = "position beyond 10 km";
    else if (std::fabs(s.vx) > limits_.max_speed || std::fabs(s.vy) > limits_.max_speed ||
             std::fabs(s.vz) > limits_.max_speed)
      what = "speed beyond 1 km/s";
    else if (std::fabs(s.roll) > limits_.max_tilt || std::fabs(s.pitch) > limits_.max_tilt)
      what = "roll or pitch beyond 3 rad (flipped)";
    else if (std::fabs(s.p) > limits_.max_rate || std::fabs(s.q) > limits_.max_rate ||
             std::fabs(s.r) > limits_.max_rate)
      what = "angular rate beyond 1000 rad/s";
    else if (std::fabs(s.yaw) > limits_.max_yaw)
      what = "yaw spun beyond 10^4 rad";
    if (what) {
      Fail(i, VehicleStatus::kDiverged, t, what);
      continue;
    }
    // Runaways: finite, but out of the configured box or past the attitude limit.
    if (std::fabs(s.x - r.x) > fl.box || std::fabs(s.y - r.y) > fl.box ||
        std::fabs(s.z - r.z) > fl.box)
      Fail(i, VehicleStatus::kRunaway, t,
           "left the box of +/- " + FormatG(fl.box) + " m around the reference");
    else if (std::fabs(s.roll) > fl.tilt || std::fabs(s.pitch) > fl.tilt)
      Fail(i, VehicleStatus::kRunaway, t,
           "roll or pitch beyond the limit of " + FormatG(fl.tilt) + " rad");
  }
}

Sample Simulation::MakeSample(std::size_t i) const {
  const Vehicle& v = vehicles_[i];
  const Reference r = ref_.At(time());
  Sample s;
  s.t = time();
  s.s = v.state;
  s.x_ref = r.x;
  s.y_ref = r.y;
  s.z_ref = r.z;
  s.roll_ref = v.out.roll_ref;
  s.pitch_ref = v.out.pitch_ref;
  s.yaw_ref = v.out.yaw_ref;
  s.u = v.out.u;
  s.d = v.dist;
  s.axis = v.out.axis;
  s.f_true = v.f_true;
  return s;
}

AxisMetrics Simulation::Metrics(std::size_t vehicle, int axis) const {
  return vehicles_[vehicle].metrics[axis].Result();
}

Counterfactual::Counterfactual(const Simulation& sim, double duration) {
  const double h = sim.dt();
  auto deterministic = [](const ActiveDisturbance& a) {
    return a.spec.kind != DisturbanceKind::kNoise && a.spec.kind != DisturbanceKind::kDryden;
  };
  // The onset as the metrics see it: the step whose start is within h/2 of the spec's start.
  auto onset_step = [h](const ActiveDisturbance& a) {
    return static_cast<std::int64_t>(std::llround(a.spec.start / h));
  };
  const std::int64_t k0 = sim.step_index();
  const std::int64_t k1 = k0 + static_cast<std::int64_t>(std::llround(duration / h));
  std::int64_t last = -1;
  for (const ActiveDisturbance& a : sim.disturbances().items()) {
    if (!deterministic(a)) continue;
    const std::int64_t k = onset_step(a);
    if (k >= k0 && k < k1) last = std::max<std::int64_t>(last, k);
  }
  if (last < 0) return;
  t_on_ = static_cast<double>(last) * h;
  twin_ = std::make_unique<Simulation>(sim);
  std::vector<std::uint64_t> drop;
  for (const ActiveDisturbance& a : sim.disturbances().items())
    if (deterministic(a) && onset_step(a) == last) drop.push_back(a.id);
  for (std::uint64_t id : drop) twin_->disturbances().Remove(id);
  acc_.resize(sim.vehicles().size());
  for (auto& v : acc_)
    for (auto& a : v) a.Start(t_on_, sim.params().metrics.recovery_tol);
  lost_.assign(sim.vehicles().size(), false);
}

Counterfactual::~Counterfactual() = default;
Counterfactual::Counterfactual(Counterfactual&&) noexcept = default;

void Counterfactual::Step(const Simulation& sim) {
  if (!twin_) return;
  if (twin_->step_index() < sim.step_index()) twin_->Step();
  const double t = sim.time();
  if (t <= t_on_ + 0.5 * sim.dt()) return;  // identical runs before the onset
  for (std::size_t i = 0; i < acc_.size(); ++i) {
    const Vehicle& v = sim.vehicles()[i];
    const Vehicle& w = twin_->vehicles()[i];
    if (v.failed() || lost_[i]) continue;
    if (w.failed()) {
      lost_[i] = true;
      continue;
    }
    const State& a = v.state;
    const State& b = w.state;
    const double d[6] = {a.x - b.x,       a.y - b.y,         a.z - b.z,
                         a.roll - b.roll, a.pitch - b.pitch, WrapPi(a.yaw - b.yaw)};
    for (int k = 0; k < 6; ++k) acc_[i][k].Add(t, d[k]);
  }
}

void Counterfactual::Fill(std::size_t i, std::array<AxisMetrics, 6>& m) const {
  for (int k = 0; k < 6; ++k) {
    const bool ok = twin_ && i < acc_.size() && !lost_[i];
    m[k].peak_deviation = ok ? acc_[i][k].peak() : kNaN;
    m[k].recovery_time = ok ? acc_[i][k].recovery() : kNaN;
  }
}

std::vector<SeriesResult> RunBatch(Simulation& sim, double duration, bool counterfactual,
                                   const CancelFlag* cancel) {
  std::vector<SeriesResult> out(sim.vehicles().size());
  const auto steps = static_cast<std::int64_t>(std::llround(duration / sim.dt()));
  const auto expected = static_cast<std::size_t>(duration / sim.sample_period()) + 2;
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].kind = sim.vehicles()[i].kind;
    out[i].samples.reserve(expected);
    out[i].samples.push_back(sim.MakeSample(i));
  }
  std::unique_ptr<Counterfactual> cf;
  if (counterfactual) cf = std::make_unique<Counterfactual>(sim, duration);
  for (std::int64_t k = 0; k < steps && !sim.diverged(); ++k) {
    if (k % kCancelPollSteps == 0 && CancelRequested(cancel)) throw RunCancelled();
    const bool sampled = sim.Step();
    if (cf) cf->Step(sim);
    if (sampled)
      for (std::size_t i = 0; i < out.size(); ++i)
        if (!sim.vehicles()[i].failed()) out[i].samples.push_back(sim.MakeSample(i));
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    for (int a = 0; a < 6; ++a) out[i].metrics[a] = sim.Metrics(i, a);
    if (cf) cf->Fill(i, out[i].metrics);
    out[i].failure = sim.vehicles()[i].failure;
  }
  return out;
}

}  // namespace quadlab
