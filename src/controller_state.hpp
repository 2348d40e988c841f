// The internal states of a controller as one flat vector (TD, ESO and the last applied input of
// each attitude axis, the PID integrators), so that the linear analysis (src/analysis.hpp) can
// treat controller + plant as one discrete state-space map. Memos of parameter-only values
// (fal divisors, tan(tilt_max)) are not states and are not part of the vector.
#pragma once

#include <string>
#include <vector>

#include "controllers.hpp"

namespace quadlab {

/// Number of internal states of a controller kind (0 for the memoryless SMC).
int ControllerStateSize(ControllerKind k);
/// Their names, e.g. "pid.z.integral", "roll.td_v1", "roll.eso_z3", "roll.u_prev".
std::vector<std::string> ControllerStateNames(ControllerKind k);
/// Copies the internal states out of / into `c` (ControllerStateSize(c.kind()) values).
void GetControllerState(const AnyController& c, double* out);
void SetControllerState(AnyController& c, const double* in);

}  // namespace quadlab
