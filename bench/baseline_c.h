/* Hand-written C baseline of one closed-loop PID/ADRC step (issue 6, item 1).
 *
 * Written independently of src/: same algorithm as the C++ pid-adrc controller and plant
 * (outer PID with anti-windup and the robust inverse, per-axis discrete TD with fhan, nonlinear
 * ESO, NLSEF with fal and Han's law u = (u0 - z3) / b0, RK4 of Eq. 1 with l*K4, l*K5 and
 * cos(phi)cos(theta)), flat arrays, no abstraction. It exists to be benchmarked against the
 * C++ core and checked against it (bench/baseline_equivalence_test.cpp). */
#ifndef QUADLAB_BENCH_BASELINE_C_H
#define QUADLAB_BENCH_BASELINE_C_H

#ifdef __cplusplus
extern "C" {
#endif

/* Paper-4.1 setting: plant, gains, reference, step. */
typedef struct {
  double m, g, l;
  double K[6];      /* drag K1..K6 */
  double I[3];      /* I1 (pitch), I2 (roll), I3 (yaw) */
  double dI;        /* true inertia = I (1 + dI) */
  /* outer PID per position axis x, y, z */
  double kp[3], ki[3], kd[3], ilim[3], izone[3];
  double tilt_max, u1_max;
  /* ADRC per attitude axis roll, pitch, yaw */
  double r[3], h0[3], b1[3], b2[3], b3[3], a1[3], a2[3], delta[3], b0[3];
  double k1[3], k2[3], a3[3], a4[3];
  double ref[4]; /* x, y, z, yaw set-point */
  double h;      /* step (s) */
} qlc_params;

/* Everything that evolves: plant state and controller memory. */
typedef struct {
  double x[12];     /* x y z vx vy vz roll pitch yaw p q r */
  double integ[3];  /* outer PID integrals */
  double v1[3], v2[3];
  double z1[3], z2[3], z3[3];
  double ulast[3];  /* attitude input applied during the previous step */
  double u[4];      /* input applied during the last step */
} qlc_vehicle;

void qlc_default_params(qlc_params* p);
/* At rest at the origin (paper 4.1 start). */
void qlc_reset(qlc_vehicle* v);
/* One control update + one RK4 step of length p->h. */
void qlc_step(const qlc_params* p, qlc_vehicle* v);

#ifdef __cplusplus
}
#endif

#endif
