/* Host side of the processor-in-the-loop runs (hand-written, no formulas): the plant step
 * of the closed-loop simulator (wmr_loop_rk4 of harness/c/wmr_loop.c, the same RK4
 * arithmetic) and the size of the controller glue, for harness/pil.py through ctypes. */
#include <stddef.h>

#include "pil_ctrl.h"
#include "wmr_loop.h"

void pil_rk4(double x[WMR_NX], const double tau[2], const double p[WMR_NP], double h);
size_t pil_ctrl_size(void);

void pil_rk4(double x[WMR_NX], const double tau[2], const double p[WMR_NP], double h)
{
  wmr_loop_rk4(x, tau, p, h);
}

size_t pil_ctrl_size(void)
{
  return sizeof(pil_ctrl);
}
