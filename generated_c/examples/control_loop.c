/* Control loop with the float build of the exact controller: init once, step per period.
 * Compiled and run by tests/test_codegen_example.py and, through CMake and pkg-config, by
 * tests/test_consumer.py; the same text is shown in generated_c/README.md.
 * Build (from the repository root):
 *   cc -std=c99 -O2 -Igenerated_c generated_c/examples/control_loop.c generated_c/wmr_*.c -lm
 */
#include <stdio.h>

#include "wmr.h"

int main(void)
{
  /* Table 1 parameters (r, L, m, I, d) and Table 2 tracking gains (k1..k5) */
  const float p[WMR_NP] = {0.05f, 0.135f, 4.0f, 2.5f, 0.05f};
  const float k[WMR_NK] = {2.5f, 8.0f, 6.5f, 60.0f, 9.0f};
  const float rp[WMR_NRP] = {1.0f, 0.05f, 0.0f, 5.0f}; /* circle (74): A, w, theta_r0, rate */
  float x[WMR_NX] = {0.3f, -0.7f, 0.6458f, 0.0f, 0.0f}; /* x0, y0, theta, omega_r, omega_l */
  float diag[WMR_NDIAG] = {0};
  const float dt = 0.001f; /* control period [s] */
  wmr_ctx_f ctx;
  int step, faults = 0;
  /* once: validate p and k (a refused context makes every step return WMR_E_BAD_CTX) */
  if (wmr_init_f(&ctx, p, k) != WMR_OK) {
    return 1;
  }
  for (step = 0; step < 2000; ++step) {
    float t[1], ref[WMR_NREF], tau[WMR_NTAU], xdot[WMR_NX];
    int i, st;
    t[0] = (float)step * dt;
    if (wmr_ref_circle_f(t, rp, ref) != WMR_OK) {
      return 1;
    }
    /* every period: diag NULL (not computed), except every 100th period for logging */
    st = wmr_ctrl_exact_step_f(&ctx, x, ref, tau, step % 100 == 99 ? diag : NULL);
    if (st != WMR_OK) {
      /* tau is {0, 0} and safe to apply; diag[WMR_DIAG_D] holds D on WMR_E_SINGULAR */
      ++faults;
    }
    /* on the robot: send tau to the motor drivers; here: one Euler step of the plant */
    if (wmr_plant_f(x, tau, p, xdot) != WMR_OK) {
      return 1;
    }
    for (i = 0; i < WMR_NX; ++i) {
      x[i] += dt * xdot[i];
    }
  }
  printf("faults %d V %.6g xi1e %.6g eta_e %.6g\n", faults, (double)diag[WMR_DIAG_V],
         (double)diag[WMR_DIAG_XI1E], (double)diag[WMR_DIAG_ETA_E]);
  return 0;
}
