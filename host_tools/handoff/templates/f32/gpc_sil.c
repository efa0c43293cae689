/* gpc_sil.c: the SIL harness around the generated single-precision step (not part of
 * the handoff). Rates cross as the bit patterns of their floats, so that the closed
 * loops call it as they call the Q-format step. */
#include <stddef.h>
#include <string.h>
#include "gpc_ctrl.h"

static float gpc_bits_float(int32_t w)
{
    float x;
    memcpy(&x, &w, sizeof x);
    return x;
}

static int32_t gpc_float_word(float x)
{
    int32_t w;
    memcpy(&w, &x, sizeof w);
    return w;
}

size_t gpc_state_size(void) { return sizeof(gpc_state_t); }

int32_t gpc_step_bits(gpc_state_t *s, int32_t meas_bits, int32_t ref_bits)
{
    return gpc_step(s, gpc_bits_float(meas_bits), gpc_bits_float(ref_bits));
}

void gpc_run(gpc_state_t *s, const int32_t *meas, const int32_t *ref, int32_t *code,
             int32_t *pred, int32_t n)
{
    int32_t i;
    for (i = 0; i < n; ++i) {
        code[i] = gpc_step_bits(s, meas[i], ref[i]);
        pred[i] = gpc_float_word(s->pred);
    }
}

#ifdef GPC_COUNT_OPS
void gpc_counts(uint32_t *out, int32_t reset)
{
    int32_t i;
    for (i = 0; i < GPC_OP_N; ++i) {
        out[i] = gpc_op_counts[i];
        if (reset) {
            gpc_op_counts[i] = 0;
        }
    }
}
#endif
