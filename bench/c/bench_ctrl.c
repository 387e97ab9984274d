/*
 * Benchmark driver of the controller implementations (hand-written, no formulas).
 *
 *   bench_ctrl INPUTS IMPL NCALLS REPS
 *
 * INPUTS: binary file of NSET rows of 25 doubles (x[5], ref[10], p[5], k[5]), valid points
 * made by bench/ctrlbench.py from codegen.sampling.  IMPL: gen_paper, gen_exact,
 * gen_paper_f, gen_exact_f (the generated entry points, with their checks), sym_paper,
 * sym_exact, sym_paper_f, sym_exact_f (reference (a), SymPy cse + C99 printer), hand_paper,
 * hand_paper_f (reference (b), the hand-written (57)/(58)), gen_paper_step, gen_exact_step,
 * gen_paper_step_f, gen_exact_step_f (the step functions on a context initialised once per
 * input row, diag NULL), gen_exact_step_diag (the same with diagnostics), direct_paper,
 * direct_exact (reference (c), the direct CasADi construction of bench/direct.py, CasADi's
 * own generated entry point), or none (the loop alone).
 * Each repetition makes NCALLS calls cycling over the input rows (so the compiler cannot
 * hoist the call) and adds tau[0] + tau[1] to a volatile sink (so it cannot drop it); it
 * prints one line "ns_per_call <value>" per repetition (CLOCK_MONOTONIC).  With NCALLS = 0
 * it does nothing but load the inputs (the baseline of the callgrind instruction count).
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "wmr.h"
#include "ref_sympy.h"
#include "ref_direct.h"

void hand_ctrl_paper(const double x[5], const double ref[10], const double p[5],
                     const double k[5], double tau[2]);
void hand_ctrl_paper_f(const float x[5], const float ref[10], const float p[5],
                       const float k[5], float tau[2]);

#define NSET 64
#define ROW 25

static double din[NSET][ROW];
static float fin[NSET][ROW];
static wmr_ctx dctx[NSET];
static wmr_ctx_f fctx[NSET];
volatile double sink;

#define LOOP_D(NAME, CALL)                                                \
  static __attribute__((noinline)) void NAME(long n)                      \
  {                                                                       \
    double tau[2], diag[7];                                               \
    long i;                                                               \
    (void)diag;                                                           \
    for (i = 0; i < n; ++i) {                                             \
      const double *r = din[i & (NSET - 1)];                              \
      CALL;                                                               \
      sink += tau[0] + tau[1];                                            \
    }                                                                     \
  }
#define LOOP_F(NAME, CALL)                                                \
  static __attribute__((noinline)) void NAME(long n)                      \
  {                                                                       \
    float tau[2], diag[7];                                                \
    long i;                                                               \
    (void)diag;                                                           \
    for (i = 0; i < n; ++i) {                                             \
      const float *r = fin[i & (NSET - 1)];                               \
      CALL;                                                               \
      sink += (double)(tau[0] + tau[1]);                                  \
    }                                                                     \
  }

LOOP_D(loop_gen_paper, (void)wmr_ctrl_paper(r, r + 5, r + 15, r + 20, tau, diag))
LOOP_D(loop_gen_exact, (void)wmr_ctrl_exact(r, r + 5, r + 15, r + 20, tau, diag))
LOOP_F(loop_gen_paper_f, (void)wmr_ctrl_paper_f(r, r + 5, r + 15, r + 20, tau, diag))
LOOP_F(loop_gen_exact_f, (void)wmr_ctrl_exact_f(r, r + 5, r + 15, r + 20, tau, diag))
LOOP_D(loop_sym_paper, ref_sympy_ctrl_paper(r, r + 5, r + 15, r + 20, tau, diag))
LOOP_D(loop_sym_exact, ref_sympy_ctrl_exact(r, r + 5, r + 15, r + 20, tau, diag))
LOOP_F(loop_sym_paper_f, ref_sympy_ctrl_paper_f(r, r + 5, r + 15, r + 20, tau, diag))
LOOP_F(loop_sym_exact_f, ref_sympy_ctrl_exact_f(r, r + 5, r + 15, r + 20, tau, diag))
LOOP_D(loop_hand_paper, hand_ctrl_paper(r, r + 5, r + 15, r + 20, tau))
LOOP_F(loop_hand_paper_f, hand_ctrl_paper_f(r, r + 5, r + 15, r + 20, tau))
LOOP_D(loop_none, (tau[0] = r[0], tau[1] = r[1]))

#define STEP_D(NAME, FN, DIAG)                                            \
  static __attribute__((noinline)) void NAME(long n)                      \
  {                                                                       \
    double tau[2], diag[7];                                               \
    long i;                                                               \
    (void)diag;                                                           \
    for (i = 0; i < n; ++i) {                                             \
      const double *r = din[i & (NSET - 1)];                              \
      (void)FN(&dctx[i & (NSET - 1)], r, r + 5, tau, DIAG);               \
      sink += tau[0] + tau[1];                                            \
    }                                                                     \
  }
#define STEP_F(NAME, FN)                                                  \
  static __attribute__((noinline)) void NAME(long n)                      \
  {                                                                       \
    float tau[2];                                                         \
    long i;                                                               \
    for (i = 0; i < n; ++i) {                                             \
      const float *r = fin[i & (NSET - 1)];                               \
      (void)FN(&fctx[i & (NSET - 1)], r, r + 5, tau, 0);                  \
      sink += (double)(tau[0] + tau[1]);                                  \
    }                                                                     \
  }
STEP_D(loop_gen_paper_step, wmr_ctrl_paper_step, 0)
STEP_D(loop_gen_exact_step, wmr_ctrl_exact_step, 0)
STEP_D(loop_gen_exact_step_diag, wmr_ctrl_exact_step, diag)
STEP_F(loop_gen_paper_step_f, wmr_ctrl_paper_step_f)
STEP_F(loop_gen_exact_step_f, wmr_ctrl_exact_step_f)

/* the tracking mode on contexts with a torque limit, a motor line and the period; one state
 * carried through the calls (its filter, integrators and observer advance) */
