/* Hand-written C baseline of the closed-loop PID/ADRC step; see baseline_c.h. */
#include "baseline_c.h"

#include <math.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

static double sgn(double x) { return (double)((x > 0) - (x < 0)); }
static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

static double wrap(double a) {
  if (a > -PI && a <= PI) return a;
  a = remainder(a, 2 * PI);
  return a <= -PI ? a + 2 * PI : a;
}

static double fal(double e, double alpha, double delta) {
  double ae = fabs(e);
  if (delta > 0 && ae <= delta) return e / pow(delta, 1.0 - alpha);
  return pow(ae, alpha) * sgn(e);
}

static double fhan(double x1, double x2, double r, double h0) {
  double d = r * h0 * h0, a0 = h0 * x2, y = x1 + a0;
  double a1 = sqrt(d * (d + 8.0 * fabs(y)));
  double a2 = a0 + sgn(y) * (a1 - d) / 2.0;
  double a = (a0 + y - a2) * (sgn(y + d) - sgn(y - d)) / 2.0 + a2;
  double fa = (sgn(a + d) - sgn(a - d)) / 2.0;
  return -r * (a / d - sgn(a)) * fa - r * sgn(a);
}

void qlc_default_params(qlc_params* p) {
  memset(p, 0, sizeof *p);
  p->m = 2.0;
  p->g = 9.8;
  p->l = 0.2;
  for (int i = 0; i < 3; ++i) {
    p->K[i] = 0.010;
    p->K[3 + i] = 0.012;
  }
  p->I[0] = 1.25;
  p->I[1] = 1.25;
  p->I[2] = 2.5;
  p->dI = 0;
  for (int i = 0; i < 2; ++i) {
    p->kp[i] = 0.6;
    p->ki[i] = 0.05;
    p->kd[i] = 1.4;
    p->ilim[i] = 0.5;
    p->izone[i] = 0.5;
  }
  p->kp[2] = 2.0;
  p->ki[2] = 0.3;
  p->kd[2] = 3.0;
  p->ilim[2] = 1.0;
  p->izone[2] = 0.5;
  p->tilt_max = 0.5236;
  p->u1_max = 30.0;
  for (int i = 0; i < 3; ++i) {
    p->r[i] = 1.5;
    p->h0[i] = 0.01;
    p->b1[i] = 30;
    p->b2[i] = 300;
    p->b3[i] = 1000;
    p->a1[i] = 0.5;
    p->a2[i] = 0.25;
    p->delta[i] = 0.01;
    p->b0[i] = 2;
    p->k1[i] = 6;
    p->k2[i] = 8;
    p->a3[i] = 0.75;
    p->a4[i] = 1.0;
  }
  p->ref[0] = 4;
  p->ref[1] = 3;
  p->ref[2] = 6;
  p->ref[3] = 45 * PI / 180;
  p->h = 0.001;
}

void qlc_reset(qlc_vehicle* v) { memset(v, 0, sizeof *v); }

/* Eq. 1: dx = f(x, u). */
static void deriv(const qlc_params* p, const double* x, const double* u, double* dx) {
  double sf = sin(x[6]), cf = cos(x[6]);
  double st = sin(x[7]), ct = cos(x[7]);
  double ss = sin(x[8]), cs = cos(x[8]);
  double k = 1.0 + p->dI;
  dx[0] = x[3];
  dx[1] = x[4];
  dx[2] = x[5];
  dx[3] = u[0] * (cs * st * cf + ss * sf) - p->K[0] * x[3] / p->m;
  dx[4] = u[0] * (ss * st * cf - cs * sf) - p->K[1] * x[4] / p->m;
  dx[5] = u[0] * cf * ct - p->g - p->K[2] * x[5] / p->m;
  dx[6] = x[9];
  dx[7] = x[10];
  dx[8] = x[11];
  dx[9] = u[1] / k - p->l * p->K[4] * x[9] / (p->I[1] * k);
  dx[10] = u[2] / k - p->l * p->K[3] * x[10] / (p->I[0] * k);
  dx[11] = u[3] / k - p->K[5] * x[11] / (p->I[2] * k);
}

