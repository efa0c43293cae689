/* eva_main_f32.c: gpcemu's Frama-C EVA harness for the single-precision bundle (not
 * part of the handoff). After gpc_init, gpc_step is called without end on rates anywhere
 * in the finite singles: EVA's alarms, if any, are every run-time error and every
 * non-finite value some call could reach. */
#include <float.h>
#include <stdint.h>
#include "__fc_builtin.h"
#include "gpc_ctrl.h"

static gpc_state_t state;

int main(void)
{
    gpc_init(&state);
    for (;;) {
        float meas = Frama_C_float_interval(-FLT_MAX, FLT_MAX);
        float ref = Frama_C_float_interval(-FLT_MAX, FLT_MAX);
        (void)gpc_step(&state, meas, ref);
    }
}
