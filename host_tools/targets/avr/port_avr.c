/* port_avr.c: the handoff kit's port to the ATmega2560 in simavr (gpcemu's own target,
 * not part of the handoff): the bundle's f28335/gpc_kit.c runs here as on the DSP. The
 * vectors are in far flash (vectors_avr.c, written by gpcemu.targets.run). Timer 1 at
 * the CPU clock times each span, its overflows counted by an interrupt (a call of the
 * constrained step takes about a dozen; the interrupt's own cycles, some 40 per 65536,
 * are in the count). The report goes to simavr's console (GPIOR0; a CR ends a line);
 * the end is a sleep with interrupts off, which stops simavr. */
#include <stdint.h>
#include <avr/io.h>
#include <avr/interrupt.h>
#include <avr/sleep.h>
#include "avr_console.h"
#include "gpc_kit.h"
#include "gpc_kit_port.h"

static volatile uint16_t overflows;

ISR(TIMER1_OVF_vect)
{
    overflows++;
}

void gpc_kit_port_init(void)
{
    TCCR1A = 0;
    TCCR1B = (uint8_t)_BV(CS10);              /* timer 1 at the CPU clock */
    TIMSK1 = (uint8_t)_BV(TOIE1);             /* its overflows counted */
    sei();
}

void gpc_kit_port_start(void)
{
    cli();
    overflows = 0;
    TCNT1 = 0;
    TIFR1 = (uint8_t)_BV(TOV1);
    sei();
}

uint32_t gpc_kit_port_stop(void)
{
    uint16_t t, ovf;
    cli();
    t = TCNT1;
    ovf = overflows;
    if ((TIFR1 & _BV(TOV1)) != 0u) {  /* an overflow not yet served */
        ovf++;
        t = TCNT1;
    }
    sei();
    return (uint32_t)t + ((uint32_t)ovf << 16);
}

void gpc_kit_port_putc(char c)
{
    put_char(c == '\n' ? '\r' : c);
}

void gpc_kit_port_end(uint32_t passed)
{
    (void)passed;
    cli();
    sleep_cpu();     /* simavr stops: sleeping with interrupts off */
    for (;;) {
    }
}