/* Outer PID with conditional integration, integral separation and a clamped integral. */
static double pid(const qlc_params* p, int i, double* integ, double e, double de, double lim) {
  double out = p->kp[i] * e + p->ki[i] * *integ + p->kd[i] * de;
  int frozen = (fabs(out) >= lim && e * out > 0) || !(fabs(e) < p->izone[i]);
  double next = *integ + e * p->h;
  if (!frozen && isfinite(next)) *integ = next;
  if (p->ki[i] > 0)
    *integ = clampd(*integ, -p->ilim[i] / p->ki[i], p->ilim[i] / p->ki[i]);
  else
    *integ = 0;
  return p->kp[i] * e + p->ki[i] * *integ + p->kd[i] * de;
}

void qlc_step(const qlc_params* p, qlc_vehicle* v) {
  const double h = p->h;
  double* x = v->x;

  /* --- outer loop: desired accelerations, U1, robust inverse for roll/pitch set-points */
  double alat = p->g * tan(p->tilt_max);
  double ax = pid(p, 0, &v->integ[0], p->ref[0] - x[0], -x[3], alat);
  double ay = pid(p, 1, &v->integ[1], p->ref[1] - x[1], -x[4], alat);
  double az = pid(p, 2, &v->integ[2], p->ref[2] - x[2], -x[5], p->u1_max - p->g);
  double cz = cos(x[6]) * cos(x[7]);
  if (cz < 0.2) cz = 0.2;
  double u1 = clampd((az + p->g + p->K[2] * x[5] / p->m) / cz, 0.0, p->u1_max);
  double axd = ax + p->K[0] * x[3] / p->m, ayd = ay + p->K[1] * x[4] / p->m;
  double sy = sin(x[8]), cy = cos(x[8]);
  double att_ref[3] = {0, 0, p->ref[3]};
  if (u1 > 1e-6) {
    double phd = asin(clampd((axd * sy - ayd * cy) / u1, -1.0, 1.0));
    phd = clampd(phd, -p->tilt_max, p->tilt_max);
    double thd = asin(clampd((axd * cy + ayd * sy) / (u1 * cos(phd)), -1.0, 1.0));
    att_ref[0] = phd;
    att_ref[1] = clampd(thd, -p->tilt_max, p->tilt_max);
  }

  /* --- inner loop: ADRC per axis */
  double u[4];
  u[0] = u1;
  for (int i = 0; i < 3; ++i) {
    double ang = x[6 + i];
    /* TD */
    double et = v->v1[i] - att_ref[i];
    if (i == 2) et = wrap(et);
    double h0 = p->h0[i] > h ? p->h0[i] : h;
    double fh = fhan(et, v->v2[i], p->r[i], h0);
    v->v1[i] += h * v->v2[i];
    v->v2[i] += h * fh;
    /* ESO with the input of the previous step */
    double eo = v->z1[i] - ang;
    if (i == 2) eo = wrap(eo);
    double f1 = fal(eo, p->a1[i], p->delta[i]), f2 = fal(eo, p->a2[i], p->delta[i]);
    double z1 = v->z1[i] + h * (v->z2[i] - p->b1[i] * eo);
    double z2 = v->z2[i] + h * (v->z3[i] - p->b2[i] * f1 + p->b0[i] * v->ulast[i]);
    double z3 = v->z3[i] - h * p->b3[i] * f2;
    v->z1[i] = z1;
    v->z2[i] = z2;
    v->z3[i] = z3;
    /* NLSEF and compensation */
    double e1 = v->v1[i] - z1;
    if (i == 2) e1 = wrap(e1);
    double e2 = v->v2[i] - z2;
    double u0 = p->k1[i] * fal(e1, p->a3[i], p->delta[i]) + p->k2[i] * fal(e2, p->a4[i], p->delta[i]);
    double ui = (u0 - z3) / p->b0[i];
    if (!isfinite(ui)) ui = 0;
    v->ulast[i] = ui;
    u[1 + i] = ui;
  }
  memcpy(v->u, u, sizeof u);

  /* --- RK4, input held */
  double k1[12], k2[12], k3[12], k4[12], t[12];
  deriv(p, x, u, k1);
  for (int j = 0; j < 12; ++j) t[j] = x[j] + 0.5 * h * k1[j];
  deriv(p, t, u, k2);
  for (int j = 0; j < 12; ++j) t[j] = x[j] + 0.5 * h * k2[j];
  deriv(p, t, u, k3);
  for (int j = 0; j < 12; ++j) t[j] = x[j] + h * k3[j];
  deriv(p, t, u, k4);
  for (int j = 0; j < 12; ++j) x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
}
