/*
 * libFuzzer target over every generated C entry point (hand-written, no formulas).
 *
 * Input: byte 0 selects the function (bits 0-3: one of the 16 entry points, double and
 * float builds) and the decoding (bit 7): raw -- the remaining bytes are the input entries
 * as native doubles/floats (NaN, Inf, denormals, huge values, anything), zero-padded;
 * scaled -- each entry is a little-endian int16 / 256 (|v| < 128, to reach the valid paths).
 * Asserts (abort, reported by libFuzzer) the documented contract of generated_c/README.md:
 *   - the status is one of 0..4;
 *   - any non-finite input entry gives WMR_E_NONFINITE_INPUT (1) (checked first);
 *   - with finite inputs, an invalid parameter/gain (r, L, m, I, k1..k5 <= 0 or I < m d^2) gives
 *     WMR_E_BAD_PARAM (4);
 *   - status 0: every output entry is finite;
 *   - status != 0: every output is 0, except the controllers' diag[WMR_DIAG_D], which may
 *     hold D (finite inputs and valid parameters);
 *   - WMR_E_SINGULAR (2) only from the controllers.
 * Byte 0 with bit 6 set selects the init + step mode instead (fuzz_step below): bit 0 the
 * variant (paper / exact), bit 1 the build (double / float), bit 2 diag (NULL / a buffer),
 * bit 3 the context (made by wmr_init from decoded p, k / the next sizeof(ctx) input bytes
 * as a raw, garbage context image), bit 4 (made by wmr_init only) change one byte of p or k
 * after init (the two bytes after the values pick it and its xor mask), bit 7 the decoding.
 * Asserted: wmr_init returns 4 exactly for non-finite or out-of-range p, k and 0 otherwise;
 * a step on a context that init refused, or changed after init, returns WMR_E_BAD_CTX (5)
 * with zero torque (and zero diag); a step on an initialised context follows the contract
 * above (status 0..3, 1 exactly for non-finite x or ref); a step on a garbage image returns
 * some status 0..5 (5 but for a matching check word, which the fuzzer may construct from
 * the compares it traces), finite torque on 0 and zero torque otherwise -- and never
 * undefined behaviour (sanitizers).
 * Byte 0 with bits 6 and 5 set selects the posture mode (fuzz_posture below): bit 1 the
 * build, bit 2 diag (NULL / a buffer), bit 3 the state (wmr_state_init / a garbage image),
 * bit 4 (wmr_state_init's state only) change one byte of one field of the context or the
 * state after the first step (the two bytes after the values: field and mask), bit 7 the
 * decoding; then p, k, goal, park, period and up to four states, stepped through one
 * context and state. Asserted: the
 * setters' status codes follow their rules (wmr_set_goal 1 exactly for a non-finite goal,
 * wmr_set_park 4 exactly outside 0 <= in < out, w_in >= 0, k_d > 0, k_p >= 0, phi2_park >
 * 0 or non-finite, wmr_set_period 4 exactly for dt < 0 or non-finite), a refused context
 * or a context or state changed after init gives 5 with zero torque, a garbage state any
 * status (5 but for a matching check word), an initialised context and state give
 * 1 exactly for a non-finite state, status 0..5, finite torque and mode 0/1/2 on 0, zero
 * torque on any error.
 * Byte 0 with bit 4 set and bits 5, 6 clear selects the robust variant (fuzz_robust below,
 * an extension beyond the paper): bit 1 the build, bit 7 the decoding; then x, ref, p, k,
 * g, cs, lim (39 entries) for one call of wmr_ctrl_robust(_f). Asserted: status 0..4; 1
 * exactly for a NaN anywhere or a non-finite entry other than +inf in tau_max, chi1_max,
 * chi2_max (+inf there means "no limit"); with no such entry, 4 exactly for an entry out
 * of its range (p, k as above; c1, c2, gamma_b >= 0; l_o, b_hat, every lim entry > 0;
 * b_lo < b_hi); status 0: finite outputs, |tau| <= tau_max (to rounding), sigma in
 * [0, 1], |chi_i next| <= chi_i_max and b_hat next in [b_lo, b_hi]; status != 0: zero tau,
 * zero diag except D (itself 0 for status 1 and 4), and cs_next = cs (0 if cs is not finite).
 * Byte 0 with bit 5 set and bits 4, 6 clear selects the tracking mode and the limits
 * (fuzz_track below, an extension beyond the paper): bit 1 the build, bit 2 diag (NULL / a
 * buffer), bit 3 also step the posture mode on the same context, bit 7 the decoding; then p,
 * k, tau_max, tau_stall, omega_free, h and up to four (x, ref) samples stepped through one
 * context and state. Asserted: wmr_set_torque_limit 4 exactly unless tau_max > 0 (+inf
 * allowed), wmr_set_motor 4 exactly unless (0, 0) or both finite and > 0, wmr_set_track_period
 * 4 exactly unless finite and > 0; a context without a period gives 5; status 0..5, 1
 * exactly for a non-finite x or ref on a context with a period; status 0: finite torque
 * with abs(tau_i) <= tau_max and <= tau_stall (1 - abs(x[3+i]) / omega_free) of the
 * context's limits (the contract, in the build's precision), for the tracking and the
 * posture mode; any error: zero torque.
 * Built with clang -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
 * (bench/fuzz.py), so out-of-bounds accesses and undefined behaviour abort as well.
 * With -DFUZZ_REPLAY_MAIN (no -fsanitize=fuzzer) it is a replay tool instead: it runs
 * every file given on the command line and prints, per entry point, how many inputs
 * ended in each status code ("status <name> <n0> <n1> <n2> <n3> <n4>").
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wmr.h"

#define MAXIN 25
#define MAXOUT 9

typedef struct {
  const char *name;
  int nin, in_size[4], nout, out_size[2];
  int p_port, k_port; /* index of the parameter / gain port, -1 if none */
  int ctrl;
  int dbl;
} Fn;

