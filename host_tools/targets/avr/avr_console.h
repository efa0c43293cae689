/* avr_console.h: simavr's console for gpcemu's AVR programs (the kit's port and the cost
 * calibration): characters written to GPIOR0 appear on simavr's output, a CR ends a line. */
#ifndef GPC_AVR_CONSOLE_H
#define GPC_AVR_CONSOLE_H

#include <stdint.h>
#include <avr/io.h>
#include "avr_mcu_section.h"

AVR_MCU(16000000, "atmega2560");
AVR_MCU_SIMAVR_CONSOLE(&GPIOR0);

static inline void put_char(char c)
{
    GPIOR0 = (uint8_t)c;
}

static inline void put_str(const char *s)
{
    while (*s != '\0') {
        put_char(*s++);
    }
}

static inline void put_u64(uint64_t v)
{
    char buf[21];
    uint8_t i = 0;
    do {
        buf[i++] = (char)('0' + (char)(v % 10u));
        v /= 10u;
    } while (v != 0u);
    while (i > 0u) {
        put_char(buf[--i]);
    }
}

static inline void put_u32(uint32_t v)
{
    put_u64(v);
}

#endif
