/* eva_main.c: gpcemu's Frama-C EVA harness for the handoff bundle (not part of the
 * handoff). After gpc_init, gpc_step is called without end on inputs anywhere in the
 * int32 range: EVA's alarms, if any, are every run-time error some call could reach. */
#include <stdint.h>
#include "__fc_builtin.h"
#include "gpc_ctrl.h"

static gpc_state_t state;

int main(void)
{
    gpc_init(&state);
    for (;;) {
        int32_t meas = (int32_t)Frama_C_long_long_interval(INT32_MIN, INT32_MAX);
        int32_t ref = (int32_t)Frama_C_long_long_interval(INT32_MIN, INT32_MAX);
        (void)gpc_step(&state, meas, ref);
    }
}