static const Fn FNS[16] = {
  {"wmr_ctrl_paper", 4, {5, 10, 5, 5}, 2, {2, 7}, 2, 3, 1, 1},
  {"wmr_ctrl_exact", 4, {5, 10, 5, 5}, 2, {2, 7}, 2, 3, 1, 1},
  {"wmr_plant", 3, {5, 2, 5, 0}, 1, {5, 0}, 2, -1, 0, 1},
  {"wmr_T", 2, {5, 5, 0, 0}, 1, {5, 0}, 1, -1, 0, 1},
  {"wmr_Tinv", 2, {5, 5, 0, 0}, 1, {5, 0}, 1, -1, 0, 1},
  {"wmr_body_vel", 2, {5, 5, 0, 0}, 1, {2, 0}, 1, -1, 0, 1},
  {"wmr_ref_circle", 2, {1, 4, 0, 0}, 1, {10, 0}, -1, -1, 0, 1},
  {"wmr_ref_lemniscate", 2, {1, 4, 0, 0}, 1, {10, 0}, -1, -1, 0, 1},
  {"wmr_ctrl_paper_f", 4, {5, 10, 5, 5}, 2, {2, 7}, 2, 3, 1, 0},
  {"wmr_ctrl_exact_f", 4, {5, 10, 5, 5}, 2, {2, 7}, 2, 3, 1, 0},
  {"wmr_plant_f", 3, {5, 2, 5, 0}, 1, {5, 0}, 2, -1, 0, 0},
  {"wmr_T_f", 2, {5, 5, 0, 0}, 1, {5, 0}, 1, -1, 0, 0},
  {"wmr_Tinv_f", 2, {5, 5, 0, 0}, 1, {5, 0}, 1, -1, 0, 0},
  {"wmr_body_vel_f", 2, {5, 5, 0, 0}, 1, {2, 0}, 1, -1, 0, 0},
  {"wmr_ref_circle_f", 2, {1, 4, 0, 0}, 1, {10, 0}, -1, -1, 0, 0},
  {"wmr_ref_lemniscate_f", 2, {1, 4, 0, 0}, 1, {10, 0}, -1, -1, 0, 0},
};

static unsigned long status_count[16][5];
/* init + step mode: [paper, exact, paper_f, exact_f][context made by init, garbage][status] */
static unsigned long step_count[4][2][6];
static const char *const STEP_NAMES[4] = {"wmr_ctrl_paper_step", "wmr_ctrl_exact_step",
                                          "wmr_ctrl_paper_step_f", "wmr_ctrl_exact_step_f"};

/* I >= m d^2 (p = r, L, m, I, d): the relation wmr_init and every entry point check, in
 * the precision of the library that checks it */
static int inertia_ok(const double *p, int flt)
{
  if (flt) {
    const float m = (float)p[2], inertia = (float)p[3], d = (float)p[4];
    return inertia >= m * d * d;
  }
  return p[3] >= p[2] * p[4] * p[4];
}

static void fail(const Fn *f, int st, const char *what)
{
  fprintf(stderr, "fuzz_wmr: %s returned %d: %s\n", f->name, st, what);
  abort();
}

static int call_d(int i, double *in[4], double *out[2])
{
  switch (i) {
  case 0: return wmr_ctrl_paper(in[0], in[1], in[2], in[3], out[0], out[1]);
  case 1: return wmr_ctrl_exact(in[0], in[1], in[2], in[3], out[0], out[1]);
  case 2: return wmr_plant(in[0], in[1], in[2], out[0]);
  case 3: return wmr_T(in[0], in[1], out[0]);
  case 4: return wmr_Tinv(in[0], in[1], out[0]);
  case 5: return wmr_body_vel(in[0], in[1], out[0]);
  case 6: return wmr_ref_circle(in[0], in[1], out[0]);
  default: return wmr_ref_lemniscate(in[0], in[1], out[0]);
  }
}

static int call_f(int i, float *in[4], float *out[2])
{
  switch (i) {
  case 0: return wmr_ctrl_paper_f(in[0], in[1], in[2], in[3], out[0], out[1]);
  case 1: return wmr_ctrl_exact_f(in[0], in[1], in[2], in[3], out[0], out[1]);
  case 2: return wmr_plant_f(in[0], in[1], in[2], out[0]);
  case 3: return wmr_T_f(in[0], in[1], out[0]);
  case 4: return wmr_Tinv_f(in[0], in[1], out[0]);
  case 5: return wmr_body_vel_f(in[0], in[1], out[0]);
  case 6: return wmr_ref_circle_f(in[0], in[1], out[0]);
  default: return wmr_ref_lemniscate_f(in[0], in[1], out[0]);
  }
}

/* the documented contract, on inputs/outputs widened to double */
static void check(const Fn *f, int st, const double *in, const double *out)
{
  int j, n = 0, nout = 0, nonfinite = 0, badparam = 0, off = 0;
  for (j = 0; j < f->nin; ++j) n += f->in_size[j];
  for (j = 0; j < f->nout; ++j) nout += f->out_size[j];
  for (j = 0; j < n; ++j)
    if (!isfinite(in[j])) nonfinite = 1;
  for (j = 0; j < f->nin; ++j) {
    int e;
    if (j == f->p_port) {
      for (e = 0; e < 5; ++e)
        if (e != 4 && !(in[off + e] > 0)) badparam = 1;
      /* I >= m d^2, in the precision of the function under test */
      if (!badparam && !inertia_ok(in + off, !f->dbl)) badparam = 1;
    }
    if (j == f->k_port)
      for (e = 0; e < 5; ++e)
        if (!(in[off + e] > 0)) badparam = 1;
    off += f->in_size[j];
  }
  if (st < 0 || st > 4) fail(f, st, "status outside 0..4");
  if (nonfinite && st != WMR_E_NONFINITE_INPUT) fail(f, st, "non-finite input not reported as 1");
  if (!nonfinite && st == WMR_E_NONFINITE_INPUT) fail(f, st, "status 1 with finite inputs");
  if (!nonfinite && badparam && st != WMR_E_BAD_PARAM) fail(f, st, "invalid parameter not reported as 4");
  if (!badparam && st == WMR_E_BAD_PARAM) fail(f, st, "status 4 with valid parameters");
  if (st == WMR_E_SINGULAR && !f->ctrl) fail(f, st, "status 2 from a non-controller");
  if (st == WMR_OK) {
    for (j = 0; j < nout; ++j)
      if (!isfinite(out[j])) fail(f, st, "status 0 with a non-finite output");
  } else {
    for (j = 0; j < nout; ++j) {
      if (f->ctrl && j == f->out_size[0] + WMR_DIAG_D) {
        if (st == WMR_E_NONFINITE_INPUT || st == WMR_E_BAD_PARAM) {
          if (out[j] != 0.0) fail(f, st, "diag[D] not 0 although D was not computed");
        }
        continue;
      }
      if (out[j] != 0.0) fail(f, st, "non-zero output on an error status (tau must be 0)");
    }
  }
}

