/* gpc_sil.c: the SIL harness around the generated step (not part of the handoff). Rates
 * and state words cross as int32 words (a single precision step's as the bit patterns of
 * its floats), so that the closed loops call every arithmetic's step alike. */
#include <stddef.h>
#include <string.h>
#include "gpc_ctrl.h"

size_t gpc_state_size(void) { return sizeof(gpc_state_t); }

#if GPC_ARITH_Q
static int32_t gpc_rate_of(int32_t w)
{
    return w;
}

static int32_t gpc_word_of(int32_t x)
{
    return x;
}
#else
static float gpc_rate_of(int32_t w)
{
    float x;
    memcpy(&x, &w, sizeof x);
    return x;
}

static int32_t gpc_word_of(float x)
{
    int32_t w;
    memcpy(&w, &x, sizeof w);
    return w;
}
#endif

int32_t gpc_step_words(gpc_state_t *s, int32_t meas, int32_t ref)
{
    return gpc_step(s, gpc_rate_of(meas), gpc_rate_of(ref));
}

void gpc_run(gpc_state_t *s, const int32_t *meas, const int32_t *ref, int32_t *code,
             int32_t *pred, int32_t n)
{
    int32_t i;
    for (i = 0; i < n; ++i) {
        code[i] = gpc_step_words(s, meas[i], ref[i]);
        pred[i] = gpc_word_of(s->pred);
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
