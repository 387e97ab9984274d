/* Processor-in-the-loop controller glue (hand-written, no formulas): one float context and
 * posture state, and the two per-period calls of the PIL runs.  Compiled into the
 * Cortex-M4F firmware (harness/c/pil_fw.c) and into the host library of the host-float
 * run, so both execute the very same code path of the generated float library. */
#ifndef WMR_PIL_CTRL_H
#define WMR_PIL_CTRL_H

#include "wmr.h"

typedef struct {
  wmr_ctx_f ctx;
  wmr_state_f st;
} pil_ctrl;

/* wmr_init_f + wmr_state_init_f; returns the first non-zero status */
int pil_ctrl_init(pil_ctrl *c, const float p[WMR_NP], const float k[WMR_NK]);
/* tracking: wmr_ctrl_exact_step_f(ctx, x, ref, tau, NULL) */
int pil_ctrl_track(const pil_ctrl *c, const float x[WMR_NX], const float ref[WMR_NREF],
                   float tau[WMR_NTAU]);
/* posture: wmr_posture_step_f(ctx, st, x, tau, NULL) (goal and terminal mode: defaults) */
int pil_ctrl_posture(pil_ctrl *c, const float x[WMR_NX], float tau[WMR_NTAU]);

#endif