static void fuzz_posture(const uint8_t *data, size_t size);
static void fuzz_robust(const uint8_t *data, size_t size);
static void fuzz_track(const uint8_t *data, size_t size);

static void step_fail(int fn, int st, const char *what)
{
  fprintf(stderr, "fuzz_wmr: %s returned %d: %s\n", STEP_NAMES[fn], st, what);
  abort();
}

/* next input entry as double (raw native double or float, or scaled int16 / 256) */
static double next_value(const uint8_t *data, size_t size, size_t *pos, int scaled, int dbl)
{
  if (scaled) {
    int16_t v = 0;
    if (*pos + 2 <= size) v = (int16_t)(data[*pos] | (data[*pos + 1] << 8));
    *pos += 2;
    return (double)v / 256.0;
  }
  if (dbl) {
    double v = 0.0;
    if (*pos + sizeof v <= size) memcpy(&v, data + *pos, sizeof v);
    *pos += sizeof v;
    return v;
  } else {
    float v = 0.0f;
    if (*pos + sizeof v <= size) memcpy(&v, data + *pos, sizeof v);
    *pos += sizeof v;
    return (double)v;
  }
}

/* A change after init: xor one byte of [off, off + len) of obj with a non-zero mask (two
 * input bytes at pos pick it), so that one field's bit pattern differs. */
static void tamper(void *obj, size_t off, size_t len, const uint8_t *data, size_t size,
                   size_t pos)
{
  const unsigned pick = pos + 1 < size ? (unsigned)data[pos] | (unsigned)data[pos + 1] << 8 : 0;
  const unsigned mask = pos + 2 < size ? data[pos + 2] : 0;
  unsigned char *b = (unsigned char *)obj + off + pick % len;
  *b = (unsigned char)(*b ^ (mask | 1u));
}

