/* Processor-in-the-loop controller glue, see pil_ctrl.h (hand-written, no formulas). */
#include "pil_ctrl.h"

int pil_ctrl_init(pil_ctrl *c, const float p[WMR_NP], const float k[WMR_NK])
{
  int st = wmr_init_f(&c->ctx, p, k);
  if (st != WMR_OK) {
    return st;
  }
  return wmr_state_init_f(&c->ctx, &c->st);
}

int pil_ctrl_track(const pil_ctrl *c, const float x[WMR_NX], const float ref[WMR_NREF],
                   float tau[WMR_NTAU])
{
  return wmr_ctrl_exact_step_f(&c->ctx, x, ref, tau, 0);
}

int pil_ctrl_posture(pil_ctrl *c, const float x[WMR_NX], float tau[WMR_NTAU])
{
  return wmr_posture_step_f(&c->ctx, &c->st, x, tau, 0);
}
