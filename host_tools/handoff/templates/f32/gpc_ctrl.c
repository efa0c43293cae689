/* gpc_ctrl.c: the GPC rate-loop step in single precision, part of the gpcemu handoff;
 * do not edit. IEEE binary32 with the C28x FPU's semantics: every operation rounded to
 * nearest even, no fused multiply-add (build with -ffp-contract=off), no division, every
 * subnormal input and result taken as +0, the code converted to the nearest integer,
 * ties to even. Mirrors firmware/gpc_core.py on float32 (firmware/arith.py) operation
 * for operation; the design (sizes, correction mode, constants) comes from gpc_params.h.
 *
 * GPC_FPU_FTZ: define it when the FPU itself flushes subnormal results to zero (the C28x
 * FPU always; a Cortex-M4F with FPSCR.FZ set): the flush of each result then compiles to
 * nothing. Without it the flush is a compare and a select after every operation. */
#include <float.h>
#include <stdbool.h>

#include "gpc_ctrl.h"
#include "gpc_params.h"

#if defined(FLT_EVAL_METHOD) && (FLT_EVAL_METHOD != 0)
#error "gpc_ctrl.c needs FLT_EVAL_METHOD == 0: each float operation rounded to single"
#endif

#ifdef GPC_COUNT_OPS
uint32_t gpc_op_counts[GPC_OP_N];
enum gpc_op { GPC_OP_fmac, GPC_OP_fmpy, GPC_OP_fadd, GPC_OP_fclamp, GPC_OP_fconv,
              GPC_OP_flush, GPC_OP_load, GPC_OP_store, GPC_OP_branch };
#define GPC_COUNT(k) (gpc_op_counts[(k)]++)
#else
#define GPC_COUNT(k) ((void)0)
#endif

#define GPC_TINY 0x1p-126f  /* the smallest normal single */

/* x, or +0 if x is subnormal (an input: a load does not go through the FPU's flush) */
static float gpc_flush(float x)
{
    GPC_COUNT(GPC_OP_flush);
    return ((x < GPC_TINY) && (x > -GPC_TINY)) ? 0.0f : x;
}

#ifdef GPC_FPU_FTZ
#define GPC_FTZ(x) (x)
#else
#define GPC_FTZ(x) gpc_flush(x)
#endif

/* a * b, flushed */
static float gpc_mul(float a, float b)
{
    GPC_COUNT(GPC_OP_fmpy);
    return GPC_FTZ(a * b);
}

/* a + b, flushed */
static float gpc_add(float a, float b)
{
    GPC_COUNT(GPC_OP_fadd);
    return GPC_FTZ(a + b);
}

/* a - b, flushed */
static float gpc_sub(float a, float b)
{
    GPC_COUNT(GPC_OP_fadd);
    return GPC_FTZ(a - b);
}

/* acc + a * b: the product rounded, then the sum (MACF32: two roundings, not fused) */
static float gpc_mac(float acc, float a, float b)
{
    float prod;
    GPC_COUNT(GPC_OP_fmac);
    prod = GPC_FTZ(a * b);
    return GPC_FTZ(acc + prod);
}

/* min(max(x, lo), hi) */
static float gpc_clamp(float x, float lo, float hi)
{
    GPC_COUNT(GPC_OP_fclamp);
    return (x < lo) ? lo : ((x > hi) ? hi : x);
}

/* u (|u| < 2^22) to the nearest integer, ties to even, as F32TOI16R does: adding and
 * removing 1.5 * 2^23 leaves no fraction bit; the cast is then exact */
static int32_t gpc_code(float u)
{
    float big;
    float whole;
    GPC_COUNT(GPC_OP_fconv);
    big = u + 0x1.8p23f;
    whole = big - 0x1.8p23f;
    return (int32_t)whole;
}

