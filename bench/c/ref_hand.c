/*
 * Reference (b) of the benchmark: the DELIBERATE HAND-WRITTEN BASELINE.
 *
 * A plain C implementation of the paper's printed closed forms, typed by hand on purpose
 * (it is the "what a person would write from the paper" comparison for the generated code;
 * it is not used by anything but bench/ and its test):
 *   u1 = -(1 + k1 k2)(h1 - h1r) - (k1 + k2)(h1_dot - h1r_dot) + h1r_ddot           (57)
 *   u2 = -(k5 h1r_dot + k3 k4 k5 / D + k3 / D)(eta - eta_r) - (k4 k5 + 1)(h2 - h2r)
 *        - (k4 + k5)(h2_dot - h2r_dot) - (k3 k5 / D + h1r_dot + 2 k3 k4 / D) E + h2r_ddot  (58)
 *   D  = h1r_dot - k1 (h1 - h1r)
 * with the bracket E of (58) read as eta_e_dot of (34),
 *   E  = h1_dot (h2 - h2r) + (h1_dot - h1r_dot) h2r
 * (the printed bracket lacks the product with h2r; see docs/derivation.md, (58)), and the
 * linearizing feedback tau = beta(x)^-1 (u - alpha(x)) of (20), (23) with the derived
 * gamma1 = a b d m / I (the printed a b d m / L is an erratum, docs/derivation.md (20)),
 * gamma2 = L / (r I), gamma3 = 1 / (r m), a = r/2, b = r/(2L).
 * Normal coordinates (27): h1 = theta, h1_dot = b (omega_r - omega_l),
 * h2 = x0 cos(theta) + y0 sin(theta), eta = x0 sin(theta) - y0 cos(theta),
 * h2_dot = a (omega_r + omega_l) - eta h1_dot; the reference's from the jet
 * (x_r, x_r', x_r'', y_r, y_r', y_r'', theta_r, theta_r', theta_r'').
 *
 * This is the paper variant of the controller; tests/test_bench_reference.py checks it
 * against the generated wmr_ctrl_paper (and wmr_ctrl_paper_f) so that it cannot drift.
 * Only tau is computed (no diagnostics, no input checks): the bare formula.
 *
 * Compiled twice: as double (hand_ctrl_paper) and with -DHAND_FLOAT as float
 * (hand_ctrl_paper_f, float-only arithmetic).
 */
#include <math.h>

#ifdef HAND_FLOAT
typedef float real;
#define FN hand_ctrl_paper_f
#define SIN sinf
#define COS cosf
#define R(c) c##f
#else
typedef double real;
#define FN hand_ctrl_paper
#define SIN sin
#define COS cos
#define R(c) c
#endif

void FN(const real x[5], const real ref[10], const real p[5], const real k[5], real tau[2]);

void FN(const real x[5], const real ref[10], const real p[5], const real k[5], real tau[2])
{
  const real r = p[0], L = p[1], m = p[2], I = p[3], d = p[4];
  const real k1 = k[0], k2 = k[1], k3 = k[2], k4 = k[3], k5 = k[4];
  const real a = r / R(2.0), b = r / (R(2.0) * L);
  const real g1 = a * b * d * m / I, g2 = L / (r * I), g3 = R(1.0) / (r * m);
  /* state in normal coordinates (27) */
  const real c = COS(x[2]), s = SIN(x[2]);
  const real wr = x[3], wl = x[4];
  const real h1 = x[2], h1d = b * (wr - wl);
  const real h2 = x[0] * c + x[1] * s;
  const real eta = x[0] * s - x[1] * c;
  const real h2d = a * (wr + wl) - eta * h1d;
  /* reference jet -> h1r, h2r, eta_r and derivatives */
  const real xr = ref[0], xrd = ref[1], xrdd = ref[2], yr = ref[3], yrd = ref[4], yrdd = ref[5];
  const real h1r = ref[6], h1rd = ref[7], h1rdd = ref[8];
  const real cr = COS(h1r), sr = SIN(h1r);
  const real h2r = xr * cr + yr * sr;
  const real etar = xr * sr - yr * cr;
  const real h2rd = xrd * cr + yrd * sr - etar * h1rd;
  const real h2rdd = xrdd * cr + yrdd * sr + R(2.0) * h1rd * (yrd * cr - xrd * sr)
                     - h2r * h1rd * h1rd - etar * h1rdd;
  /* (57), (58) */
  const real D = h1rd - k1 * (h1 - h1r);
  const real E = h1d * (h2 - h2r) + (h1d - h1rd) * h2r;
  const real u1 = -(R(1.0) + k1 * k2) * (h1 - h1r) - (k1 + k2) * (h1d - h1rd) + h1rdd;
  const real u2 = -(k5 * h1rd + k3 * k4 * k5 / D + k3 / D) * (eta - etar)
                  - (k4 * k5 + R(1.0)) * (h2 - h2r) - (k4 + k5) * (h2d - h2rd)
                  - (k3 * k5 / D + h1rd + R(2.0) * k3 * k4 / D) * E + h2rdd;
  /* alpha, beta of (20); tau = beta^-1 (u - alpha), (23) */
  const real w2 = wr * wr - wl * wl;
  const real al1 = g1 * w2;
  const real al2 = -h1d * h1d * h2 - d * h1d * h1d - g1 * eta * w2;
  const real v1 = u1 - al1, v2 = u2 - al2;
  const real det = R(2.0) * g2 * g3;
  tau[0] = ((g3 + g2 * eta) * v1 + g2 * v2) / det;
  tau[1] = (-(g3 - g2 * eta) * v1 + g2 * v2) / det;
}
