/* harness.c: gpcemu's ATmega2560 harness for the handoff bundle (runs in simavr; not
 * part of the handoff). Replays the bundle's vectors, stored in far flash by
 * vectors_avr.c, through the bundle's gpc_step and compares every code and the digest
 * of the state after each call (gpc_digest.h). Timer 1 at the CPU clock measures each
 * call, its overflows counted by an interrupt (a call of the constrained step takes
 * about a dozen; the interrupt's own cycles, some 40 per 65536, are in the count).
 * Output, on simavr's console register GPIOR0 (lines end in CR):
 *   "PASS n" or "FAIL vector k code|state", then "CYCLES min max sum calls". */
#include <stdint.h>
#include <avr/io.h>
#include <avr/interrupt.h>
#include <avr/sleep.h>
#include "avr_console.h"
#include "gpc_ctrl.h"
#include "gpc_digest.h"
#include "vectors_avr.h"

static gpc_state_t state;
static volatile uint16_t overflows;

ISR(TIMER1_OVF_vect)
{
    overflows++;
}

static void finish(void)
{
    put_char('\r');
    cli();
    sleep_cpu();     /* simavr stops: sleeping with interrupts off */
    for (;;) {
    }
}

int main(void)
{
    uint32_t k, checked = 0, cyc, cyc_min = UINT32_MAX, cyc_max = 0;
    uint64_t cyc_sum = 0;
    uint16_t seg = 0, t, ovf;
    struct gpc_vec v;
    int32_t got;
    TCCR1A = 0;
    TCCR1B = (uint8_t)_BV(CS10);              /* timer 1 at the CPU clock */
    TIMSK1 = (uint8_t)_BV(TOIE1);             /* its overflows counted */
    for (k = 0; k < GPC_N_VECTORS; ++k) {
        if (seg < GPC_N_SEGMENTS && gpc_segment_start[seg] == k) {
            gpc_init(&state);
            seg++;
        }
        v = gpc_vector(k);
        cli();
        overflows = 0;
        TCNT1 = 0;
        TIFR1 = (uint8_t)_BV(TOV1);
        sei();
        got = gpc_step(&state, v.meas, v.ref);
        cli();
        t = TCNT1;
        ovf = overflows;
        if ((TIFR1 & _BV(TOV1)) != 0u) {  /* an overflow not yet served */
            ovf++;
            t = TCNT1;
        }
        sei();
        cyc = (uint32_t)t + ((uint32_t)ovf << 16);
        cyc_min = cyc < cyc_min ? cyc : cyc_min;
        cyc_max = cyc > cyc_max ? cyc : cyc_max;
        cyc_sum += cyc;
        if (got != v.code || gpc_state_digest(&state) != v.digest) {
            put_str("FAIL vector ");
            put_u32(k + 1u);
            put_str(got != v.code ? " code" : " state");
            finish();
        }
        checked++;
    }
    put_str("PASS ");
    put_u32(checked);
    put_str("\rCYCLES ");
    put_u32(cyc_min);
    put_char(' ');
    put_u32(cyc_max);
    put_char(' ');
    put_u64(cyc_sum);
    put_char(' ');
    put_u32(checked);
    finish();
    return 0;
}
