// Scenario presets (DESIGN.md §4): start state, reference, disturbances, parameter overrides.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "controllers.hpp"
#include "disturbances.hpp"
#include "model.hpp"

namespace quadlab {

/// A reference that is a set-point or a periodic path around one.
struct ReferenceTrajectory {
  enum class Kind { kSetpoint = 0, kCircle, kFigureEight };
  Kind kind{Kind::kSetpoint};
  double x{0}, y{0}, z{0}, yaw{0};  // set-point / path centre (m, rad)
  double radius{2};                 // m (circle, figure-eight)
  double period{20};                // s, one lap
  double start{0};                  // s, when the path starts moving
  Reference At(double t) const;
};

struct Scenario {
  std::string id, name, description;
  double duration{20};  // suggested run length (s)
  State initial{};
  ReferenceTrajectory reference{};
  std::vector<DisturbanceSpec> disturbances;
  std::vector<std::pair<std::string, double>> params;  // overrides of the defaults
};

const std::vector<Scenario>& Scenarios();
const Scenario* FindScenario(std::string_view id);

}  // namespace quadlab
