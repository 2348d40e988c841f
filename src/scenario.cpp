#include "scenario.hpp"

#include <cmath>
#include <numbers>

namespace quadlab {

Reference ReferenceTrajectory::At(double t) const {
  Reference r;
  r.x = x;
  r.y = y;
  r.z = z;
  r.yaw = yaw;
  if (kind == Kind::kSetpoint || t < start || period <= 0) {
    if (kind == Kind::kCircle) r.x = x + radius;  // the path's starting point
    return r;
  }
  const double w = 2 * std::numbers::pi / period;
  const double th = w * (t - start);
  const double c = std::cos(th), s = std::sin(th);
  if (kind == Kind::kCircle) {
    r.x = x + radius * c;
    r.y = y + radius * s;
    r.vx = -radius * w * s;
    r.vy = radius * w * c;
    r.ax = -radius * w * w * c;
    r.ay = -radius * w * w * s;
  } else {  // lemniscate of Gerono: (R sin th, R/2 sin 2th)
    const double s2 = std::sin(2 * th), c2 = std::cos(2 * th);
    r.x = x + radius * s;
    r.y = y + 0.5 * radius * s2;
    r.vx = radius * w * c;
    r.vy = radius * w * c2;
    r.ax = -radius * w * w * s;
    r.ay = -2 * radius * w * w * s2;
  }
  return r;
}

namespace {

constexpr double kDeg = std::numbers::pi / 180;

std::vector<Scenario> BuildPresets() {
  std::vector<Scenario> v;
  {
    Scenario s;
    s.id = "paper-4.1";
    s.name = "Paper §4.1: no disturbance";
    s.description =
        "From [0, 0, 0] to hover at [4, 3, 6] with yaw 45 deg; roll and pitch to 0; no "
        "disturbances or uncertainties (the paper's Fig. 3 and 4).";
    s.duration = 20;
    s.reference = {ReferenceTrajectory::Kind::kSetpoint, 4, 3, 6, 45 * kDeg};
    v.push_back(s);
  }
  {
    Scenario s = v.back();
    s.id = "paper-4.2";
    s.name = "Paper §4.2: disturbances and uncertainties";
    s.description =
        "As §4.1 with 5 % inertia error (true inertia = 1.05 x nominal), white Gaussian noise on "
        "the three attitude channels from t = 0 (standard deviation 0.2 rad/s^2, new sample "
        "every 10 ms: the paper does not state its intensity) and a unit step (1 rad/s^2) on "
        "them at t = 10 s (Fig. 5-10).";
    for (Channel c : {Channel::kRoll, Channel::kPitch, Channel::kYaw}) {
      DisturbanceSpec noise;
      noise.kind = DisturbanceKind::kNoise;
      noise.channel = c;
      noise.magnitude = 0.2;
      noise.sample_time = 0.01;
      s.disturbances.push_back(noise);
    }
    for (Channel c : {Channel::kRoll, Channel::kPitch, Channel::kYaw}) {
      DisturbanceSpec step;
      step.kind = DisturbanceKind::kStep;
      step.channel = c;
      step.magnitude = 1;
      step.start = 10;
      s.disturbances.push_back(step);
    }
    s.params = {{"plant.dI", 0.05}};
    v.push_back(s);
  }
  {
    Scenario s;
    s.id = "setpoint-step";
    s.name = "Set-point step";
    s.description = "Hovering at [0, 0, 2]; a 1 m step in x, y and z to [1, 1, 3], yaw 0.";
    s.duration = 15;
    s.initial.z = 2;
    s.reference = {ReferenceTrajectory::Kind::kSetpoint, 1, 1, 3, 0};
    v.push_back(s);
  }
  {
    Scenario s;
    s.id = "circle";
    s.name = "Circle";
    s.description = "A 2 m radius circle at 3 m altitude, one lap every 20 s, from hover.";
    s.duration = 40;
    s.initial.x = 2;
    s.initial.z = 3;
    s.reference = {ReferenceTrajectory::Kind::kCircle, 0, 0, 3, 0, 2, 20, 0};
    v.push_back(s);
  }
  {
    Scenario s;
    s.id = "figure-eight";
    s.name = "Figure eight";
    s.description = "A lemniscate 4 m wide at 3 m altitude, one lap every 24 s, from hover.";
    s.duration = 48;
    s.initial.z = 3;
    s.reference = {ReferenceTrajectory::Kind::kFigureEight, 0, 0, 3, 0, 2, 24, 0};
    v.push_back(s);
  }
  {
    Scenario s;
    s.id = "gusty-hover";
    s.name = "Gusty hover";
    s.description =
        "Hover at [0, 0, 3] in Dryden turbulence on x and y (rms 0.5 m/s^2, tau 2 s) with a "
        "1-cos gust of 2 m/s^2 on x at t = 5 s and a 0.5 rad/s^2 step on roll at t = 12 s.";
    s.duration = 30;
    s.initial.z = 3;
    s.reference = {ReferenceTrajectory::Kind::kSetpoint, 0, 0, 3, 0};
    for (Channel c : {Channel::kX, Channel::kY}) {
      DisturbanceSpec d;
      d.kind = DisturbanceKind::kDryden;
      d.channel = c;
      d.magnitude = 0.5;
      d.tau = 2;
      s.disturbances.push_back(d);
    }
    DisturbanceSpec gust;
    gust.kind = DisturbanceKind::kGust;
    gust.channel = Channel::kX;
    gust.magnitude = 2;
    gust.start = 5;
    gust.duration = 2;
    s.disturbances.push_back(gust);
    DisturbanceSpec step;
    step.kind = DisturbanceKind::kStep;
    step.channel = Channel::kRoll;
    step.magnitude = 0.5;
    step.start = 12;
    s.disturbances.push_back(step);
    v.push_back(s);
  }
  return v;
}

}  // namespace

const std::vector<Scenario>& Scenarios() {
  static const std::vector<Scenario> v = BuildPresets();
  return v;
}

const Scenario* FindScenario(std::string_view id) {
  for (const auto& s : Scenarios())
    if (s.id == id) return &s;
  return nullptr;
}

}  // namespace quadlab
