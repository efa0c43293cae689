/* gpc_digest.h: part of the gpcemu handoff. The 32-bit digest of the controller state
 * each test vector carries: FNV-1a over the state's words in field order, each word as
 * four bytes, least significant first (defined on values: the same on every target). A
 * Q-format word is its two's complement; a float word its IEEE bit pattern, with -0 read
 * as +0 (the sign of a zero is not state: the C28x FPU treats -0 as +0, and an FPU that
 * flushes a negative subnormal may keep the sign); the counts are their values. */
#ifndef GPC_DIGEST_H
#define GPC_DIGEST_H

#include <stdint.h>
#include <string.h>
#include "gpc_ctrl.h"

static uint32_t gpc_digest_word(uint32_t h, uint32_t w)
{
    uint16_t b;
    for (b = 0; b < 4u; ++b) {
        h ^= (uint32_t)((w >> (8u * b)) & 0xFFu);
        h *= UINT32_C(16777619);
    }
    return h;
}

#if GPC_ARITH_Q
/* a state word as the digest reads it: its two's complement */
static uint32_t gpc_state_word(int32_t x)
{
    return (uint32_t)x;
}
#else
/* a state word as the digest reads it: the bit pattern of x, -0 as +0 */
static uint32_t gpc_state_word(float x)
{
    uint32_t w;
    memcpy(&w, &x, sizeof w);
    return (w == UINT32_C(0x80000000)) ? 0u : w;
}
#endif

static uint32_t gpc_state_digest(const gpc_state_t *s)
{
    uint32_t h = UINT32_C(2166136261);
    uint16_t i;
    for (i = 0; i < (uint16_t)GPC_NA1_WORDS; ++i) {
        h = gpc_digest_word(h, gpc_state_word(s->yh[i]));
    }
    for (i = 0; i < (uint16_t)GPC_NB_WORDS; ++i) {
        h = gpc_digest_word(h, gpc_state_word(s->duh[i]));
    }
    h = gpc_digest_word(h, gpc_state_word(s->u));
    h = gpc_digest_word(h, gpc_state_word(s->e_int));
    h = gpc_digest_word(h, gpc_state_word(s->err));
    h = gpc_digest_word(h, gpc_state_word(s->pred));
    h = gpc_digest_word(h, gpc_state_word(s->corr));
    h = gpc_digest_word(h, s->sat_count);
#if GPC_ARITH_Q
    h = gpc_digest_word(h, s->ovf_count);
#endif
#ifdef GPC_QP_ROWS
    h = gpc_digest_word(h, gpc_state_word(s->qp_sp));
    h = gpc_digest_word(h, gpc_state_word(s->qp_step));
    for (i = 0; i < (uint16_t)GPC_QP_ROWS; ++i) {
        h = gpc_digest_word(h, gpc_state_word(s->qp_y[i]));
    }
#endif
    return h;
}

#endif
