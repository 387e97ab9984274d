/* Park at a charging dock with the float posture mode, and stay parked.  Compiled and run
 * by tests/test_codegen_example.py; the same text is shown in generated_c/README.md.
 * Build (from the repository root):
 *   cc -std=c99 -O2 -Igenerated_c generated_c/examples/park_loop.c generated_c/wmr_*.c -lm
 */
#include <stdio.h>

#include "wmr.h"

int main(void)
{
  /* Table 1 parameters (r, L, m, I, d) and Table 2 posture gains (k1..k5) */
  const float p[WMR_NP] = {0.05f, 0.135f, 4.0f, 2.5f, 0.05f};
  const double pd[WMR_NP] = {0.05, 0.135, 4.0, 2.5, 0.05};   /* the simulated robot */
  const float k[WMR_NK] = {2.5f, 6.0f, 6.0f, 20.0f, 10.0f};
  const float dock[3] = {2.0f, -1.5f, 1.5707964f}; /* goal pose x_g, y_g, theta_g */
  const float dt = 0.001f;                          /* control period [s] */
  float x[WMR_NX] = {-1.0f, 1.0f, 0.3f, 0.0f, 0.0f};  /* x0, y0, theta, omega_r, omega_l */
  float diag[WMR_NDIAG_POSTURE] = {0};
  wmr_ctx_f ctx;     /* init once */
  wmr_state_f st;    /* caller-owned state: the mode and the previous pose */
  int step, faults = 0;
  if (wmr_init_f(&ctx, p, k) != WMR_OK || wmr_set_goal_f(&ctx, dock) != WMR_OK
      || wmr_set_period_f(&ctx, dt) != WMR_OK || wmr_state_init_f(&ctx, &st) != WMR_OK) {
    return 1;
  }
  for (step = 0; step < 120000; ++step) {   /* two minutes */
    float tau[WMR_NTAU];
    double xd[WMR_NX], td[WMR_NTAU], xdot[WMR_NX];
    int i, j;
    if (wmr_posture_step_f(&ctx, &st, x, tau, diag) != WMR_OK) {
      ++faults;                             /* tau is {0, 0}: safe to apply */
    }
    /* on the robot: send tau to the motor drivers; here: ten Euler steps of the plant, in
     * double (the robot's motion is not quantised to float) */
    for (i = 0; i < WMR_NX; ++i) {
      xd[i] = (double)x[i];
    }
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
    for (i = 0; i < WMR_NX; ++i) {
      x[i] = (float)xd[i];                  /* the measured state, in float */
    }
  }
  printf("faults %d mode %d x %.6g y %.6g theta %.6g\n", faults, st.mode, (double)x[0],
         (double)x[1], (double)x[2]);
  return 0;
}
