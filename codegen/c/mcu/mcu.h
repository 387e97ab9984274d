/* Helpers of the bare-metal MCU test (hand-written). */
#ifndef WMR_MCU_H
#define WMR_MCU_H
#include <stdint.h>
void mcu_puts(const char *s);
void mcu_put_uint(unsigned v);
void mcu_exit(int code);
uintptr_t mcu_stack_paint(void);
unsigned mcu_stack_used(uintptr_t caller_sp);
uintptr_t mcu_sp(void);
#endif
