// Fills the C baseline's parameter block from the C++ parameter set, so that the baseline flies
// with whatever the defaults currently are (the C code itself shares nothing with src/).
#pragma once

#include "baseline_c.h"
#include "controllers.hpp"
#include "params.hpp"

inline qlc_params BaselineParamsFrom(const quadlab::Params& p, const quadlab::Reference& ref,
                                     double h) {
  qlc_params c;
  qlc_default_params(&c);
  const quadlab::PlantParams& pp = p.plant;
  c.m = pp.m;
  c.g = pp.g;
  c.l = pp.l;
  const double K[6] = {pp.K1, pp.K2, pp.K3, pp.K4, pp.K5, pp.K6};
  for (int i = 0; i < 6; ++i) c.K[i] = K[i];
  c.I[0] = pp.I1;
  c.I[1] = pp.I2;
  c.I[2] = pp.I3;
  c.dI = pp.dI;
  const quadlab::PidGains* g[3] = {&p.pid.x, &p.pid.y, &p.pid.z};
  for (int i = 0; i < 3; ++i) {
    c.kp[i] = g[i]->kp;
    c.ki[i] = g[i]->ki;
    c.kd[i] = g[i]->kd;
    c.ilim[i] = g[i]->i_limit;
    c.izone[i] = g[i]->i_zone;
  }
  c.tilt_max = p.pid.tilt_max;
  c.u1_max = p.pid.u1_max;
  for (int i = 0; i < 3; ++i) {
    const quadlab::AdrcAxisParams& a = p.adrc[i];
    c.r[i] = a.r;
    c.h0[i] = a.h0;
    c.b1[i] = a.eso.beta1;
    c.b2[i] = a.eso.beta2;
    c.b3[i] = a.eso.beta3;
    c.a1[i] = a.eso.alpha1;
    c.a2[i] = a.eso.alpha2;
    c.delta[i] = a.eso.delta;
    c.b0[i] = a.eso.b0;
    c.k1[i] = a.k1;
    c.k2[i] = a.k2;
    c.a3[i] = a.alpha3;
    c.a4[i] = a.alpha4;
  }
  c.ref[0] = ref.x;
  c.ref[1] = ref.y;
  c.ref[2] = ref.z;
  c.ref[3] = ref.yaw;
  c.h = h;
  return c;
}
