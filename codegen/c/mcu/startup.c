/* Bare-metal start-up for the MCU test on QEMU mps2-an386 (hand-written, no formulas):
 * vector table, .data/.bss set-up, FPU enable, semihosting output and exit, stack painting
 * for the measured stack high-water mark. */
#include <stdint.h>

#include "mcu.h"

extern uint32_t __data_load, __data_start, __data_end, __bss_start, __bss_end;
extern uint32_t __stack_limit, __stack_top;
int main(void);
void wmr_reset(void);
void wmr_fault(void);

#define STACK_PATTERN 0xC5A5C5A5u

__attribute__((section(".vectors"), used))
static void (*const vectors[16])(void) = {
  (void (*)(void))(&__stack_top), wmr_reset, wmr_fault, wmr_fault, wmr_fault, wmr_fault,
  wmr_fault, 0, 0, 0, 0, wmr_fault, wmr_fault, 0, wmr_fault, wmr_fault,
};

static int semihost(int op, const void *arg)
{
  register int r0 __asm__("r0") = op;
  register const void *r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void mcu_puts(const char *s) { (void)semihost(0x04, s); } /* SYS_WRITE0 */

void mcu_put_uint(unsigned v)
{
  char buf[12];
  int i = 11;
  buf[i] = 0;
  do {
    buf[--i] = (char)('0' + v % 10u);
    v /= 10u;
  } while (v && i > 0);
  mcu_puts(&buf[i]);
}

void mcu_exit(int code)
{
  /* SYS_EXIT: ADP_Stopped_ApplicationExit (QEMU exit status 0) or RunTimeErrorUnknown (1) */
  (void)semihost(0x18, (const void *)(uintptr_t)(code == 0 ? 0x20026u : 0x20023u));
  for (;;) {
  }
}

static uintptr_t current_sp(void)
{
  uintptr_t sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  return sp;
}

__attribute__((noinline)) uintptr_t mcu_stack_paint(void)
{
  uint32_t *p = &__stack_limit;
  uint32_t *top = (uint32_t *)(current_sp() - 16u);
  while (p < top) {
    *p++ = STACK_PATTERN;
  }
  return (uintptr_t)top + 16u;
}

unsigned mcu_stack_used(uintptr_t caller_sp)
{
  const uint32_t *p = &__stack_limit;
  while (*p == STACK_PATTERN) {
    ++p;
  }
  return (unsigned)(caller_sp - (uintptr_t)p);
}

uintptr_t mcu_sp(void) { return current_sp(); }

void wmr_fault(void)
{
  mcu_puts("mcu: FAULT\n");
  mcu_exit(1);
}

void wmr_reset(void)
{
  uint32_t *src = &__data_load, *dst = &__data_start;
  volatile uint32_t *cpacr = (volatile uint32_t *)0xE000ED88u;
  while (dst < &__data_end) {
    *dst++ = *src++;
  }
  for (dst = &__bss_start; dst < &__bss_end; ++dst) {
    *dst = 0;
  }
  *cpacr |= 0xFu << 20; /* CP10, CP11 full access: enable the FPv4-SP unit */
  __asm__ volatile("dsb\n\tisb" ::: "memory");
  mcu_exit(main());
}
