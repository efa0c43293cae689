/* port_m4.c: the handoff kit's port to the Cortex-M4 / M4F of QEMU's MPS2-AN386 (gpcemu's
 * own target, not part of the handoff): the bundle's f28335/gpc_kit.c runs here as on the
 * DSP, its tables in SRAM. SysTick (24 bits, counting down at the core clock) times each
 * span; QEMU is not cycle-accurate, so the counts show the kit's timing path working, not
 * the M4's cycles (simavr's AVR is where cycles are measured). The report goes to the
 * semihosting console; the exit code is QEMU's: 0 passed, 1 not. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include "gpc_kit.h"
#include "gpc_kit_port.h"

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)   /* control and status */
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)   /* reload value */
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)   /* current value */
#define SYST_MASK UINT32_C(0x00FFFFFF)

static uint32_t t0;

void gpc_kit_port_init(void)
{
    SYST_CSR = 0u;
    SYST_RVR = SYST_MASK;
    SYST_CVR = 0u;
    SYST_CSR = 5u;   /* ENABLE, CLKSOURCE = the core clock, no interrupt */
}

void gpc_kit_port_start(void)
{
    t0 = SYST_CVR;
}

uint32_t gpc_kit_port_stop(void)
{
    return (t0 - SYST_CVR) & SYST_MASK;   /* counts down, 24 bits */
}

void gpc_kit_port_putc(char c)
{
    (void)putchar(c);
}

void gpc_kit_port_end(uint32_t passed)
{
    (void)fflush(stdout);
    exit(passed == 1u ? 0 : 1);
}
