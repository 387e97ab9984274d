/* Follow a circle with its tangent heading with the float tracking mode, within a torque
 * limit a floor passes, from a start 1 m off, with the heading wrapped as an IMU gives it.
 * Compiled and run by tests/test_codegen_example.py; the same text is shown in
 * generated_c/README.md.  Build (from the repository root):
 *   cc -std=c99 -O2 -Igenerated_c generated_c/examples/track_loop.c generated_c/wmr_*.c -lm
 */
#include <math.h>
#include <stdio.h>

#include "wmr.h"

int main(void)
{
  /* Table 1 parameters (r, L, m, I, d); the paper's gains k1..k5 are not used by this mode */
  const float p[WMR_NP] = {0.05f, 0.135f, 4.0f, 2.5f, 0.05f};
  const double pd[WMR_NP] = {0.05, 0.135, 4.0, 2.5, 0.05};   /* the simulated robot */
  const float k[WMR_NK] = {2.5f, 8.0f, 6.5f, 60.0f, 9.0f};
  const float rp[WMR_NRP] = {1.0f, 0.05f, 1.5707964f, 0.05f}; /* A, w, tangent heading */
  const float dt = 0.001f;                                    /* control period [s] */
  double xd[WMR_NX] = {0.3, -0.7, 0.6457718, 0.0, 0.0};       /* the Sec. 6 start */
  float tau_peak = 0.0f;
  wmr_ctx_f ctx;     /* init once */
  wmr_state_f st;    /* caller-owned state: filter, integrators, wheel-speed observer */
  int step, faults = 0;
  if (wmr_init_f(&ctx, p, k) != WMR_OK || wmr_set_torque_limit_f(&ctx, 0.5f) != WMR_OK
      || wmr_set_track_period_f(&ctx, dt) != WMR_OK || wmr_state_init_f(&ctx, &st) != WMR_OK) {
    return 1;
  }
  for (step = 0; step < 120000; ++step) {   /* two minutes */
    float x[WMR_NX], ref[WMR_NREF], tau[WMR_NTAU];
    const float t = (float)step * dt;
    double td[WMR_NTAU], xdot[WMR_NX];
    int i, j;
    for (i = 0; i < WMR_NX; ++i) {
      x[i] = (float)xd[i];                  /* the measured state, in float ... */
    }
    x[2] = (float)atan2(sin(xd[2]), cos(xd[2]));   /* ... the heading wrapped */
    if (wmr_ref_circle_f(&t, rp, ref) != WMR_OK || wmr_track_step_f(&ctx, &st, x, ref, tau, 0) != WMR_OK) {
      ++faults;                             /* tau is {0, 0}: safe to apply */
    }
    if (fabsf(tau[0]) > tau_peak) tau_peak = fabsf(tau[0]);
    if (fabsf(tau[1]) > tau_peak) tau_peak = fabsf(tau[1]);
    /* on the robot: send tau to the motor drivers; here: ten Euler steps of the plant */
    td[0] = (double)tau[0];
    td[1] = (double)tau[1];
    for (j = 0; j < 10; ++j) {
      if (wmr_plant(xd, td, pd, xdot) != WMR_OK) {
        return 1;
      }
      for (i = 0; i < WMR_NX; ++i) {
        xd[i] += 0.1 * (double)dt * xdot[i];
      }
    }
  }
  {
    const double t = 120.0;
    printf("faults %d peak %.6g error %.6g\n", faults, (double)tau_peak,
           hypot(xd[0] - cos(0.05 * t), xd[1] - sin(0.05 * t)));
  }
  return 0;
}
