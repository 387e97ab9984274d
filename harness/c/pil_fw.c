/* Processor-in-the-loop firmware for QEMU mps2-an386 (Cortex-M4F), hand-written, no
 * formulas.  Serves the float controller over UART0 (CMSDK APB UART, polled), one request
 * per control period, little-endian binary frames:
 *   'I' p[5] k[5]        -> int32 status                    (pil_ctrl_init)
 *   'T' x[5] ref[10]     -> int32 status, float tau[2]      (pil_ctrl_track)
 *   'P' x[5]             -> int32 status, float tau[2]      (pil_ctrl_posture)
 *   'C'                  -> uint32 SysTick ticks of the last controller call, the number
 *                           of calls, their sum and their largest (four uint32)
 *   'K'                  -> uint32 ticks of a calibration block of PIL_CAL_NOPS nops
 *   'Q'                  -> exit (semihosting, status 0)
 * floats are IEEE 754 binary32.  The host (harness/pil.py) integrates the plant. */
#include <stdint.h>
#include <string.h>

#include "mcu.h"
#include "pil_ctrl.h"

#define UART0_BASE 0x40004000u
#define UART_DATA (*(volatile uint32_t *)(UART0_BASE + 0x00u))
#define UART_STATE (*(volatile uint32_t *)(UART0_BASE + 0x04u))
#define UART_CTRL (*(volatile uint32_t *)(UART0_BASE + 0x08u))
#define UART_BAUDDIV (*(volatile uint32_t *)(UART0_BASE + 0x10u))
#define STATE_TX_FULL 0x1u
#define STATE_RX_FULL 0x2u

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)

#define PIL_CAL_NOPS 20000

static uint8_t get_byte(void)
{
  while (!(UART_STATE & STATE_RX_FULL)) {
  }
  return (uint8_t)UART_DATA;
}

static void put_byte(uint8_t b)
{
  while (UART_STATE & STATE_TX_FULL) {
  }
  UART_DATA = b;
}

static void get_floats(float *v, unsigned n)
{
  uint8_t buf[4 * WMR_NREF];
  unsigned i;
  for (i = 0; i < 4u * n; ++i) {
    buf[i] = get_byte();
  }
  memcpy(v, buf, 4u * n);
}

static void put_word(const void *w)
{
  const uint8_t *b = (const uint8_t *)w;
  unsigned i;
  for (i = 0; i < 4u; ++i) {
    put_byte(b[i]);
  }
}

static void reply(int32_t st, const float tau[WMR_NTAU])
{
  put_word(&st);
  put_word(&tau[0]);
  put_word(&tau[1]);
}

int main(void)
{
  pil_ctrl c;
  float p[WMR_NP], k[WMR_NK], x[WMR_NX], ref[WMR_NREF], tau[WMR_NTAU];
  uint32_t ticks = 0, calls = 0, sum = 0, most = 0;
  memset(&c, 0, sizeof c);
  UART_BAUDDIV = 16u;
  UART_CTRL = 0x3u; /* TX and RX enabled */
  SYST_RVR = 0xFFFFFFu;
  SYST_CVR = 0u;
  SYST_CSR = 5u; /* processor clock, no interrupt */
  for (;;) {
    uint8_t op = get_byte();
    int32_t st;
    uint32_t t0;
    switch (op) {
    case 'I':
      get_floats(p, WMR_NP);
      get_floats(k, WMR_NK);
      st = pil_ctrl_init(&c, p, k);
      put_word(&st);
      break;
    case 'T':
      get_floats(x, WMR_NX);
      get_floats(ref, WMR_NREF);
      SYST_CVR = 0u; /* restart the count: the phase no longer depends on the UART waits */
      t0 = SYST_CVR;
      st = pil_ctrl_track(&c, x, ref, tau);
      ticks = (t0 - SYST_CVR) & 0xFFFFFFu;
      reply(st, tau);
      ++calls;
      sum += ticks;
      most = ticks > most ? ticks : most;
      break;
    case 'P':
      get_floats(x, WMR_NX);
      SYST_CVR = 0u; /* restart the count: the phase no longer depends on the UART waits */
      t0 = SYST_CVR;
      st = pil_ctrl_posture(&c, x, tau);
      ticks = (t0 - SYST_CVR) & 0xFFFFFFu;
      reply(st, tau);
      ++calls;
      sum += ticks;
      most = ticks > most ? ticks : most;
      break;
    case 'C':
      put_word(&ticks);
      put_word(&calls);
      put_word(&sum);
      put_word(&most);
      break;
    case 'K':
      SYST_CVR = 0u; /* restart the count: the phase no longer depends on the UART waits */
      t0 = SYST_CVR;
      __asm__ volatile(".rept 20000\n\tnop\n\t.endr" ::: "memory");
      t0 = (t0 - SYST_CVR) & 0xFFFFFFu;
      put_word(&t0);
      break;
    case 'Q':
      mcu_exit(0);
      break;
    default:
      mcu_exit(1);
      break;
    }
  }
}