void gpc_init(gpc_state_t *s)
{
    int32_t i;
    for (i = 0; i < GPC_NA1; ++i) {
        s->yh[i] = 0.0f;
    }
    for (i = 0; i < GPC_NB_WORDS; ++i) {
        s->duh[i] = 0.0f;
    }
    s->u = 0.0f;
    s->e_int = 0.0f;
    s->err = 0.0f;
    s->pred = 0.0f;
    s->corr = 0.0f;
    s->sat_count = 0u;
}

int32_t gpc_step(gpc_state_t *s, float rate_meas_dps, float rate_ref_dps)
{
    int32_t i;
    int32_t j;
    float y;
    float sp;
    float e;
    float big_e;
    float corr;
    float acc;
    float err;
    float w;
    float free1;
    float f;
    float du;
    float u;
    float u_prev;
    bool clamped;
    y = gpc_clamp(gpc_flush(rate_meas_dps), -GPC_RATE_MAX, GPC_RATE_MAX);
    sp = gpc_clamp(gpc_flush(rate_ref_dps), -GPC_RATE_MAX, GPC_RATE_MAX);
    for (i = GPC_NA1 - 1; i > 0; --i) {
        GPC_COUNT(GPC_OP_branch);
        GPC_COUNT(GPC_OP_load);
        GPC_COUNT(GPC_OP_store);
        s->yh[i] = s->yh[i - 1];
    }
    GPC_COUNT(GPC_OP_store);
    s->yh[0] = y;
    e = gpc_clamp(gpc_sub(y, s->pred), -GPC_E_MAX, GPC_E_MAX);
    big_e = gpc_clamp(gpc_add(s->e_int, e), -GPC_E_MAX, GPC_E_MAX);
    GPC_COUNT(GPC_OP_store);
    GPC_COUNT(GPC_OP_store);
    s->err = e;
    s->e_int = big_e;
#if GPC_MODE == 2
    corr = big_e;
#elif GPC_MODE == 1
    corr = e;
#else
    corr = 0.0f;
#endif
    GPC_COUNT(GPC_OP_store);
    s->corr = corr;
    acc = 0.0f;
    w = y;
    free1 = 0.0f;
    for (j = 0; j < GPC_P; ++j) {
        GPC_COUNT(GPC_OP_branch);
        f = 0.0f;
        for (i = 0; i < GPC_NA1; ++i) {
            GPC_COUNT(GPC_OP_branch);
            f = gpc_mac(f, gpc_F[j][i], s->yh[i]);
        }
#if GPC_NB > 0
        for (i = 0; i < GPC_NB; ++i) {
            GPC_COUNT(GPC_OP_branch);
            f = gpc_mac(f, gpc_H[j][i], s->duh[i]);
        }
#endif
        if (j == 0) {
            free1 = f;
        }
        GPC_COUNT(GPC_OP_branch);
        w = gpc_mac(gpc_mul(GPC_ALPHA, w), GPC_OMA, sp);
        err = gpc_sub(w, f);
        acc = gpc_mac(acc, gpc_k[j], err);
    }
    du = gpc_sub(acc, gpc_mul(GPC_KC, corr));
    GPC_COUNT(GPC_OP_load);
    u_prev = s->u;
    clamped = (du > GPC_DU_MAX) || (du < -GPC_DU_MAX);
    du = gpc_clamp(du, -GPC_DU_MAX, GPC_DU_MAX);
    u = gpc_add(u_prev, du);
    clamped = clamped || (u > GPC_U_MAX) || (u < -GPC_U_MAX);
    u = gpc_clamp(u, -GPC_U_MAX, GPC_U_MAX);
    du = gpc_sub(u, u_prev);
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
    s->duh[0] = du;
#endif
    GPC_COUNT(GPC_OP_store);
    s->u = u;
    GPC_COUNT(GPC_OP_store);
    s->pred = gpc_add(gpc_add(free1, gpc_mul(GPC_G1, du)), gpc_mul(GPC_C1, corr));
    return gpc_code(u);
}
