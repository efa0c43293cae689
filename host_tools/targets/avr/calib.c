/* calib.c: gpcemu's AVR cost model, measured (not part of the handoff). Includes the
 * bundle's gpc_ctrl.c so that each primitive of the step (gpc_mac, gpc_mul,
 * gpc_shr, gpc_clamp) is timed as the same compiler builds it, used as the
 * step uses it: 32-bit words multiplied into 64 bits (GCC calls a widening multiply),
 * shifts and bounds that are constants of gpc_params.h, operands of the step's own
 * magnitudes loaded from memory. Timer 1 at the CPU clock; the cost of the timing itself
 * is subtracted. Output on GPIOR0: "COST class cycles_sum samples" per class. */
#include "gpc_ctrl.c"
#include <avr/io.h>
#include <avr/interrupt.h>
#include <avr/sleep.h>
#include "avr_console.h"

#define SAMPLES 64u

static volatile int64_t acc64, sink64;
static volatile int32_t wa, wb, w32, sink32;

static uint32_t seed = 12345u;

static int32_t rnd(uint8_t bits)    /* a signed value of about 2^bits */
{
    seed = seed * UINT32_C(1664525) + UINT32_C(1013904223);
    return (int32_t)(seed >> (32u - bits)) - (int32_t)(UINT32_C(1) << (bits - 1u));
}

static void start(void)
{
    TCNT1 = 0;
}

static uint16_t stop(void)
{
    return TCNT1;
}

static void report(const char *name, uint32_t sum)
{
    put_str("COST ");
    put_str(name);
    put_char(' ');
    put_u32(sum);
    put_char(' ');
    put_u32(SAMPLES);
    put_char('\r');
}

int main(void)
{
    uint32_t s_mac = 0, s_mul = 0, s_shift = 0, s_clamp = 0, s_add = 0, s_load = 0,
             s_store = 0, base;
    uint16_t t;
    uint8_t k;
    TCCR1A = 0;
    TCCR1B = (uint8_t)_BV(CS10);
    start();
    t = stop();
    base = t;                                   /* the timing itself */
    for (k = 0; k < SAMPLES; ++k) {
        acc64 = (int64_t)rnd(31) * 1024;        /* an accumulator */
        wa = rnd(31);                           /* a Q constant */
        wb = rnd(28);                           /* a signal word */
        start();
        sink64 = gpc_mac(acc64, wa, wb);
        s_mac += stop();
        start();
        sink64 = gpc_mul(wa, wb);
        s_mul += stop();
        start();
        sink64 = gpc_shr(acc64, GPC_SH_F);
        s_shift += stop();
        start();
        sink64 = gpc_clamp(acc64, -(int64_t)GPC_E_MAX, GPC_E_MAX);
        s_clamp += stop();
        start();
        sink64 = acc64 + wb;
        s_add += stop();
        start();
        sink32 = w32;
        s_load += stop();
        start();
        w32 = (int32_t)k;
        s_store += stop();
    }
    base *= SAMPLES;
    report("mac", s_mac - base);
    report("mul", s_mul - base);
    report("shift", s_shift - base);
    report("clamp", s_clamp - base);
    report("add", s_add - base);
    report("load", s_load - base);
    report("store", s_store - base);
    cli();
    sleep_cpu();
    for (;;) {
    }
}