static wmr_ctx tctx[NSET];
static wmr_state tst;
static __attribute__((noinline)) void loop_gen_track_step(long n)
{
  double tau[2];
  long i;
  for (i = 0; i < n; ++i) {
    const double *r = din[i & (NSET - 1)];
    (void)wmr_track_step(&tctx[i & (NSET - 1)], &tst, r, r + 5, tau, 0);
    sink += tau[0] + tau[1];
  }
}

#define DIRECT(FN)                                                         \
  do {                                                                     \
    const double *arg[4];                                                  \
    double *res[2];                                                        \
    casadi_int iw[1];                                                      \
    double w[1];                                                           \
    arg[0] = r; arg[1] = r + 5; arg[2] = r + 15; arg[3] = r + 20;          \
    res[0] = tau; res[1] = diag;                                           \
    (void)FN(arg, res, iw, w, 0);                                          \
  } while (0)
LOOP_D(loop_direct_paper, DIRECT(ref_direct_paper))
LOOP_D(loop_direct_exact, DIRECT(ref_direct_exact))

#ifdef BENCH_KERNELS
/* the kernels of the step alone: the sines and cosines of the carry (codegen/c/sincos.c.in),
 * the guard (D, N) and the law; they read theta_r from a port of its own after the other
 * four and the carry (ctrl.c.in) */
int wmr_ctrl_paper_kernel(const double **arg, double **res, int *iw, double *w, int mem);
int wmr_ctrl_exact_kernel(const double **arg, double **res, int *iw, double *w, int mem);
int wmr_ctrl_paper_kernel_den(const double **arg, double **res, int *iw, double *w, int mem);
int wmr_ctrl_exact_kernel_den(const double **arg, double **res, int *iw, double *w, int mem);
void wmr_ctrl_paper_sincos(const double x[2], double sc[4]);
void wmr_ctrl_exact_sincos(const double x[2], double sc[4]);
#define KERN(K, V)                                                         \
  do {                                                                     \
    const double *arg[6];                                                  \
    double *res[2];                                                        \
    double dn[2], cs[4], ang[2];                                           \
    int iw[1] = {0};                                                       \
    double w[1] = {0};                                                     \
    ang[0] = r[WMR_X_THETA]; ang[1] = r[5 + WMR_REF_THETA];                \
    wmr_ctrl_##V##_sincos(ang, cs);                                        \
    arg[0] = r; arg[1] = r + 5; arg[2] = r + 15; arg[3] = r + 20;          \
    arg[4] = cs; arg[5] = r + 5 + WMR_REF_THETA;                           \
    res[0] = dn; res[1] = 0;                                               \
    (void)K##_den(arg, res, iw, w, 0);                                     \
    res[0] = tau; res[1] = 0;                                              \
    (void)K(arg, res, iw, w, 0);                                           \
  } while (0)
