/* gpc_ctrl.c: the GPC rate-loop step, part of the gpcemu handoff; do not edit.
 * Q-format integer arithmetic: int32 values, int64 products, right shifts that
 * round half up. Mirrors firmware/gpc_step.py operation for operation; the design
 * (sizes, correction mode, constants, shifts) comes from gpc_params.h. */
#include <stdbool.h>

#include "gpc_ctrl.h"
#include "gpc_params.h"

#ifdef GPC_COUNT_OPS
uint32_t gpc_op_counts[GPC_OP_N];
enum gpc_op { GPC_OP_mac, GPC_OP_mul, GPC_OP_shift, GPC_OP_clamp, GPC_OP_add, GPC_OP_load,
              GPC_OP_store, GPC_OP_branch };
#define GPC_COUNT(k) (gpc_op_counts[(k)]++)
#else
#define GPC_COUNT(k) ((void)0)
#endif

/* floor(x / 2^s) without shifting a negative value */
static int64_t gpc_floor_shift(int64_t x, int32_t s)
{
    return (x < 0) ? ~((~x) >> s) : (x >> s);
}

/* (x + 2^(s-1)) >> s: round half up (x itself for s = 0) */
static int64_t gpc_rshift_round(int64_t x, int32_t s)
{
    GPC_COUNT(GPC_OP_shift);
    return gpc_floor_shift(x + ((INT64_C(1) << s) >> 1), s);
}

/* acc + int64(a) * int64(b) */
static int64_t gpc_mac(int64_t acc, int64_t a, int64_t b)
{
    GPC_COUNT(GPC_OP_mac);
    return acc + (a * b);
}

/* int64(a) * int64(b) */
static int64_t gpc_mul(int64_t a, int64_t b)
{
    GPC_COUNT(GPC_OP_mul);
    return a * b;
}

/* min(max(x, lo), hi) */
static int64_t gpc_clamp(int64_t x, int64_t lo, int64_t hi)
{
    GPC_COUNT(GPC_OP_clamp);
    return (x < lo) ? lo : ((x > hi) ? hi : x);
}

/* saturating store to 32 bits, counting a saturation */
static int32_t gpc_narrow(int64_t x, uint32_t *ovf)
{
    int64_t y = gpc_clamp(x, -INT64_C(2147483647) - 1, INT64_C(2147483647));
    if (y != x) {
        (*ovf)++;
    }
    return (int32_t)y;
}

void gpc_init(gpc_state_t *s)
{
    int32_t i;
    for (i = 0; i < GPC_NA1; ++i) {
        s->yh[i] = 0;
    }
    for (i = 0; i < GPC_NB_WORDS; ++i) {
        s->duh[i] = 0;
    }
    s->u = 0;
    s->e_int = 0;
    s->err = 0;
    s->pred = 0;
    s->corr = 0;
    s->sat_count = 0;
    s->ovf_count = 0;
}

