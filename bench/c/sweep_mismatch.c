/*
 * Batch closed-loop driver for the model-mismatch sweep (hand-written, no formulas).
 *
 * The C harness (harness/c/wmr_sim.c) gives the controller and the plant the same
 * parameters p; this driver runs the same loop -- classical RK4 of the generated
 * wmr_plant with step dt, the generated controller every step (zero-order hold), optional
 * saturation |tau| <= tau_max, no measurement noise, reference (74) from wmr_ref_circle --
 * but with separate plant parameters (p_plant) and controller parameters (p_ctrl).
 * Divergence: non-finite state, |x0| or |y0| > 100 m, or a wheel speed > 1e4 rad/s (the
 * harness defaults).  Metrics as harness/metrics.py: RMSE over the samples every 10 control
 * periods (and the last step) of x - x_r, y - y_r and wrap(theta - theta_r).
 *
 * stdin, one case per line (whitespace separated):
 *   variant(0 paper, 1 exact, 2 robust) tau_max t_end dt x0[5] p_plant[5] p_ctrl[5] k[5] rp[4]
 *   and for variant 2 also g[4] chi_max[2] b_range[2] (robust variant, an extension beyond
 *   the paper: its limit tau_max acts inside the law, its state starts at (0, 0, theta(0),
 *   r/(2L) of p_ctrl); b_range relative to that r/(2L))
 * stdout, one line per case:
 *   diverged worst_status nonzero_status_samples rmse_x rmse_y rmse_theta final_pos_err peak_abs_tau
 * Exit status 2 on a malformed line.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "wmr.h"
#include "wmr_rk4.h"

static double wrap(double a) { return atan2(sin(a), cos(a)); }


static int read_vec(double *v, int n)
{
  int i;
  for (i = 0; i < n; i++)
    if (scanf("%lf", &v[i]) != 1 || !isfinite(v[i])) return 0;
  return 1;
}

int main(void)
{
  int variant;
  double tau_max, t_end, dt;
  double x0[WMR_NX], pp[WMR_NP], pc[WMR_NP], k[WMR_NK], rp[WMR_NRP];
  double g[4], chi_max[2], b_range[2], cs[4], lim[6], d8[WMR_NDIAG + 1];
  while (scanf("%d", &variant) == 1) {
    double x[WMR_NX], ref[WMR_NREF], tau[2], diag[WMR_NDIAG];
    double sx = 0, sy = 0, sth = 0, peak = 0, ex = 0, ey = 0;
    long i, nsteps, nrow = 0, nbad = 0;
    int j, st, worst = 0, diverged = 0;
    if (scanf("%lf %lf %lf", &tau_max, &t_end, &dt) != 3 || !read_vec(x0, WMR_NX) ||
        !read_vec(pp, WMR_NP) || !read_vec(pc, WMR_NP) || !read_vec(k, WMR_NK) ||
        !read_vec(rp, WMR_NRP) || variant < 0 || variant > 2 ||
        (variant == 2 && (!read_vec(g, 4) || !read_vec(chi_max, 2) || !read_vec(b_range, 2))) ||
        !(dt > 0) ||
        !(t_end > 0) || t_end / dt > 1e9 || !(tau_max >= 0)) {
      fprintf(stderr, "sweep_mismatch: malformed case\n");
      return 2;
    }
    nsteps = (long)floor(t_end / dt + 0.5);
    for (j = 0; j < WMR_NX; j++) x[j] = x0[j];
    if (variant == 2) {
      cs[0] = cs[1] = 0.0;
      cs[2] = x0[2];
      cs[3] = pc[0] / (2.0 * pc[1]);
      lim[0] = tau_max > 0 ? tau_max : HUGE_VAL;
      lim[1] = dt;
      lim[2] = chi_max[0];
      lim[3] = chi_max[1];
      lim[4] = b_range[0] * cs[3];
      lim[5] = b_range[1] * cs[3];
    }
    for (i = 0;; i++) {
      double t = (double)i * dt, xn[WMR_NX];
      wmr_ref_circle(&t, rp, ref);
      if (variant == 2)
        st = wmr_ctrl_robust(x, ref, pc, k, g, cs, lim, tau, d8, cs);
      else
        st = variant ? wmr_ctrl_exact(x, ref, pc, k, tau, diag)
                     : wmr_ctrl_paper(x, ref, pc, k, tau, diag);
      if (st > worst) worst = st;
      if (st) nbad++;
      if (tau_max > 0)
        for (j = 0; j < 2; j++) {
          if (tau[j] > tau_max) tau[j] = tau_max;
          if (tau[j] < -tau_max) tau[j] = -tau_max;
        }
      for (j = 0; j < 2; j++)
        if (fabs(tau[j]) > peak) peak = fabs(tau[j]);
      if (i % 10 == 0 || i == nsteps) {
        double eth = wrap(x[2] - ref[6]);
        ex = x[0] - ref[0];
        ey = x[1] - ref[3];
        sx += ex * ex;
        sy += ey * ey;
        sth += eth * eth;
        nrow++;
      }
      if (i >= nsteps) break;
      for (j = 0; j < WMR_NX; j++) xn[j] = x[j];
      rk4(xn, tau, pp, dt);
      for (j = 0; j < WMR_NX; j++)
        if (!isfinite(xn[j])) diverged = 1;
      if (fabs(xn[0]) > 100.0 || fabs(xn[1]) > 100.0 || fabs(xn[3]) > 1e4 || fabs(xn[4]) > 1e4)
        diverged = 1;
      if (diverged) break;
      for (j = 0; j < WMR_NX; j++) x[j] = xn[j];
    }
    printf("%d %d %ld %.17g %.17g %.17g %.17g %.17g\n", diverged, worst, nbad, sqrt(sx / nrow),
           sqrt(sy / nrow), sqrt(sth / nrow), hypot(ex, ey), peak);
    fflush(stdout);
  }
  return 0;
}
