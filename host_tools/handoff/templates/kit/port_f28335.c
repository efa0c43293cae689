/* port_f28335.c: part of the gpcemu handoff, the target kit's port to the TMS320F28335.
 * CPU-Timer 0 counts SYSCLKOUT (prescale 1, period 2^32 - 1, free-running), so a span
 * is in CPU cycles whatever the PLL: with the code and the step's data in zero-wait
 * SARAM (F28335_RAM.cmd) the count does not depend on the clock either. The watchdog is
 * switched off (a run of the constrained step's vectors takes seconds). The FPU rounds to
 * nearest only when RNDF32 = 1: TI's boot code (_c_int00) sets it; the kit sets it again
 * before anything runs, so a start-up of one's own cannot leave it truncating. The report
 * goes to the C I/O console when built with -DGPC_KIT_PRINTF (CCS's CIO: slow, and
 * outside the timed spans); without it the result is gpc_kit_result alone. */
#include <stdint.h>
#include "gpc_kit.h"
#include "gpc_kit_port.h"
#ifdef GPC_KIT_PRINTF
#include <stdio.h>
#endif

/* Peripheral frame 0 (SPRUFB0, SPRS439): CPU-Timer 0 and the watchdog control. */
#define CPUTIMER0_TIM  (*(volatile uint32_t *)0x0C00u)   /* counter, counts down */
#define CPUTIMER0_PRD  (*(volatile uint32_t *)0x0C02u)   /* period (reload value) */
#define CPUTIMER0_TCR  (*(volatile uint16_t *)0x0C04u)   /* control */
#define CPUTIMER0_TPR  (*(volatile uint16_t *)0x0C06u)   /* prescale, low */
#define CPUTIMER0_TPRH (*(volatile uint16_t *)0x0C07u)   /* prescale, high */
#define SYSCTRL_WDCR   (*(volatile uint16_t *)0x7029u)   /* watchdog control (EALLOW) */
#define TCR_TSS  0x0010u   /* timer stop */
#define TCR_TRB  0x0020u   /* reload from PRD */
#define TCR_FREE 0x0800u   /* keep counting at a debugger halt */
#define WDCR_DISABLE 0x0068u   /* WDDIS = 1, WDCHK = 101 */

#if defined(__TMS320C28XX__)
#define GPC_KIT_EALLOW() __asm(" EALLOW")
#define GPC_KIT_EDIS() __asm(" EDIS")
#else
#define GPC_KIT_EALLOW()
#define GPC_KIT_EDIS()
#endif

static uint32_t t0;

void gpc_kit_port_init(void)
{
    GPC_KIT_EALLOW();
    SYSCTRL_WDCR = WDCR_DISABLE;
    GPC_KIT_EDIS();
#if defined(__TMS320C28XX_FPU32__)
    __asm(" SETFLG RNDF32=1");   /* round to nearest (the reset state truncates) */
#endif
    CPUTIMER0_TCR = TCR_TSS;
    CPUTIMER0_PRD = UINT32_C(0xFFFFFFFF);
    CPUTIMER0_TPR = 0u;
    CPUTIMER0_TPRH = 0u;
    CPUTIMER0_TCR = (uint16_t)(TCR_TSS | TCR_TRB);
    CPUTIMER0_TCR = TCR_FREE;   /* running */
}

void gpc_kit_port_start(void)
{
    t0 = CPUTIMER0_TIM;
}

uint32_t gpc_kit_port_stop(void)
{
    return t0 - CPUTIMER0_TIM;   /* counts down; wraps after 2^32 cycles, 28 s at 150 MHz */
}

void gpc_kit_port_putc(char c)
{
#ifdef GPC_KIT_PRINTF
    (void)putchar(c);
#else
    (void)c;
#endif
}

void gpc_kit_port_end(uint32_t passed)
{
    (void)passed;   /* gpc_kit_result.passed says it */
#if defined(__TMS320C28XX__)
    __asm(" ESTOP0");   /* a debugger stops here; without one, a no-op */
#endif
    for (;;) {
    }
}