static void fuzz_step(const uint8_t *data, size_t size)
{
  const int exact = data[0] & 1, flt = (data[0] >> 1) & 1, want_diag = (data[0] >> 2) & 1;
  const int garbage = (data[0] >> 3) & 1, force = (data[0] >> 4) & 1, scaled = data[0] >> 7;
  const int fn = exact + 2 * flt;
  wmr_ctx dc;
  wmr_ctx_f fc;
  double pk[10], xr[15], tau[2], diag[WMR_NDIAG];
  int j, st, init_st = -1, bad_pk = 0, nonfinite = 0;
  size_t pos = 1;
  memset(&dc, 0, sizeof dc);
  memset(&fc, 0, sizeof fc);
  if (garbage) {
    size_t n = flt ? sizeof fc : sizeof dc;
    size_t avail = size > pos ? size - pos : 0;
    memcpy(flt ? (void *)&fc : (void *)&dc, data + pos, avail < n ? avail : n);
    pos += n;
  } else {
    for (j = 0; j < 10; ++j) {
      pk[j] = next_value(data, size, &pos, scaled, !flt);
      if (!isfinite(pk[j]) || (j != 4 && !(pk[j] > 0))) bad_pk = 1;
    }
    if (!bad_pk && !inertia_ok(pk, 0)) bad_pk = 1;
  }
  for (j = 0; j < 15; ++j) {
    xr[j] = next_value(data, size, &pos, scaled, !flt);
    if (!isfinite(xr[j])) nonfinite = 1;
  }
  for (j = 0; j < 2; ++j) tau[j] = NAN;
  for (j = 0; j < WMR_NDIAG; ++j) diag[j] = NAN;
  if (!flt) {
    if (!garbage) init_st = wmr_init(&dc, pk, pk + 5);
    if (!garbage && force) tamper(&dc, offsetof(wmr_ctx, p), 10 * sizeof(double), data, size, pos);
    st = (exact ? wmr_ctrl_exact_step : wmr_ctrl_paper_step)(&dc, xr, xr + 5, tau,
                                                             want_diag ? diag : 0);
  } else {
    float fpk[10], fxr[15], ftau[2] = {NAN, NAN}, fdiag[WMR_NDIAG];
    for (j = 0; j < 10; ++j) fpk[j] = (float)pk[j];
    for (j = 0; j < 15; ++j) fxr[j] = (float)xr[j];
    for (j = 0; j < WMR_NDIAG; ++j) fdiag[j] = NAN;
    if (!garbage) {
      /* the float init sees the float-rounded values: re-derive the expectation */
      bad_pk = 0;
      for (j = 0; j < 10; ++j)
        if (!isfinite(fpk[j]) || (j != 4 && !(fpk[j] > 0))) bad_pk = 1;
      if (!bad_pk && !inertia_ok(pk, 1)) bad_pk = 1;
      init_st = wmr_init_f(&fc, fpk, fpk + 5);
      if (force) tamper(&fc, offsetof(wmr_ctx_f, p), 10 * sizeof(float), data, size, pos);
    }
    nonfinite = 0;
    for (j = 0; j < 15; ++j)
      if (!isfinite(fxr[j])) nonfinite = 1;
    st = (exact ? wmr_ctrl_exact_step_f : wmr_ctrl_paper_step_f)(&fc, fxr, fxr + 5, ftau,
                                                                 want_diag ? fdiag : 0);
    for (j = 0; j < 2; ++j) tau[j] = (double)ftau[j];
    for (j = 0; j < WMR_NDIAG; ++j) diag[j] = (double)fdiag[j];
  }
  if (st < 0 || st > 5) step_fail(fn, st, "status outside 0..5");
  step_count[fn][garbage][st]++;
  if (st == WMR_OK) {
    for (j = 0; j < 2; ++j)
      if (!isfinite(tau[j])) step_fail(fn, st, "status 0 with a non-finite torque");
    if (want_diag)
      for (j = 0; j < WMR_NDIAG; ++j)
        if (!isfinite(diag[j])) step_fail(fn, st, "status 0 with a non-finite diag");
  } else {
    for (j = 0; j < 2; ++j)
      if (tau[j] != 0.0) step_fail(fn, st, "non-zero torque on an error status");
    if (want_diag)
      for (j = 0; j < WMR_NDIAG; ++j)
        if (j != WMR_DIAG_D && diag[j] != 0.0) step_fail(fn, st, "non-zero diag on an error");
  }
  if (!garbage) {
    if (init_st != (bad_pk ? WMR_E_BAD_PARAM : WMR_OK))
      step_fail(fn, init_st, "wmr_init status does not match the parameters and gains");
    if (bad_pk || force) {
      if (st != WMR_E_BAD_CTX) step_fail(fn, st, bad_pk ? "step on a refused context not reported as 5"
                                                        : "context changed after init not reported as 5");
      if (want_diag && diag[WMR_DIAG_D] != 0.0) step_fail(fn, st, "diag[D] on a refused context");
    } else {
      if (st == WMR_E_BAD_CTX || st == WMR_E_BAD_PARAM) step_fail(fn, st, "valid context refused");
      if (nonfinite != (st == WMR_E_NONFINITE_INPUT))
        step_fail(fn, st, "non-finite x/ref and status 1 disagree");
    }
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  double din[MAXIN], dout[MAXOUT + 4], win[MAXIN], wout[MAXOUT + 4];
  float fin[MAXIN], fout[MAXOUT + 4];
  double *dp_in[4], *dp_out[2];
  float *fp_in[4], *fp_out[2];
  const Fn *f;
  int i, j, n = 0, nout = 0, st, scaled;
  size_t pos = 1;
  if (size < 1) return 0;
  if ((data[0] & 0x60) == 0x60) {
    fuzz_posture(data, size);
    return 0;
  }
  if (data[0] & 0x40) {
    fuzz_step(data, size);
    return 0;
  }
  if ((data[0] & 0x70) == 0x10) {
    fuzz_robust(data, size);
    return 0;
  }
  if ((data[0] & 0x70) == 0x20) {
    fuzz_track(data, size);
    return 0;
  }
  i = data[0] & 15;
  scaled = data[0] >> 7;
  f = &FNS[i];
  for (j = 0; j < f->nin; ++j) n += f->in_size[j];
  for (j = 0; j < f->nout; ++j) nout += f->out_size[j];
  for (j = 0; j < n; ++j) {
    if (scaled) {
      int16_t v = 0;
      if (pos + 2 <= size) v = (int16_t)(data[pos] | (data[pos + 1] << 8));
      pos += 2;
      din[j] = (double)v / 256.0;
      fin[j] = (float)v / 256.0f;
    } else if (f->dbl) {
      double v = 0.0;
      if (pos + sizeof v <= size) memcpy(&v, data + pos, sizeof v);
      pos += sizeof v;
      din[j] = v;
    } else {
      float v = 0.0f;
      if (pos + sizeof v <= size) memcpy(&v, data + pos, sizeof v);
      pos += sizeof v;
      fin[j] = v;
    }
  }
  /* poison the outputs: the function must overwrite every entry */
  for (j = 0; j < MAXOUT + 4; ++j) { dout[j] = NAN; fout[j] = NAN; }
  if (f->dbl) {
    int o = 0;
    for (j = 0; j < f->nin; ++j) { dp_in[j] = din + o; o += f->in_size[j]; }
    dp_out[0] = dout;
    dp_out[1] = dout + f->out_size[0];
    st = call_d(i, dp_in, dp_out);
    check(f, st, din, dout);
    status_count[i][st]++;
  } else {
    int o = 0;
    for (j = 0; j < f->nin; ++j) { fp_in[j] = fin + o; o += f->in_size[j]; }
    fp_out[0] = fout;
    fp_out[1] = fout + f->out_size[0];
    st = call_f(i - 8, fp_in, fp_out);
    for (j = 0; j < n; ++j) win[j] = (double)fin[j];
    for (j = 0; j < nout; ++j) wout[j] = (double)fout[j];
    check(f, st, win, wout);
    status_count[i][st]++;
  }
  return 0;
}

/* posture mode: [double, float][state made by init, garbage][status] */
static unsigned long posture_count[2][2][6];

static void posture_fail(int flt, int st, const char *what)
{
  fprintf(stderr, "fuzz_wmr: wmr_posture_step%s returned %d: %s\n", flt ? "_f" : "", st, what);
  abort();
}

static int park_ok(const double *pk)
{
  int j;
  for (j = 0; j < WMR_NPARK; ++j)
    if (!isfinite(pk[j])) return 0;
  return pk[WMR_PARK_POS_IN] >= 0 && pk[WMR_PARK_POS_OUT] > pk[WMR_PARK_POS_IN]
         && pk[WMR_PARK_TH_IN] >= 0 && pk[WMR_PARK_TH_OUT] > pk[WMR_PARK_TH_IN]
         && pk[WMR_PARK_W_IN] >= 0 && pk[WMR_PARK_K_D] > 0 && pk[WMR_PARK_K_P] >= 0
         && pk[WMR_PARK_PHI2] > 0 && pk[WMR_PARK_PHI2_TURN] > 0 && pk[WMR_PARK_TH_TURN] > 0
         && pk[WMR_PARK_TH_TURN] <= WMR_PARK_TH_TURN_MAX;
}

/* the fields of a state (offset, size): a change must land in one, not in padding */
#define STATE_FIELDS(T) {{offsetof(T, mode), sizeof(int)}, {offsetof(T, have_prev), sizeof(int)}, \
  {offsetof(T, turned), sizeof(int)}, {offsetof(T, prev), sizeof(((T *)0)->prev)},          \
  {offsetof(T, turn), sizeof(((T *)0)->turn)}, {offsetof(T, have_apr), sizeof(int)},        \
  {offsetof(T, apr), sizeof(((T *)0)->apr)}, {offsetof(T, apr_T), sizeof(((T *)0)->apr_T)}, \
  {offsetof(T, apr_t), sizeof(((T *)0)->apr_t)},                                            \
  {offsetof(T, apr_hold), sizeof(((T *)0)->apr_hold)}, {offsetof(T, trk_init), sizeof(int)}, \
  {offsetof(T, trk_nuf), sizeof(((T *)0)->trk_nuf)},                                        \
  {offsetof(T, trk_chi), sizeof(((T *)0)->trk_chi)},                                        \
  {offsetof(T, trk_wh), sizeof(((T *)0)->trk_wh)}}
