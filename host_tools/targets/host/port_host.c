/* port_host.c: the handoff kit's port to the machine gpcemu runs on (gpcemu's own, not
 * part of the handoff): the bundle's f28335/gpc_kit.c built with the host's C compiler,
 * so that the kit's code is run by every test run, toolchains or not. The spans are in
 * nanoseconds of the monotonic clock (the host's timing path, not a chip's cycles); the
 * report goes to stdout; the exit code is 0 when the kit passed, 1 when not. */
#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "gpc_kit.h"
#include "gpc_kit_port.h"

static struct timespec t0;

void gpc_kit_port_init(void)
{
}

void gpc_kit_port_start(void)
{
    (void)clock_gettime(CLOCK_MONOTONIC, &t0);
}

uint32_t gpc_kit_port_stop(void)
{
    struct timespec t1;
    int64_t ns;
    (void)clock_gettime(CLOCK_MONOTONIC, &t1);
    ns = (int64_t)(t1.tv_sec - t0.tv_sec) * INT64_C(1000000000) + (t1.tv_nsec - t0.tv_nsec);
    return (ns < 0) ? 0u : (uint32_t)ns;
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
