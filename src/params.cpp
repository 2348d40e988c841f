#include "params.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "format.hpp"

namespace quadlab {

namespace {

#define QL_REF(expr) +[](Params& p) -> double& { return p.expr; }

using K = ParamKind;

void Add(std::vector<ParamInfo>& v, std::string key, std::string group, std::string label,
         std::string unit, double min, double max, double step, double def, std::string doc,
         double& (*ref)(Params&), ParamKind kind = K::kReal) {
  v.push_back({std::move(key), std::move(group), std::move(label), std::move(unit), min, max, step,
               def, std::move(doc), kind, ref});
}

constexpr const char* kAxis[] = {"roll", "pitch", "yaw"};
constexpr const char* kAxisTitle[] = {"roll", "pitch", "yaw"};

template <int I>
void AddAdrcAxis(std::vector<ParamInfo>& v) {
  const std::string k = std::string("adrc.") + kAxis[I] + ".";
  const std::string g = std::string("ADRC ") + kAxisTitle[I];
  Add(v, k + "r", g, "r (TD)", "rad/s^2", 0.01, 100, 0.01, 1.5,
      "Tracking differentiator acceleration limit (paper: r = 1.5; its Eq. 5 calls it l).",
      QL_REF(adrc[I].r));
  Add(v, k + "h0", g, "h0 (TD)", "s", 0.001, 1, 0.001, 0.01,
      "TD filter factor of fhan, >= the physics step (not given in the paper).",
      QL_REF(adrc[I].h0));
  Add(v, k + "beta1", g, "beta1 (ESO)", "1/s", 0, 1000, 1, 30,
      "ESO gain on the angle error, Eq. 6.", QL_REF(adrc[I].eso.beta1));
  Add(v, k + "beta2", g, "beta2 (ESO)", "1/s^2", 0, 10000, 1, 300, "ESO gain into z2, Eq. 6.",
      QL_REF(adrc[I].eso.beta2));
  Add(v, k + "beta3", g, "beta3 (ESO)", "1/s^3", 0, 100000, 1, 1000,
      "ESO gain into the extended state z3, Eq. 6.", QL_REF(adrc[I].eso.beta3));
  Add(v, k + "alpha1", g, "alpha1 (ESO)", "", 0.01, 1, 0.01, 0.5, "fal exponent of the z2 update.",
      QL_REF(adrc[I].eso.alpha1));
  Add(v, k + "alpha2", g, "alpha2 (ESO)", "", 0.01, 1, 0.01, 0.25, "fal exponent of the z3 update.",
      QL_REF(adrc[I].eso.alpha2));
  Add(v, k + "delta", g, "delta (ESO fal)", "rad", 0, 1, 0.001, 0.01,
      "Linear zone of the ESO's fal (Eq. 6-7; not given in the paper). Moves only the ESO: the "
      "NLSEF has its own, delta_c.",
      QL_REF(adrc[I].eso.delta));
  Add(v, k + "b0", g, "b0", "", 0.05, 20, 0.01, 2,
      "Input gain the ESO assumes (paper: 2; the true gain of Eq. 1 is 1).",
      QL_REF(adrc[I].eso.b0));
  Add(v, k + "k1", g, "k1 (NLSEF)", "1/s^2", 0, 200, 0.1, 6,
      "NLSEF gain on the angle error, Eq. 8.", QL_REF(adrc[I].k1));
  Add(v, k + "k2", g, "k2 (NLSEF)", "1/s", 0, 200, 0.1, 8, "NLSEF gain on the rate error, Eq. 8.",
      QL_REF(adrc[I].k2));
  Add(v, k + "alpha3", g, "alpha3 (NLSEF)", "", 0.01, 2, 0.01, 0.75,
      "fal exponent on the angle error (not given in the paper).", QL_REF(adrc[I].alpha3));
  Add(v, k + "alpha4", g, "alpha4 (NLSEF)", "", 0.01, 2, 0.01, 1.0,
      "fal exponent on the rate error (not given in the paper; > 1 limit-cycles at delta_c = "
      "0.01, docs/model.md).",
      QL_REF(adrc[I].alpha4));
  Add(v, k + "delta_c", g, "delta_c (NLSEF fal)", "", 0, 1, 0.001, 0.01,
      "Linear zone of the NLSEF's fal (Eq. 8; not given in the paper), separate from the ESO's "
      "delta as in Han's formulation; in the unit of each error (rad, rad/s).",
      QL_REF(adrc[I].delta_c));
}

template <int I>
void AddLadrcAxis(std::vector<ParamInfo>& v) {
  const std::string k = std::string("ladrc.") + kAxis[I] + ".";
  const std::string g = std::string("LADRC ") + kAxisTitle[I];
  Add(v, k + "wo", g, "wo", "rad/s", 1, 500, 1, 30,
      "Observer bandwidth: beta = (3wo, 3wo^2, wo^3).", QL_REF(ladrc[I].wo));
  Add(v, k + "wc", g, "wc", "rad/s", 0.1, 100, 0.1, 6, "Controller bandwidth: kp = wc^2, kd = 2wc.",
      QL_REF(ladrc[I].wc));
  Add(v, k + "b0", g, "b0", "", 0.05, 20, 0.01, 1, "Input gain estimate.", QL_REF(ladrc[I].b0));
}

template <int I>
void AddAttPidAxis(std::vector<ParamInfo>& v) {
  const std::string k = std::string("att_pid.") + kAxis[I] + ".";
  const std::string g = std::string("Attitude PID ") + kAxisTitle[I];
  Add(v, k + "kp", g, "kp", "1/s^2", 0, 1000, 0.5, 36, "Proportional gain.",
      QL_REF(att_pid[I].gains.kp));
  Add(v, k + "ki", g, "ki", "1/s^3", 0, 500, 0.1, 2, "Integral gain.", QL_REF(att_pid[I].gains.ki));
  Add(v, k + "kd", g, "kd", "1/s", 0, 200, 0.1, 12, "Derivative gain (on the measured rate).",
      QL_REF(att_pid[I].gains.kd));
  Add(v, k + "i_limit", g, "integral limit", "rad/s^2", 0, 100, 0.1, 2,
      "Clamp on the integral term (anti-windup).", QL_REF(att_pid[I].gains.i_limit));
  Add(v, k + "i_zone", g, "integral zone", "rad", 0.001, 10, 0.001, 0.1,
      "Integral separation: the integrator only runs while |error| < this (anti-windup).",
      QL_REF(att_pid[I].gains.i_zone));
  Add(v, k + "u_max", g, "output limit", "rad/s^2", 0.1, 10000, 0.1, 100,
      "Clamp on the output; the integrator freezes while the output is saturated in the "
      "direction of the error (conditional integration).",
      QL_REF(att_pid[I].u_max));
}

std::vector<ParamInfo> BuildTable() {
  std::vector<ParamInfo> v;
  const std::string pl = "Plant";
  Add(v, "plant.m", pl, "mass m", "kg", 0.1, 20, 0.01, 2, "Vehicle mass.", QL_REF(plant.m));
  Add(v, "plant.g", pl, "gravity g", "m/s^2", 0, 20, 0.01, 9.8, "Gravitational acceleration.",
      QL_REF(plant.g));
  Add(v, "plant.l", pl, "arm length l", "m", 0.05, 1, 0.01, 0.2,
      "Arm length; multiplies K4, K5 (the paper's IK4, IK5).", QL_REF(plant.l));
  Add(v, "plant.K1", pl, "drag K1 (x)", "N s/m", 0, 1, 0.001, 0.01, "Translational drag on x.",
      QL_REF(plant.K1));
  Add(v, "plant.K2", pl, "drag K2 (y)", "N s/m", 0, 1, 0.001, 0.01, "Translational drag on y.",
      QL_REF(plant.K2));
  Add(v, "plant.K3", pl, "drag K3 (z)", "N s/m", 0, 1, 0.001, 0.01, "Translational drag on z.",
      QL_REF(plant.K3));
  Add(v, "plant.K4", pl, "drag K4 (pitch)", "N m s", 0, 1, 0.001, 0.012,
      "Rotational drag on pitch (acts as l K4).", QL_REF(plant.K4));
  Add(v, "plant.K5", pl, "drag K5 (roll)", "N m s", 0, 1, 0.001, 0.012,
      "Rotational drag on roll (acts as l K5).", QL_REF(plant.K5));
  Add(v, "plant.K6", pl, "drag K6 (yaw)", "N m s", 0, 1, 0.001, 0.012, "Rotational drag on yaw.",
      QL_REF(plant.K6));
  Add(v, "plant.I1", pl, "inertia I1 (pitch)", "kg m^2", 0.01, 10, 0.01, 1.25,
      "Nominal moment of inertia about the pitch axis (known to the controllers).",
      QL_REF(plant.I1));
  Add(v, "plant.I2", pl, "inertia I2 (roll)", "kg m^2", 0.01, 10, 0.01, 1.25,
      "Nominal moment of inertia about the roll axis.", QL_REF(plant.I2));
  Add(v, "plant.I3", pl, "inertia I3 (yaw)", "kg m^2", 0.01, 10, 0.01, 2.5,
      "Nominal moment of inertia about the yaw axis.", QL_REF(plant.I3));
  Add(v, "plant.dI", pl, "inertia error dI", "", -0.5, 1, 0.01, 0,
      "True inertia = nominal x (1 + dI): the model uncertainty of paper §4.2 (0.05).",
      QL_REF(plant.dI));
  Add(v, "plant.dm", pl, "mass error dm", "", -0.5, 1, 0.01, 0,
      "True mass = m x (1 + dm); the controllers know m (Monte Carlo uncertainty).",
      QL_REF(plant.dm));
  Add(v, "plant.dK", pl, "drag error dK", "", -0.9, 10, 0.01, 0,
      "True drag coefficients = Ki x (1 + dK); the controllers know Ki.", QL_REF(plant.dK));
  Add(v, "plant.literal_z", pl, "paper's cos(phi)cos(psi)", "", 0, 1, 1, 0,
      "1: z equation with the paper's literal cos(phi)cos(psi) (plant and controllers); 0: "
      "cos(phi)cos(theta).",
      QL_REF(plant.literal_z), K::kBool);
  Add(v, "plant.rotor_limits", pl, "rotor thrust limits", "", 0, 1, 1, 0,
      "1: saturate the inputs through the X-frame rotor allocation (off in the paper).",
      QL_REF(plant.rotor_limits), K::kBool);
  Add(v, "plant.ground", pl, "ground plane", "", 0, 1, 1, 0,
      "1: a ground at z = 0: no penetration, the velocity into it zeroed, the vehicle reported "
      "landed while on it; 0: free space (the paper).",
      QL_REF(plant.ground), K::kBool);
  Add(v, "plant.f_max", pl, "max rotor thrust", "N", 1, 100, 0.5, 15,
      "Thrust limit of one rotor when rotor limits are on.", QL_REF(plant.f_max));
  Add(v, "plant.c_yaw", pl, "rotor drag/thrust", "m", 0.001, 1, 0.001, 0.05,
      "Yaw moment per unit rotor thrust when rotor limits are on.", QL_REF(plant.c_yaw));

  const char* ax[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    const std::string k = std::string("pid.") + ax[i] + ".";
    const std::string g = std::string("Position PID ") + ax[i];
    static double& (*const kp[])(Params&) = {QL_REF(pid.x.kp), QL_REF(pid.y.kp), QL_REF(pid.z.kp)};
    static double& (*const ki[])(Params&) = {QL_REF(pid.x.ki), QL_REF(pid.y.ki), QL_REF(pid.z.ki)};
    static double& (*const kd[])(Params&) = {QL_REF(pid.x.kd), QL_REF(pid.y.kd), QL_REF(pid.z.kd)};
    static double& (*const il[])(Params&) = {QL_REF(pid.x.i_limit), QL_REF(pid.y.i_limit),
                                             QL_REF(pid.z.i_limit)};
    static double& (*const iz[])(Params&) = {QL_REF(pid.x.i_zone), QL_REF(pid.y.i_zone),
                                             QL_REF(pid.z.i_zone)};
    const double dkp[] = {0.6, 0.6, 2.0}, dki[] = {0.05, 0.05, 0.3}, dkd[] = {1.4, 1.4, 3.0},
                 dil[] = {0.5, 0.5, 1.0}, diz[] = {0.5, 0.5, 0.5};
    Add(v, k + "kp", g, "kp", "1/s^2", 0, 20, 0.01, dkp[i],
        "Proportional gain, Eq. 11-12 (not given in the paper).", kp[i]);
    Add(v, k + "ki", g, "ki", "1/s^3", 0, 5, 0.001, dki[i], "Integral gain (not given).", ki[i]);
    Add(v, k + "kd", g, "kd", "1/s", 0, 20, 0.01, dkd[i], "Derivative gain (not given).", kd[i]);
    Add(v, k + "i_limit", g, "integral limit", "m/s^2", 0, 10, 0.1, dil[i],
        "Clamp on the integral term (anti-windup).", il[i]);
    Add(v, k + "i_zone", g, "integral zone", "m", 0.01, 100, 0.01, diz[i],
        "Integral separation: the integrator only runs while |error| < this (anti-windup).", iz[i]);
  }
  Add(v, "pid.tilt_max", "Position PID", "tilt limit", "rad", 0.05, 1.2, 0.01, 0.5236,
      "Clamp on the desired roll and pitch the outer loop asks for (30 deg): it clamps the "
      "reference, not the vehicle's tilt, which may overshoot it.",
      QL_REF(pid.tilt_max));
  Add(v, "pid.u1_max", "Position PID", "U1 limit", "m/s^2", 10, 100, 0.5, 30,
      "Clamp on the collective thrust per mass (also used by the SMC).", QL_REF(pid.u1_max));

  AddAdrcAxis<0>(v);
  AddAdrcAxis<1>(v);
  AddAdrcAxis<2>(v);
  Add(v, "adrc.printed_law", "ADRC", "Eq. 8 as printed", "", 0, 1, 1, 0,
      "1: u = u0 - z3/b0 as printed in Eq. 8; 0: Han's u = (u0 - z3)/b0 (docs/model.md).",
      QL_REF(adrc_printed_law), K::kBool);

  const std::string sm = "Sliding mode";
  Add(v, "smc.alpha1", sm, "alpha1 (z)", "1/s", 0, 50, 0.1, 0.5, "Altitude reaching gain on S_z.",
      QL_REF(smc.alpha1));
  Add(v, "smc.eps1", sm, "eps1 (z)", "m/s^2", 0, 50, 0.1, 0.5, "Altitude switching gain.",
      QL_REF(smc.eps1));
  Add(v, "smc.k1", sm, "k1 (z)", "1/s", 0, 50, 0.1, 5, "Altitude surface slope S_z = k1 e + de.",
      QL_REF(smc.k1));
  Add(v, "smc.alpha4", sm, "alpha4 (yaw)", "1/s", 0, 50, 0.1, 1, "Yaw reaching gain.",
      QL_REF(smc.alpha4));
  Add(v, "smc.eps4", sm, "eps4 (yaw)", "rad/s^2", 0, 50, 0.1, 2, "Yaw switching gain.",
      QL_REF(smc.eps4));
  Add(v, "smc.k4", sm, "k4 (yaw)", "1/s", 0, 50, 0.1, 5, "Yaw surface slope.", QL_REF(smc.k4));
  Add(v, "smc.c1", sm, "c1", "1/s^3", 0, 500, 1, 40, "Under-actuated surface, position error.",
      QL_REF(smc.c1));
  Add(v, "smc.c2", sm, "c2", "1/s^2", 0, 500, 1, 60, "Under-actuated surface, velocity error.",
      QL_REF(smc.c2));
  Add(v, "smc.c3", sm, "c3", "1/s", 0, 200, 1, 25, "Under-actuated surface, acceleration error.",
      QL_REF(smc.c3));
  Add(v, "smc.M", sm, "M", "m/s^4", 0, 200, 0.5, 10, "Under-actuated switching gain.",
      QL_REF(smc.M));
  Add(v, "smc.lambda", sm, "lambda", "1/s", 0, 50, 0.1, 0.5,
      "Under-actuated proportional reaching gain (not given in the paper).", QL_REF(smc.lambda));
  Add(v, "smc.boundary", sm, "boundary layer", "", 0, 100, 0.01, 0,
      "Width of the boundary layer: sat(S/w) instead of sgn(S); 0 = sgn, as in the paper.",
      QL_REF(smc.boundary));

  AddLadrcAxis<0>(v);
  AddLadrcAxis<1>(v);
  AddLadrcAxis<2>(v);
  AddAttPidAxis<0>(v);
  AddAttPidAxis<1>(v);
  AddAttPidAxis<2>(v);

  Add(v, "limits.box", "Failure limits", "runaway box", "m", 0.1, 10000, 0.1, 1000,
      "A vehicle farther than this from the reference on x, y or z is a runaway: it counts as "
      "failed and stops; the others fly on.",
      QL_REF(limits.box));
  Add(v, "limits.tilt", "Failure limits", "tilt limit", "rad", 0.1, 3.1416, 0.01, 1.5708,
      "A vehicle whose roll or pitch exceeds this (90 deg) is a runaway: it counts as failed "
      "and stops; the others fly on.",
      QL_REF(limits.tilt));
  Add(v, "metrics.band", "Metrics", "settling band", "", 0.001, 0.2, 0.001, 0.02,
      "Settling band as a fraction of the step (2 %).", QL_REF(metrics.band));
  Add(v, "metrics.recovery_tol", "Metrics", "recovery band", "SI", 0.0001, 1, 0.0001, 0.0175,
      "Absolute band (rad or m) for the recovery time after a disturbance: 0.0175 rad (1.003 "
      "deg, not exactly 1 deg) or 1.75 cm.",
      QL_REF(metrics.recovery_tol));

  // Slider scale column: logarithmic where a linear slider would put the default in the
  // bottom 5 % of its travel (max >= 20 x default, e.g. beta3 0..100000 around 1000), from
  // slider_min = default^2 / max (on the step grid, at least min and one step) so that the
  // default sits mid-travel; values below slider_min (0 included) are typed in. Else linear.
  for (ParamInfo& p : v) {
    const bool wide = p.kind == ParamKind::kReal && p.min >= 0 && p.def > 0 && p.max >= 20 * p.def;
    if (wide) {
      const double lo = std::round(p.def * p.def / p.max / p.step) * p.step;
      p.slider = ParamSlider::kLog;
      p.slider_min = std::max({p.min, p.step, lo});
    } else {
      p.slider_min = p.min;
    }
  }
  return v;
}

}  // namespace

const std::vector<ParamInfo>& ParamTable() {
  static const std::vector<ParamInfo> t = BuildTable();
  return t;
}

const ParamInfo* FindParam(std::string_view key) {
  for (const auto& p : ParamTable())
    if (p.key == key) return &p;
  return nullptr;
}

double GetParam(const Params& p, const ParamInfo& info) { return info.ref(const_cast<Params&>(p)); }

std::vector<ParamError> ApplyParamPatch(Params& p,
                                        const std::vector<std::pair<std::string, double>>& patch) {
  std::vector<ParamError> errors;
  for (const auto& [key, value] : patch) {
    const ParamInfo* info = FindParam(key);
    if (!info) {
      errors.push_back({key, "unknown_parameter", "unknown parameter '" + key + "'"});
    } else if (!std::isfinite(value)) {
      errors.push_back({key, "not_finite", key + " must be a finite number"});
    } else if (value < info->min || value > info->max) {
      errors.push_back(
          {key, "out_of_range",
           key + " must be in [" + FormatG(info->min, 10) + ", " + FormatG(info->max, 10) + "]"});
    } else if (info->kind != ParamKind::kReal && value != std::floor(value)) {
      errors.push_back(
          {key, "not_integer",
           key + (info->kind == ParamKind::kBool ? " must be 0 or 1" : " must be an integer")});
    }
  }
  if (!errors.empty()) return errors;
  for (const auto& [key, value] : patch) FindParam(key)->ref(p) = value;
  return errors;
}

}  // namespace quadlab