static const size_t DS_FIELDS[14][2] = STATE_FIELDS(wmr_state);
static const size_t FS_FIELDS[14][2] = STATE_FIELDS(wmr_state_f);

static void tamper_state(void *st, const size_t fields[14][2], const uint8_t *data, size_t size,
                         size_t pos)
{
  const unsigned f = pos < size ? data[pos] % 14u : 0;
  tamper(st, fields[f][0], fields[f][1], data, size, pos + 1);
}

static void fuzz_posture(const uint8_t *data, size_t size)
{
  const int flt = (data[0] >> 1) & 1, want_diag = (data[0] >> 2) & 1;
  const int garbage = (data[0] >> 3) & 1, force = (data[0] >> 4) & 1, scaled = data[0] >> 7;
  double v[10 + 3 + WMR_NPARK + 1 + 4 * WMR_NX];
  const int nv = (int)(sizeof v / sizeof v[0]);
  wmr_ctx dc;
  wmr_ctx_f fc;
  wmr_state ds;
  wmr_state_f fs;
  size_t pos = 1;
  int j, s, st, init_st, bad_pk = 0, ctx_ok, tampered = 0;
  memset(&dc, 0, sizeof dc);
  memset(&fc, 0, sizeof fc);
  memset(&ds, 0, sizeof ds);
  memset(&fs, 0, sizeof fs);
  if (garbage) {
    size_t n = flt ? sizeof fs : sizeof ds;
    size_t avail = size > pos ? size - pos : 0;
    memcpy(flt ? (void *)&fs : (void *)&ds, data + pos, avail < n ? avail : n);
    pos += n;
  }
  for (j = 0; j < nv; ++j) {
    v[j] = next_value(data, size, &pos, scaled, !flt);
    if (flt) v[j] = (double)(float)v[j];
  }
  for (j = 0; j < 10; ++j)
    if (!isfinite(v[j]) || (j != 4 && !(v[j] > 0))) bad_pk = 1;
  if (!bad_pk && !inertia_ok(v, flt)) bad_pk = 1;
  if (!flt) {
    int goal_bad = !isfinite(v[10]) || !isfinite(v[11]) || !isfinite(v[12]);
    init_st = wmr_init(&dc, v, v + 5);
    if (init_st != (bad_pk ? WMR_E_BAD_PARAM : WMR_OK)) posture_fail(0, init_st, "wmr_init status");
    ctx_ok = init_st == WMR_OK;
    if (ctx_ok) {
      st = wmr_set_goal(&dc, v + 10);
      if (st != (goal_bad ? WMR_E_NONFINITE_INPUT : WMR_OK)) posture_fail(0, st, "wmr_set_goal status");
      st = wmr_set_park(&dc, v + 13);
      if (st != (park_ok(v + 13) ? WMR_OK : WMR_E_BAD_PARAM)) posture_fail(0, st, "wmr_set_park status");
      st = wmr_set_period(&dc, v[13 + WMR_NPARK]);
      if (st != ((isfinite(v[13 + WMR_NPARK]) && v[13 + WMR_NPARK] >= 0) ? WMR_OK : WMR_E_BAD_PARAM))
        posture_fail(0, st, "wmr_set_period status");
    }
    if (!garbage && wmr_state_init(&dc, &ds) != (ctx_ok ? WMR_OK : WMR_E_BAD_CTX))
      posture_fail(0, -1, "wmr_state_init status");
  } else {
    float fv[10 + 3 + WMR_NPARK + 1];
    for (j = 0; j < 10 + 3 + WMR_NPARK + 1; ++j) fv[j] = (float)v[j];
    init_st = wmr_init_f(&fc, fv, fv + 5);
    if (init_st != (bad_pk ? WMR_E_BAD_PARAM : WMR_OK)) posture_fail(1, init_st, "wmr_init_f status");
    ctx_ok = init_st == WMR_OK;
    if (ctx_ok) {
      int goal_bad = !isfinite(fv[10]) || !isfinite(fv[11]) || !isfinite(fv[12]);
      double pk[WMR_NPARK];
      for (j = 0; j < WMR_NPARK; ++j) pk[j] = (double)fv[13 + j];
      st = wmr_set_goal_f(&fc, fv + 10);
      if (st != (goal_bad ? WMR_E_NONFINITE_INPUT : WMR_OK)) posture_fail(1, st, "wmr_set_goal_f status");
      st = wmr_set_park_f(&fc, fv + 13);
      if (st != (park_ok(pk) ? WMR_OK : WMR_E_BAD_PARAM)) posture_fail(1, st, "wmr_set_park_f status");
      st = wmr_set_period_f(&fc, fv[13 + WMR_NPARK]);
      if (st != ((isfinite(fv[13 + WMR_NPARK]) && fv[13 + WMR_NPARK] >= 0) ? WMR_OK : WMR_E_BAD_PARAM))
        posture_fail(1, st, "wmr_set_period_f status");
    }
    if (!garbage && wmr_state_init_f(&fc, &fs) != (ctx_ok ? WMR_OK : WMR_E_BAD_CTX))
      posture_fail(1, -1, "wmr_state_init_f status");
  }
  for (s = 0; s < 4; ++s) {
    const double *x = v + 10 + 3 + WMR_NPARK + 1 + s * WMR_NX;
    if (s == 1 && force && !garbage) {
      /* one field of the context (its reals p .. h) or of the state, after the first step */
      const unsigned which = pos < size ? data[pos] : 0;
      if (!flt) {
        if (which & 1) tamper(&dc, offsetof(wmr_ctx, p), offsetof(wmr_ctx, h) + sizeof dc.h
                              - offsetof(wmr_ctx, p), data, size, pos + 1);
        else tamper_state(&ds, DS_FIELDS, data, size, pos + 1);
      } else {
        if (which & 1) tamper(&fc, offsetof(wmr_ctx_f, p), offsetof(wmr_ctx_f, h) + sizeof fc.h
                              - offsetof(wmr_ctx_f, p), data, size, pos + 1);
        else tamper_state(&fs, FS_FIELDS, data, size, pos + 1);
      }
      tampered = 1;
    }
    double tau[2] = {7.0, 7.0}, diag[WMR_NDIAG_POSTURE];
    int nonfinite = 0, mode;
    for (j = 0; j < WMR_NX; ++j)
      if (!isfinite(x[j])) nonfinite = 1;
    for (j = 0; j < WMR_NDIAG_POSTURE; ++j) diag[j] = 9.0;
    if (!flt) {
      st = wmr_posture_step(&dc, &ds, x, tau, want_diag ? diag : NULL);
      mode = ds.mode;
    } else {
      float xf[WMR_NX], tf[2] = {7.0f, 7.0f}, df[WMR_NDIAG_POSTURE];
      for (j = 0; j < WMR_NX; ++j) xf[j] = (float)x[j];
      for (j = 0; j < WMR_NDIAG_POSTURE; ++j) df[j] = 9.0f;
      st = wmr_posture_step_f(&fc, &fs, xf, tf, want_diag ? df : NULL);
      tau[0] = (double)tf[0];
      tau[1] = (double)tf[1];
      for (j = 0; j < WMR_NDIAG_POSTURE; ++j) diag[j] = (double)df[j];
      mode = fs.mode;
    }
    if (st < 0 || st > 5) posture_fail(flt, st, "status outside 0..5");
    posture_count[flt][garbage][st]++;
    if (st == WMR_OK) {
      if (!isfinite(tau[0]) || !isfinite(tau[1])) posture_fail(flt, st, "status 0 with a non-finite torque");
      if (mode < WMR_MODE_LAW || mode > WMR_MODE_TURN) posture_fail(flt, st, "status 0 with a bad mode");
      if (want_diag && diag[WMR_DIAG_MODE] != (double)mode) posture_fail(flt, st, "diag mode != state mode");
    } else if (tau[0] != 0.0 || tau[1] != 0.0) {
      posture_fail(flt, st, "non-zero torque on an error status");
    }
    if (!ctx_ok || tampered) {
      if (st != WMR_E_BAD_CTX) posture_fail(flt, st, "refused context, or one changed after init, not reported as 5");
    } else if (!garbage && !tampered) {
      if (st == WMR_E_BAD_CTX || st == WMR_E_BAD_PARAM) posture_fail(flt, st, "valid context and state refused");
      if (nonfinite != (st == WMR_E_NONFINITE_INPUT)) posture_fail(flt, st, "non-finite x and status 1 disagree");
    }
  }
}

