/* startup.c: bare-metal start for the Cortex-M4 of QEMU's MPS2-AN386 board (gpcemu's
 * target harness, not part of the handoff). Zeroes .bss, opens the semihosting console
 * and files (newlib's rdimon), calls the bundle's own main() and exits with its code
 * through semihosting, so QEMU's exit code is the driver's (with -DGPC_KIT: the handoff
 * kit's main(void)). Built for hardware floating
 * point (the single-precision bundle: -mfpu=fpv4-sp-d16 -mfloat-abi=hard) it first gives
 * the code the FPU (CPACR: CP10 and CP11, full access); with GPC_FPU_FTZ it also sets
 * flush-to-zero (FPSCR.FZ, bit 24, and FPDSCR.FZ, the default of a new floating-point
 * context). Rounding stays to nearest (FPSCR.RMode = 0 at reset). */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t __bss_start__, __bss_end__, __stack_top__;
#ifdef GPC_KIT
extern int main(void);   /* the handoff kit's (f28335/gpc_kit.c) */
#else
extern int main(int argc, char **argv);   /* the bundle's driver */
#endif
extern void initialise_monitor_handles(void);

void Reset_Handler(void);
void Default_Handler(void);
void _init(void);
void _fini(void);

/* newlib's init/fini hooks: nothing to run (no constructors in the step or driver) */
void _init(void)
{
}

void _fini(void)
{
}

void Reset_Handler(void)
{
    uint32_t *p;
    static char prog[] = "gpc_test";
    static char *argv[] = {prog, 0};
    for (p = &__bss_start__; p < &__bss_end__; ++p) {
        *p = 0u;
    }
#ifdef __ARM_FP
    *(volatile uint32_t *)0xE000ED88u |= (0xFu << 20);  /* CPACR: CP10, CP11 */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
#ifdef GPC_FPU_FTZ
    {
        uint32_t fpscr;
        *(volatile uint32_t *)0xE000EF3Cu |= (1u << 24);    /* FPDSCR.FZ */
        __asm__ volatile("vmrs %0, fpscr" : "=r"(fpscr));
        fpscr |= (1u << 24);                                 /* FPSCR.FZ */
        __asm__ volatile("vmsr fpscr, %0" : : "r"(fpscr) : "memory");
    }
#endif
    initialise_monitor_handles();
#ifdef GPC_KIT
    (void)argv;
    exit(main());
#else
    exit(main(1, argv));
#endif
}

void Default_Handler(void)
{
    exit(3);
}

__attribute__((section(".isr_vector"), used))
static void (*const vector_table[16])(void) = {
    (void (*)(void))(uintptr_t)&__stack_top__, Reset_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, 0, 0, 0, 0,
    Default_Handler, Default_Handler, 0, Default_Handler, Default_Handler,
};
