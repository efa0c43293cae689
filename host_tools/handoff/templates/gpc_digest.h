/* gpc_digest.h: part of the gpcemu handoff. The 32-bit digest of the controller state
 * each test vector carries: FNV-1a over the state's words in field order, each word as
 * four bytes, least significant first (defined on values: the same on every target). */
#ifndef GPC_DIGEST_H
#define GPC_DIGEST_H

#include <stdint.h>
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

static uint32_t gpc_state_digest(const gpc_state_t *s)
{
    uint32_t h = UINT32_C(2166136261);
    uint16_t i;
    for (i = 0; i < (uint16_t)GPC_NA1_WORDS; ++i) {
        h = gpc_digest_word(h, (uint32_t)s->yh[i]);
    }
    for (i = 0; i < (uint16_t)GPC_NB_WORDS; ++i) {
        h = gpc_digest_word(h, (uint32_t)s->duh[i]);
    }
    h = gpc_digest_word(h, (uint32_t)s->u);
    h = gpc_digest_word(h, (uint32_t)s->e_int);
    h = gpc_digest_word(h, (uint32_t)s->err);
    h = gpc_digest_word(h, (uint32_t)s->pred);
    h = gpc_digest_word(h, (uint32_t)s->corr);
    h = gpc_digest_word(h, s->sat_count);
    h = gpc_digest_word(h, s->ovf_count);
#ifdef GPC_QP_ROWS
    h = gpc_digest_word(h, (uint32_t)s->qp_sp);
    h = gpc_digest_word(h, (uint32_t)s->qp_step);
    for (i = 0; i < (uint16_t)GPC_QP_ROWS; ++i) {
        h = gpc_digest_word(h, (uint32_t)s->qp_y[i]);
    }
#endif
    return h;
}

#endif