int32_t gpc_step(gpc_state_t *s, int32_t rate_meas, int32_t rate_ref)
{
    uint32_t ovf = 0;
    int32_t i;
    int32_t j;
    int64_t y;
    int64_t sp;
    int64_t e;
    int64_t big_e;
    int64_t corr;
    int64_t acc;
    int64_t w;
    int64_t free1;
    int64_t acc_f;
    int64_t f;
    int64_t err;
    int64_t du;
    int64_t u;
    int64_t u_prev;
    bool clamped;
    y = gpc_clamp(rate_meas, -(int64_t)GPC_RATE_MAX, GPC_RATE_MAX);
    sp = gpc_clamp(rate_ref, -(int64_t)GPC_RATE_MAX, GPC_RATE_MAX);
    for (i = GPC_NA1 - 1; i > 0; --i) {
        GPC_COUNT(GPC_OP_branch);
        GPC_COUNT(GPC_OP_load);
        GPC_COUNT(GPC_OP_store);
        s->yh[i] = s->yh[i - 1];
    }
    GPC_COUNT(GPC_OP_store);
    s->yh[0] = (int32_t)y;
    GPC_COUNT(GPC_OP_add);
    e = gpc_clamp(gpc_narrow(y - s->pred, &ovf), -(int64_t)GPC_E_MAX, GPC_E_MAX);
    GPC_COUNT(GPC_OP_add);
    big_e = gpc_clamp(gpc_narrow(s->e_int + e, &ovf), -(int64_t)GPC_E_MAX, GPC_E_MAX);
    GPC_COUNT(GPC_OP_store);
    GPC_COUNT(GPC_OP_store);
    s->err = (int32_t)e;
    s->e_int = (int32_t)big_e;
#if GPC_MODE == 2
    corr = big_e;
#elif GPC_MODE == 1
    corr = e;
#else
    corr = 0;
#endif
    GPC_COUNT(GPC_OP_store);
    s->corr = (int32_t)corr;
    acc = 0;
    w = y;
    free1 = 0;
    for (j = 0; j < GPC_P; ++j) {
        GPC_COUNT(GPC_OP_branch);
        acc_f = 0;
        for (i = 0; i < GPC_NA1; ++i) {
            GPC_COUNT(GPC_OP_branch);
            acc_f = gpc_mac(acc_f, gpc_F[j][i], s->yh[i]);
        }
#if GPC_NB > 0
        {
            int64_t acc_h = 0;
            for (i = 0; i < GPC_NB; ++i) {
                GPC_COUNT(GPC_OP_branch);
                acc_h = gpc_mac(acc_h, gpc_H[j][i], s->duh[i]);
            }
            GPC_COUNT(GPC_OP_add);
            f = gpc_rshift_round(acc_f, GPC_SH_F) + gpc_rshift_round(acc_h, GPC_SH_H);
        }
#else
        GPC_COUNT(GPC_OP_add);
        f = gpc_rshift_round(acc_f, GPC_SH_F) + gpc_rshift_round(0, GPC_SH_H);
#endif
        if (j == 0) {
            free1 = gpc_narrow(f, &ovf);
        }
        GPC_COUNT(GPC_OP_branch);
        w = gpc_rshift_round(gpc_mac(gpc_mul(GPC_ALPHA, w), GPC_OMA, sp), GPC_SH_ALPHA);
        GPC_COUNT(GPC_OP_add);
        err = gpc_narrow(gpc_rshift_round(w - f, GPC_SH_ERR), &ovf);
        acc = gpc_mac(acc, gpc_k[j], err);
    }
    GPC_COUNT(GPC_OP_add);
    du = gpc_rshift_round(acc, GPC_SH_K) - gpc_rshift_round(gpc_mul(GPC_KC, corr), GPC_SH_KC);
    GPC_COUNT(GPC_OP_load);
    u_prev = s->u;
    clamped = (du > GPC_DU_MAX) || (du < -(int64_t)GPC_DU_MAX);
    du = gpc_clamp(du, -(int64_t)GPC_DU_MAX, GPC_DU_MAX);
    GPC_COUNT(GPC_OP_add);
    u = u_prev + du;
    clamped = clamped || (u > GPC_U_MAX) || (u < -(int64_t)GPC_U_MAX);
    u = gpc_clamp(u, -(int64_t)GPC_U_MAX, GPC_U_MAX);
    GPC_COUNT(GPC_OP_add);
    du = u - u_prev;
    GPC_COUNT(GPC_OP_branch);
    if (clamped) {
        s->sat_count++;
    }
#if GPC_NB > 0
    for (i = GPC_NB - 1; i > 0; --i) {
        GPC_COUNT(GPC_OP_branch);
        GPC_COUNT(GPC_OP_load);
        GPC_COUNT(GPC_OP_store);
        s->duh[i] = s->duh[i - 1];
    }
    GPC_COUNT(GPC_OP_store);
    s->duh[0] = (int32_t)du;
#else
    /* nb = 0: no increment history */
#endif
    GPC_COUNT(GPC_OP_store);
    s->u = (int32_t)u;
    GPC_COUNT(GPC_OP_add);
    GPC_COUNT(GPC_OP_add);
    GPC_COUNT(GPC_OP_store);
    s->pred = gpc_narrow(free1 + gpc_rshift_round(gpc_mul(GPC_G1, du), GPC_SH_G1)
                         + gpc_rshift_round(gpc_mul(GPC_C1, corr), GPC_SH_C1), &ovf);
    s->ovf_count += ovf;
    return (int32_t)gpc_rshift_round(u, GPC_SH_CODE);
}