/* tracking mode and limits: [double, float][status] */
static unsigned long track_count[2][6];

static void track_fail(int flt, int st, const char *what)
{
  fprintf(stderr, "fuzz_wmr: wmr_track_step%s returned %d: %s\n", flt ? "_f" : "", st, what);
  abort();
}

/* the limit contract of one torque at the wheel speed om, in the build's precision */
static int within_limits(int flt, const double lim[3], double tau, double om)
{
  if (!flt) {
    double l = lim[0];
    if (lim[1] > 0) {
      double line = lim[1] * (1 - fabs(om) / lim[2]);
      if (!(line > 0)) line = 0;
      if (line < l) l = line;
    }
    return fabs(tau) <= l;
  } else {
    float l = (float)lim[0], t = (float)tau, w = (float)om;
    if ((float)lim[1] > 0) {
      float line = (float)lim[1] * (1 - fabsf(w) / (float)lim[2]);
      if (!(line > 0)) line = 0;
      if (line < l) l = line;
    }
    return fabsf(t) <= l;
  }
}

static void fuzz_track(const uint8_t *data, size_t size)
{
  const int flt = (data[0] >> 1) & 1, want_diag = (data[0] >> 2) & 1;
  const int posture = (data[0] >> 3) & 1, scaled = data[0] >> 7;
  double v[10 + 4 + 4 * (WMR_NX + WMR_NREF)];
  const int nv = (int)(sizeof v / sizeof v[0]);
  double lim[3] = {HUGE_VAL, 0, 0};
  wmr_ctx dc;
  wmr_ctx_f fc;
  wmr_state ds, ps;
  wmr_state_f fs, pfs;
  size_t pos = 1;
  int j, s, st, bad_pk = 0, ctx_ok, have_h;
  for (j = 0; j < nv; ++j) {
    v[j] = next_value(data, size, &pos, scaled, !flt);
    if (flt) v[j] = (double)(float)v[j];
  }
  for (j = 0; j < 10; ++j)
    if (!isfinite(v[j]) || (j != 4 && !(v[j] > 0))) bad_pk = 1;
  if (!bad_pk && !inertia_ok(v, flt)) bad_pk = 1;
  {
    const double tm = v[10], ts = v[11], of = v[12], h = v[13];
    const int tm_ok = !isnan(tm) && tm > 0;
    const int mo_ok = (ts == 0 && of == 0) || (isfinite(ts) && isfinite(of) && ts > 0 && of > 0);
    const int h_ok = isfinite(h) && h > 0;
    if (!flt) {
      st = wmr_init(&dc, v, v + 5);
      ctx_ok = st == WMR_OK;
      if (st != (bad_pk ? WMR_E_BAD_PARAM : WMR_OK)) track_fail(0, st, "wmr_init status");
      if (ctx_ok) {
        if (wmr_set_torque_limit(&dc, tm) != (tm_ok ? WMR_OK : WMR_E_BAD_PARAM)) track_fail(0, -1, "wmr_set_torque_limit status");
        if (wmr_set_motor(&dc, ts, of) != (mo_ok ? WMR_OK : WMR_E_BAD_PARAM)) track_fail(0, -1, "wmr_set_motor status");
        if (wmr_set_track_period(&dc, h) != (h_ok ? WMR_OK : WMR_E_BAD_PARAM)) track_fail(0, -1, "wmr_set_track_period status");
      }
      if (wmr_state_init(&dc, &ds) != (ctx_ok ? WMR_OK : WMR_E_BAD_CTX)) track_fail(0, -1, "wmr_state_init status");
      (void)wmr_state_init(&dc, &ps);
    } else {
      float fv[10];
      for (j = 0; j < 10; ++j) fv[j] = (float)v[j];
      st = wmr_init_f(&fc, fv, fv + 5);
      ctx_ok = st == WMR_OK;
      if (st != (bad_pk ? WMR_E_BAD_PARAM : WMR_OK)) track_fail(1, st, "wmr_init_f status");
      if (ctx_ok) {
        if (wmr_set_torque_limit_f(&fc, (float)tm) != (tm_ok ? WMR_OK : WMR_E_BAD_PARAM)) track_fail(1, -1, "wmr_set_torque_limit_f status");
        if (wmr_set_motor_f(&fc, (float)ts, (float)of) != (mo_ok ? WMR_OK : WMR_E_BAD_PARAM)) track_fail(1, -1, "wmr_set_motor_f status");
        if (wmr_set_track_period_f(&fc, (float)h) != (h_ok ? WMR_OK : WMR_E_BAD_PARAM)) track_fail(1, -1, "wmr_set_track_period_f status");
      }
      if (wmr_state_init_f(&fc, &fs) != (ctx_ok ? WMR_OK : WMR_E_BAD_CTX)) track_fail(1, -1, "wmr_state_init_f status");
      (void)wmr_state_init_f(&fc, &pfs);
    }
    if (ctx_ok && tm_ok) lim[0] = tm;
    if (ctx_ok && mo_ok) {
      lim[1] = ts;
      lim[2] = of;
    }
    have_h = ctx_ok && h_ok;
  }
  for (s = 0; s < 4; ++s) {
    const double *x = v + 14 + s * (WMR_NX + WMR_NREF), *ref = x + WMR_NX;
    double tau[2] = {7.0, 7.0}, ptau[2] = {7.0, 7.0}, diag[WMR_NDIAG_TRACK];
    int nonfinite = 0, pst = WMR_OK;
    for (j = 0; j < WMR_NX + WMR_NREF; ++j)
      if (!isfinite(x[j])) nonfinite = 1;
    if (!flt) {
      st = wmr_track_step(&dc, &ds, x, ref, tau, want_diag ? diag : NULL);
      if (posture) pst = wmr_posture_step(&dc, &ps, x, ptau, NULL);
    } else {
      float xf[WMR_NX], rf[WMR_NREF], tf[2] = {7.0f, 7.0f}, pf[2] = {7.0f, 7.0f}, df[WMR_NDIAG_TRACK];
      for (j = 0; j < WMR_NX; ++j) xf[j] = (float)x[j];
      for (j = 0; j < WMR_NREF; ++j) rf[j] = (float)ref[j];
      st = wmr_track_step_f(&fc, &fs, xf, rf, tf, want_diag ? df : NULL);
      if (posture) pst = wmr_posture_step_f(&fc, &pfs, xf, pf, NULL);
      tau[0] = (double)tf[0];
      tau[1] = (double)tf[1];
      ptau[0] = (double)pf[0];
      ptau[1] = (double)pf[1];
    }
    if (st < 0 || st > 5) track_fail(flt, st, "status outside 0..5");
    track_count[flt][st]++;
    if (!have_h) {
      if (st != WMR_E_BAD_CTX) track_fail(flt, st, "no context or no period not reported as 5");
    } else if (nonfinite != (st == WMR_E_NONFINITE_INPUT)) {
      track_fail(flt, st, "non-finite x/ref and status 1 disagree");
    }
    if (st == WMR_OK) {
      if (!isfinite(tau[0]) || !isfinite(tau[1])) track_fail(flt, st, "status 0 with a non-finite torque");
      for (j = 0; j < 2; ++j)
        if (!within_limits(flt, lim, tau[j], x[3 + j])) track_fail(flt, st, "torque beyond the limits");
    } else if (tau[0] != 0.0 || tau[1] != 0.0) {
      track_fail(flt, st, "non-zero torque on an error status");
    }
    if (posture && pst == WMR_OK)
      for (j = 0; j < 2; ++j)
        if (!within_limits(flt, lim, ptau[j], x[3 + j])) {
          fprintf(stderr, "fuzz_wmr: wmr_posture_step%s: torque beyond the limits\n", flt ? "_f" : "");
          abort();
        }
  }
}

