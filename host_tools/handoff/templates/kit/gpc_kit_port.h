/* gpc_kit_port.h: part of the gpcemu handoff, the target kit. What a target supplies
 * to gpc_kit.c (port_f28335.c for the DSP28335; gpcemu's own ports for an AVR in simavr
 * and a Cortex-M4 in QEMU are built from the same gpc_kit.c). */
#ifndef GPC_KIT_PORT_H
#define GPC_KIT_PORT_H

#include <stdint.h>

void gpc_kit_port_init(void);        /* the timer, and what the chip needs first */
void gpc_kit_port_start(void);       /* a timed span begins */
uint32_t gpc_kit_port_stop(void);    /* ... and ends: its timer counts */
void gpc_kit_port_putc(char c);      /* one character of the report (or nothing) */
void gpc_kit_port_end(uint32_t passed);  /* the run is over (never returns on a chip) */

#endif
