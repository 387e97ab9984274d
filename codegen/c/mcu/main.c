/* MCU test program (hand-written, no formulas): evaluates the golden vectors of golden.c
 * (made on the host from the CasADi evaluation of the derived model) with the float build
 * and reports mismatches; exits non-zero through semihosting on any failure. */
#include "mcu.h"

int wmr_golden_run(void);

int main(void)
{
  int fails;
  mcu_puts("mcu: wmr float build on cortex-m4f\n");
  fails = wmr_golden_run();
  if (fails) {
    mcu_puts("mcu: FAIL ");
    mcu_put_uint((unsigned)fails);
    mcu_puts(" mismatches\n");
    return 1;
  }
  mcu_puts("mcu: PASS\n");
  return 0;
}