/* robust variant: x, ref, p, k, g, cs, lim; [double, float][status] */
#define ROB_NIN 39
#define ROB_LIM 33 /* offset of lim: tau_max, h, chi1_max, chi2_max, b_lo, b_hi */
static unsigned long robust_count[2][5];

static void robust_fail(int flt, int st, const char *what)
{
  fprintf(stderr, "fuzz_wmr: wmr_ctrl_robust%s returned %d: %s\n", flt ? "_f" : "", st, what);
  abort();
}

static void fuzz_robust(const uint8_t *data, size_t size)
{
  const int flt = (data[0] >> 1) & 1, scaled = data[0] >> 7;
  double v[ROB_NIN], tau[2], diag[8], csn[4];
  const double *p = v + 15, *k = v + 20, *g = v + 25, *cs = v + 29, *lim = v + ROB_LIM;
  /* |tau| <= tau_max to rounding: relative tol, plus the smallest subnormal (the quotient
   * tau_max / max|tau| may be subnormal) */
  const double tol = flt ? 1e-5 : 1e-12, tiny = ldexp(1.0, flt ? -149 : -1074);
  size_t pos = 1;
  int j, st, nonfinite = 0, bad = 0, cs_finite = 1;
  for (j = 0; j < ROB_NIN; ++j) {
    v[j] = next_value(data, size, &pos, scaled, !flt);
    if (flt) v[j] = (double)(float)v[j];
  }
  for (j = 0; j < ROB_NIN; ++j) {
    const int inf_ok = j == ROB_LIM || j == ROB_LIM + 2 || j == ROB_LIM + 3;
    if (inf_ok ? isnan(v[j]) : !isfinite(v[j])) nonfinite = 1;
  }
  for (j = 0; j < 4; ++j)
    if (!(p[j] > 0)) bad = 1;
  if (!bad && !inertia_ok(p, flt)) bad = 1;
  for (j = 0; j < 5; ++j)
    if (!(k[j] > 0)) bad = 1;
  if (!(g[0] >= 0 && g[1] >= 0 && g[2] > 0 && g[3] >= 0 && cs[3] > 0)) bad = 1;
  for (j = 0; j < 6; ++j)
    if (!(lim[j] > 0)) bad = 1;
  if (!(lim[4] < lim[5])) bad = 1;
  for (j = 0; j < 4; ++j)
    if (!isfinite(cs[j])) cs_finite = 0;
  for (j = 0; j < 2; ++j) tau[j] = NAN;
  for (j = 0; j < 8; ++j) diag[j] = NAN;
  for (j = 0; j < 4; ++j) csn[j] = NAN;
  if (!flt) {
    st = wmr_ctrl_robust(v, v + 5, p, k, g, cs, lim, tau, diag, csn);
  } else {
    float fv[ROB_NIN], ft[2] = {NAN, NAN}, fd[8], fc[4];
    for (j = 0; j < ROB_NIN; ++j) fv[j] = (float)v[j];
    for (j = 0; j < 8; ++j) fd[j] = NAN;
    for (j = 0; j < 4; ++j) fc[j] = NAN;
    st = wmr_ctrl_robust_f(fv, fv + 5, fv + 15, fv + 20, fv + 25, fv + 29, fv + ROB_LIM, ft, fd,
                           fc);
    for (j = 0; j < 2; ++j) tau[j] = (double)ft[j];
    for (j = 0; j < 8; ++j) diag[j] = (double)fd[j];
    for (j = 0; j < 4; ++j) csn[j] = (double)fc[j];
  }
  if (st < 0 || st > 4) robust_fail(flt, st, "status outside 0..4");
  robust_count[flt][st]++;
  if (nonfinite != (st == WMR_E_NONFINITE_INPUT)) robust_fail(flt, st, "non-finite input and status 1 disagree");
  if (!nonfinite && bad != (st == WMR_E_BAD_PARAM)) robust_fail(flt, st, "invalid entry and status 4 disagree");
  if (st == WMR_OK) {
    for (j = 0; j < 2; ++j)
      if (!isfinite(tau[j]) || fabs(tau[j]) > lim[0] * (1 + tol) + tiny * fabs(tau[j]) / fmax(diag[7], tiny)) robust_fail(flt, st, "torque not finite or beyond tau_max");
    for (j = 0; j < 8; ++j)
      if (!isfinite(diag[j])) robust_fail(flt, st, "status 0 with a non-finite diag");
    if (!(diag[7] >= 0 && diag[7] <= 1)) robust_fail(flt, st, "sigma outside [0, 1]");
    for (j = 0; j < 4; ++j)
      if (!isfinite(csn[j])) robust_fail(flt, st, "status 0 with a non-finite state");
    if (fabs(csn[0]) > lim[2] || fabs(csn[1]) > lim[3]) robust_fail(flt, st, "integrator beyond its bound");
    if (!(csn[3] >= lim[4] && csn[3] <= lim[5])) robust_fail(flt, st, "b_hat outside [b_lo, b_hi]");
  } else {
    for (j = 0; j < 2; ++j)
      if (tau[j] != 0.0) robust_fail(flt, st, "non-zero torque on an error status");
    for (j = 1; j < 8; ++j)
      if (diag[j] != 0.0) robust_fail(flt, st, "non-zero diag on an error status");
    if ((st == WMR_E_NONFINITE_INPUT || st == WMR_E_BAD_PARAM) && diag[0] != 0.0)
      robust_fail(flt, st, "diag[D] not 0 although D was not computed");
    for (j = 0; j < 4; ++j)
      if (csn[j] != (cs_finite ? cs[j] : 0.0)) robust_fail(flt, st, "state changed by a refused call");
  }
}

