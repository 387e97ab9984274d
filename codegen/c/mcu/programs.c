/* Minimal float programs of the size table (hand-written, no formulas).  Each calls only
 * the entry points of one use, on inputs read from volatile memory (nothing folds away):
 *   -DWMR_PROGRAM_STEP     wmr_init_f + wmr_ctrl_exact_step_f
 *   -DWMR_PROGRAM_TRACK    the tracking mode under a torque limit
 *   -DWMR_PROGRAM_POSTURE  the posture mode under a torque limit (the planned approach)
 *   -DWMR_PROGRAM_MACROS   all three, and every real-valued macro of wmr.h in float
 *                          arithmetic (macros.h, listed from wmr.h by codegen/mcu.py): its
 *                          image shows whether float firmware pulls in a double helper.
 * Built with the flags of the toolchain file and linked with --gc-sections
 * (codegen/mcu.py); the start-up code is codegen/c/mcu/startup.c. */
#include "wmr.h"

volatile float wmr_prog_in[32];
volatile float wmr_prog_out[4];
volatile int wmr_prog_status;

static void load(float *v, int n, int off)
{
  int i;
  for (i = 0; i < n; ++i) {
    v[i] = wmr_prog_in[off + i];
  }
}

int main(void)
{
  wmr_ctx_f ctx;
  float p[WMR_NP], k[WMR_NK], x[WMR_NX], ref[WMR_NREF], tau[WMR_NTAU];
  int status, n;
  load(p, WMR_NP, 0);
  load(k, WMR_NK, 5);
  status = wmr_init_f(&ctx, p, k);
#if defined(WMR_PROGRAM_TRACK) || defined(WMR_PROGRAM_POSTURE) || defined(WMR_PROGRAM_MACROS)
  status |= wmr_set_torque_limit_f(&ctx, wmr_prog_in[10]);
  status |= wmr_set_track_period_f(&ctx, wmr_prog_in[11]);
#endif
#if defined(WMR_PROGRAM_POSTURE) || defined(WMR_PROGRAM_MACROS)
  {
    float goal[3];
    load(goal, 3, 12);
    status |= wmr_set_goal_f(&ctx, goal);
  }
#endif
#if defined(WMR_PROGRAM_TRACK) || defined(WMR_PROGRAM_POSTURE) || defined(WMR_PROGRAM_MACROS)
  wmr_state_f st;
  status |= wmr_state_init_f(&ctx, &st);
#endif
  for (n = 0; n < 1000; ++n) {
    load(x, WMR_NX, 15);
    load(ref, WMR_NREF, 20);
#if defined(WMR_PROGRAM_STEP) || defined(WMR_PROGRAM_MACROS)
    status |= wmr_ctrl_exact_step_f(&ctx, x, ref, tau, 0);
#endif
#if defined(WMR_PROGRAM_TRACK) || defined(WMR_PROGRAM_MACROS)
    status |= wmr_track_step_f(&ctx, &st, x, ref, tau, 0);
#endif
#if defined(WMR_PROGRAM_POSTURE) || defined(WMR_PROGRAM_MACROS)
    status |= wmr_posture_step_f(&ctx, &st, x, tau, 0);
#endif
    wmr_prog_out[0] = tau[0];
    wmr_prog_out[1] = tau[1];
  }
#if defined(WMR_PROGRAM_MACROS)
  {
    float acc = 0;
    const float u = wmr_prog_in[30];
#define WMR_USE(m) acc += (m) * u; if (u > (m)) acc -= u;
#include "macros.h"
#undef WMR_USE
    wmr_prog_out[2] = acc;
  }
#endif
  wmr_prog_status = status;
  return 0;
}
