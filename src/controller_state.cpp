#include "controller_state.hpp"

namespace quadlab {

namespace {
constexpr const char* kAngle[] = {"roll", "pitch", "yaw"};
}  // namespace

// Friend of the controller classes: the one place that knows their private state layout.
struct ControllerStateAccess {
  template <class F>  // f(double& value) for every state, in the order of ControllerStateNames
  static void Visit(PositionLoop& l, F&& f) {
    f(l.px_.integral);
    f(l.py_.integral);
    f(l.pz_.integral);
  }
  template <class F>
  static void Visit(PidAdrcController& c, F&& f) {
    Visit(c.outer_, f);
    for (int i = 0; i < 3; ++i) {
      f(c.td_[i].v1);
      f(c.td_[i].v2);
      f(c.eso_[i].z1);
      f(c.eso_[i].z2);
      f(c.eso_[i].z3);
      f(c.u_prev_[i]);
    }
  }
  template <class F>
  static void Visit(SmcController&, F&&) {}
  template <class F>
  static void Visit(CascadedPidController& c, F&& f) {
    Visit(c.outer_, f);
    for (auto& a : c.att_) f(a.integral);
  }
  template <class F>
  static void Visit(LadrcController& c, F&& f) {
    Visit(c.outer_, f);
    for (int i = 0; i < 3; ++i) {
      f(c.eso_[i].z1);
      f(c.eso_[i].z2);
      f(c.eso_[i].z3);
      f(c.u_prev_[i]);
    }
  }
  template <class F>
  static void Visit(AnyController& c, F&& f) {
    std::visit([&](auto& impl) { Visit(impl, f); }, c.impl_);
  }
};

std::vector<std::string> ControllerStateNames(ControllerKind k) {
  std::vector<std::string> n;
  if (k == ControllerKind::kSmc) return n;
  for (const char* a : {"x", "y", "z"}) n.push_back(std::string("pid.") + a + ".integral");
  for (int i = 0; i < 3; ++i) {
    const std::string p = kAngle[i];
    switch (k) {
      case ControllerKind::kPidAdrc:
        for (const char* s : {".td_v1", ".td_v2", ".eso_z1", ".eso_z2", ".eso_z3", ".u_prev"})
          n.push_back(p + s);
        break;
      case ControllerKind::kPid:
        n.push_back(p + ".integral");
        break;
      case ControllerKind::kLadrc:
        for (const char* s : {".eso_z1", ".eso_z2", ".eso_z3", ".u_prev"}) n.push_back(p + s);
        break;
      case ControllerKind::kSmc:
        break;
    }
  }
  return n;
}

int ControllerStateSize(ControllerKind k) {
  return static_cast<int>(ControllerStateNames(k).size());
}

void GetControllerState(const AnyController& c, double* out) {
  int i = 0;
  ControllerStateAccess::Visit(const_cast<AnyController&>(c), [&](double& v) { out[i++] = v; });
}

void SetControllerState(AnyController& c, const double* in) {
  int i = 0;
  ControllerStateAccess::Visit(c, [&](double& v) { v = in[i++]; });
}

}  // namespace quadlab
