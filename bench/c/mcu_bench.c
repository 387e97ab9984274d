/*
 * Instruction count of the controller on the emulated Cortex-M4F (hand-written, no formulas).
 *
 * Runs on qemu-system-arm -machine mps2-an386 -icount shift=0 (one guest instruction = one
 * ns of virtual time), linked with the start-up code of codegen/c/mcu/ (semihosting output).
 * SysTick counts the processor clock; the number of instructions per SysTick tick is
 * calibrated on a block of CAL_NOPS nops, then every controller build is called NCALLS
 * times over the valid input rows of bench_inputs.c (made by bench/mcubench.py) and the
 * ticks of the whole loop are reported:
 *   "cal <nops> <ticks>" and "fn <name> <calls> <ticks> <stack bytes>".
 */
#include <math.h>
#include <stdint.h>

#include "mcu.h"
#include "wmr.h"
#include "ref_sympy.h"

void hand_ctrl_paper_f(const float x[5], const float ref[10], const float p[5],
                       const float k[5], float tau[2]);

#define NROWS 8
#define NCALLS 64
#define CAL_NOPS 40000

extern const float bench_in_f[NROWS][25];
extern const double bench_in_d[NROWS][25];

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)

volatile float sink_f;
volatile double sink_d;

static uint32_t now(void) { return SYST_CVR; }
static uint32_t elapsed(uint32_t t0, uint32_t t1) { return (t0 - t1) & 0xFFFFFFu; }

static void report(const char *tag, const char *name, unsigned calls, unsigned ticks,
                   unsigned stack)
{
  mcu_puts(tag);
  mcu_puts(" ");
  mcu_puts(name);
  mcu_puts(" ");
  mcu_put_uint(calls);
  mcu_puts(" ");
  mcu_put_uint(ticks);
  mcu_puts(" ");
  mcu_put_uint(stack);
  mcu_puts("\n");
}

typedef int (*ctrl_f)(const float *, const float *, const float *, const float *, float *, float *);
typedef int (*ctrl_d)(const double *, const double *, const double *, const double *, double *,
                      double *);

static void bench_f(const char *name, ctrl_f fn, unsigned ncalls)
{
  float tau[2], diag[7];
  unsigned i, stack;
  uint32_t t0, t1;
  uintptr_t sp = mcu_sp();
  (void)mcu_stack_paint();
  (void)fn(bench_in_f[0], bench_in_f[0] + 5, bench_in_f[0] + 15, bench_in_f[0] + 20, tau, diag);
  stack = mcu_stack_used(sp);
  t0 = now();
  for (i = 0; i < ncalls; ++i) {
    const float *r = bench_in_f[i % NROWS];
    (void)fn(r, r + 5, r + 15, r + 20, tau, diag);
    sink_f = tau[0];
  }
  t1 = now();
  report("fn", name, ncalls, elapsed(t0, t1), stack);
}

static void bench_d(const char *name, ctrl_d fn, unsigned ncalls)
{
  double tau[2], diag[7];
  unsigned i, stack;
  uint32_t t0, t1;
  uintptr_t sp = mcu_sp();
  (void)mcu_stack_paint();
  (void)fn(bench_in_d[0], bench_in_d[0] + 5, bench_in_d[0] + 15, bench_in_d[0] + 20, tau, diag);
  stack = mcu_stack_used(sp);
  t0 = now();
  for (i = 0; i < ncalls; ++i) {
    const double *r = bench_in_d[i % NROWS];
    (void)fn(r, r + 5, r + 15, r + 20, tau, diag);
    sink_d = tau[0];
  }
  t1 = now();
  report("fn", name, ncalls, elapsed(t0, t1), stack);
}

static int empty_f(const float *x, const float *r, const float *p, const float *k, float *tau,
                   float *diag)
{
  (void)r; (void)p; (void)k; (void)diag;
  tau[0] = x[0];
  return 0;
}

/* the references have no status; thin wrappers give them the entry-point signature */
static int sym_paper_f(const float *x, const float *r, const float *p, const float *k,
                       float *tau, float *diag)
{
  ref_sympy_ctrl_paper_f(x, r, p, k, tau, diag);
  return 0;
}

static int sym_exact_f(const float *x, const float *r, const float *p, const float *k,
                       float *tau, float *diag)
{
  ref_sympy_ctrl_exact_f(x, r, p, k, tau, diag);
  return 0;
}

static int hand_paper_f(const float *x, const float *r, const float *p, const float *k,
                        float *tau, float *diag)
{
  (void)diag;
  hand_ctrl_paper_f(x, r, p, k, tau);
  return 0;
}

/* newlib's float sine and cosine alone (the step calls each twice), for the cycle model */
static int libm_sinf(const float *x, const float *r, const float *p, const float *k,
                     float *tau, float *diag)
{
  (void)p; (void)k; (void)diag;
  tau[0] = sinf(x[2] + r[6]);
  return 0;
}