#ifdef FUZZ_REPLAY_MAIN
int main(int argc, char **argv)
{
  static uint8_t buf[1 << 16];
  int a, i;
  for (a = 1; a < argc; ++a) {
    FILE *fh = fopen(argv[a], "rb");
    size_t n;
    if (!fh) {
      fprintf(stderr, "fuzz_wmr: cannot open %s\n", argv[a]);
      return 2;
    }
    n = fread(buf, 1, sizeof buf, fh);
    fclose(fh);
    (void)LLVMFuzzerTestOneInput(buf, n);
  }
  for (i = 0; i < 16; ++i)
    printf("status %s %lu %lu %lu %lu %lu\n", FNS[i].name, status_count[i][0],
           status_count[i][1], status_count[i][2], status_count[i][3], status_count[i][4]);
  for (i = 0; i < 2; ++i)
    printf("status wmr_ctrl_robust%s %lu %lu %lu %lu %lu\n", i ? "_f" : "", robust_count[i][0],
           robust_count[i][1], robust_count[i][2], robust_count[i][3], robust_count[i][4]);
  for (i = 0; i < 2; ++i)
    printf("trackstatus wmr_track_step%s %lu %lu %lu %lu %lu %lu\n", i ? "_f" : "",
           track_count[i][0], track_count[i][1], track_count[i][2], track_count[i][3],
           track_count[i][4], track_count[i][5]);
  for (i = 0; i < 2; ++i) {
    int g;
    for (g = 0; g < 2; ++g)
      printf("posturestatus wmr_posture_step%s%s %lu %lu %lu %lu %lu %lu\n", i ? "_f" : "",
             g ? "_garbage" : "", posture_count[i][g][0], posture_count[i][g][1],
             posture_count[i][g][2], posture_count[i][g][3], posture_count[i][g][4],
             posture_count[i][g][5]);
  }
  for (i = 0; i < 4; ++i) {
    int g;
    for (g = 0; g < 2; ++g)
      printf("stepstatus %s%s %lu %lu %lu %lu %lu %lu\n", STEP_NAMES[i], g ? "_garbage" : "",
             step_count[i][g][0], step_count[i][g][1], step_count[i][g][2],
             step_count[i][g][3], step_count[i][g][4], step_count[i][g][5]);
  }
  return 0;
}
#endif