LOOP_D(loop_kern_paper, KERN(wmr_ctrl_paper_kernel, paper))
LOOP_D(loop_kern_exact, KERN(wmr_ctrl_exact_kernel, exact))
#endif

static const struct { const char *name; void (*fn)(long); } IMPLS[] = {
  {"gen_paper", loop_gen_paper}, {"gen_exact", loop_gen_exact},
  {"gen_paper_f", loop_gen_paper_f}, {"gen_exact_f", loop_gen_exact_f},
  {"sym_paper", loop_sym_paper}, {"sym_exact", loop_sym_exact},
  {"sym_paper_f", loop_sym_paper_f}, {"sym_exact_f", loop_sym_exact_f},
  {"hand_paper", loop_hand_paper}, {"hand_paper_f", loop_hand_paper_f},
  {"none", loop_none},
  {"gen_paper_step", loop_gen_paper_step}, {"gen_exact_step", loop_gen_exact_step},
  {"gen_exact_step_diag", loop_gen_exact_step_diag},
  {"gen_paper_step_f", loop_gen_paper_step_f}, {"gen_exact_step_f", loop_gen_exact_step_f},
  {"gen_track_step", loop_gen_track_step},
  {"direct_paper", loop_direct_paper}, {"direct_exact", loop_direct_exact},
#ifdef BENCH_KERNELS
  {"kern_paper", loop_kern_paper}, {"kern_exact", loop_kern_exact},
#endif
};

int main(int argc, char **argv)
{
  FILE *fh;
  long n, reps, rep;
  size_t i, j;
  void (*fn)(long) = NULL;
  if (argc != 5) {
    fprintf(stderr, "usage: bench_ctrl INPUTS IMPL NCALLS REPS\n");
    return 2;
  }
  for (i = 0; i < sizeof IMPLS / sizeof IMPLS[0]; ++i)
    if (!strcmp(argv[2], IMPLS[i].name)) fn = IMPLS[i].fn;
  n = atol(argv[3]);
  reps = atol(argv[4]);
  if (!fn || n < 0 || reps < 1) {
    fprintf(stderr, "bench_ctrl: bad implementation or counts\n");
    return 2;
  }
  fh = fopen(argv[1], "rb");
  if (!fh || fread(din, sizeof din, 1, fh) != 1) {
    fprintf(stderr, "bench_ctrl: cannot read %s\n", argv[1]);
    return 2;
  }
  fclose(fh);
  for (i = 0; i < NSET; ++i)
    for (j = 0; j < ROW; ++j) fin[i][j] = (float)din[i][j];
  for (i = 0; i < NSET; ++i) {
    if (wmr_init(&tctx[i], din[i] + 15, din[i] + 20) != WMR_OK
        || wmr_set_torque_limit(&tctx[i], 0.5) != WMR_OK
        || wmr_set_motor(&tctx[i], 1.4, 20.0) != WMR_OK
        || wmr_set_track_period(&tctx[i], 1e-3) != WMR_OK
        || wmr_state_init(&tctx[i], &tst) != WMR_OK) {
      fprintf(stderr, "bench_ctrl: tracking context failed on row %lu\n", (unsigned long)i);
      return 2;
    }
    if (wmr_init(&dctx[i], din[i] + 15, din[i] + 20) != WMR_OK ||
        wmr_init_f(&fctx[i], fin[i] + 15, fin[i] + 20) != WMR_OK) {
      fprintf(stderr, "bench_ctrl: wmr_init failed on row %lu\n", (unsigned long)i);
      return 2;
    }
  }
  if (n == 0) return 0;
  fn(n < 1000 ? n : 1000); /* warm-up */
  for (rep = 0; rep < reps; ++rep) {
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    fn(n);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("ns_per_call %.6f\n",
           ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec)) / (double)n);
  }
  return 0;
}