static int libm_cosf(const float *x, const float *r, const float *p, const float *k,
                     float *tau, float *diag)
{
  (void)p; (void)k; (void)diag;
  tau[0] = cosf(x[2] + r[6]);
  return 0;
}

/* newlib's float ceiling (the steps' choice of the heading reference's representation) */
static int libm_ceilf(const float *x, const float *r, const float *p, const float *k,
                      float *tau, float *diag)
{
  (void)p; (void)k; (void)diag;
  tau[0] = ceilf(x[2] - r[6]);
  return 0;
}

/* the step functions on contexts initialised once per input row (wmr_init_f) */
static wmr_ctx_f ctx_f[NROWS];

static const wmr_ctx_f *row_ctx(const float *x)
{
  return &ctx_f[(unsigned)(x - bench_in_f[0]) / 25u];
}

static int exact_step_f(const float *x, const float *r, const float *p, const float *k,
                        float *tau, float *diag)
{
  (void)p; (void)k; (void)diag;
  return wmr_ctrl_exact_step_f(row_ctx(x), x, r, tau, 0);
}

static int exact_step_diag_f(const float *x, const float *r, const float *p, const float *k,
                             float *tau, float *diag)
{
  (void)p; (void)k;
  return wmr_ctrl_exact_step_f(row_ctx(x), x, r, tau, diag);
}

static int paper_step_f(const float *x, const float *r, const float *p, const float *k,
                        float *tau, float *diag)
{
  (void)p; (void)k; (void)diag;
  return wmr_ctrl_paper_step_f(row_ctx(x), x, r, tau, 0);
}

/* the tracking mode: one context per row with a torque limit, a motor line and its period,
 * one state carried through the calls (the filter, integrators and observer advance) */
static wmr_ctx_f trk_ctx[NROWS];
static wmr_state_f trk_st;

static int track_step_f(const float *x, const float *r, const float *p, const float *k,
                        float *tau, float *diag)
{
  (void)p; (void)k; (void)diag;
  return wmr_track_step_f(&trk_ctx[(unsigned)(x - bench_in_f[0]) / 25u], &trk_st, x, r, tau, 0);
}

int main(void)
{
  uint32_t t0, t1;
  unsigned row;
  SYST_RVR = 0xFFFFFFu;
  SYST_CVR = 0u;
  SYST_CSR = 5u; /* enable, processor clock, no interrupt */
  t0 = now();
  __asm__ volatile(".rept 40000\n\tnop\n\t.endr" ::: "memory");
  t1 = now();
  mcu_puts("cal ");
  mcu_put_uint(CAL_NOPS);
  mcu_puts(" ");
  mcu_put_uint(elapsed(t0, t1));
  mcu_puts("\n");
  for (row = 0; row < NROWS; ++row) {
    if (wmr_init_f(&ctx_f[row], bench_in_f[row] + 15, bench_in_f[row] + 20) != WMR_OK) {
      mcu_puts("mcu_bench: wmr_init_f failed\n");
      return 1;
    }
    if (wmr_init_f(&trk_ctx[row], bench_in_f[row] + 15, bench_in_f[row] + 20) != WMR_OK
        || wmr_set_torque_limit_f(&trk_ctx[row], 0.5f) != WMR_OK
        || wmr_set_motor_f(&trk_ctx[row], 1.4f, 20.0f) != WMR_OK
        || wmr_set_track_period_f(&trk_ctx[row], 1e-3f) != WMR_OK) {
      mcu_puts("mcu_bench: tracking context failed\n");
      return 1;
    }
  }
  if (wmr_state_init_f(&trk_ctx[0], &trk_st) != WMR_OK) {
    mcu_puts("mcu_bench: wmr_state_init_f failed\n");
    return 1;
  }
  bench_f("empty_loop", empty_f, NCALLS);
  bench_f("ctrl_exact_step_f", exact_step_f, NCALLS);
  bench_f("ctrl_exact_step_diag_f", exact_step_diag_f, NCALLS);
  bench_f("ctrl_paper_step_f", paper_step_f, NCALLS);
  bench_f("track_step_f", track_step_f, NCALLS);
  bench_f("libm_sinf", libm_sinf, NCALLS);
  bench_f("libm_cosf", libm_cosf, NCALLS);
  bench_f("libm_ceilf", libm_ceilf, NCALLS);
  bench_f("ctrl_paper_f", wmr_ctrl_paper_f, NCALLS);
  bench_f("ctrl_exact_f", wmr_ctrl_exact_f, NCALLS);
  bench_f("sym_ctrl_paper_f", sym_paper_f, NCALLS);
  bench_f("sym_ctrl_exact_f", sym_exact_f, NCALLS);
  bench_f("hand_ctrl_paper_f", hand_paper_f, NCALLS);
  bench_d("ctrl_paper", wmr_ctrl_paper, NCALLS);
  bench_d("ctrl_exact", wmr_ctrl_exact, NCALLS);
  mcu_puts("mcu_bench: done\n");
  return 0;
}
