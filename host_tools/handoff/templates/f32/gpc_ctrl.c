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
#if GPC_QP
    s->qp_sp = 0.0f;
    s->qp_step = 0.0f;
    for (i = 0; i < GPC_QP_ROWS; ++i) {
        s->qp_y[i] = 0.0f;
    }
#endif
}

#if GPC_QP
/* The constrained step's solver (firmware/qp_solve_float.py on float32, operation for
 * operation): the accelerated dual gradient projection on the signed multipliers of
 * the scaled rows l <= a z <= u, row r of group g at [g * GPC_P + r]; groups: the
 * increments, the codes, the predicted rates. */
static float gpc_qp_ubh[GPC_QP_ROWS];  /* this period's multiplier bounds, upward */
static float gpc_qp_ubl[GPC_QP_ROWS];  /* and downward (magnitudes) */
static float gpc_qp_th[GPC_QP_ROWS];   /* step * upper bound of each scaled row */
static float gpc_qp_tl[GPC_QP_ROWS];   /* step * lower bound */
static float gpc_qp_rc[GPC_P];         /* corrected row errors */
static float gpc_qp_fc[GPC_P];         /* corrected free response */
static float gpc_qp_zu[GPC_P];         /* unconstrained moves */
static float gpc_qp_z[GPC_P];          /* moves at the extrapolated point */

/* min(max(x, lo), hi), each as the firmware's: max keeps x unless lo > x, min keeps
 * the value unless hi is below it (so hi wins when lo > hi) */
static float gpc_sat(float x, float hi, float lo)
{
    float m;
    GPC_COUNT(GPC_OP_fclamp);
    m = (lo > x) ? lo : x;
    return (hi < m) ? hi : m;
}

/* each row's multiplier bounds and step-scaled bounds for this period; both sides of
 * a rate row are computed every call (a constant time), a side that is off then
 * replaced */
static void gpc_qp_bounds(const gpc_state_t *s, float u_prev, float sp)
{
    int32_t i;
    int32_t r;
    float step = s->qp_step;
    bool env = (GPC_QP_ENV != 0);
    float rlim = GPC_QP_RLIM;
    float edge = gpc_add(sp, gpc_mul(GPC_QP_PCT, step));
    bool hi_on = (env && (step > 0.0f)) || (rlim > 0.0f);
    bool lo_on = (env && (step < 0.0f)) || (rlim > 0.0f);
    float hi = (env && (step > 0.0f)) ? edge : rlim;
    float lo = (env && (step < 0.0f)) ? edge : -rlim;
    float th;
    float tl;
    if (rlim > 0.0f) {
        hi = (rlim < hi) ? rlim : hi;
        lo = (-rlim > lo) ? -rlim : lo;
    }
    for (i = 0; i < GPC_P; ++i) {
        GPC_COUNT(GPC_OP_branch);
        gpc_qp_th[i] = gpc_mul(GPC_QP_STEP, gpc_mul(gpc_qp_sa[i], GPC_DU_MAX));
        gpc_qp_tl[i] = gpc_mul(GPC_QP_STEP, gpc_mul(gpc_qp_sa[i], -GPC_DU_MAX));
        r = GPC_P + i;
        gpc_qp_th[r] = gpc_mul(GPC_QP_STEP, gpc_mul(gpc_qp_sc[i], gpc_sub(GPC_U_MAX, u_prev)));
        gpc_qp_tl[r] = gpc_mul(GPC_QP_STEP, gpc_mul(gpc_qp_sc[i], gpc_sub(-GPC_U_MAX, u_prev)));
        r = (2 * GPC_P) + i;
        th = gpc_mul(GPC_QP_STEP, gpc_mul(gpc_qp_sm[i], gpc_sub(hi, gpc_qp_fc[i])));
        tl = gpc_mul(GPC_QP_STEP, gpc_mul(gpc_qp_sm[i], gpc_sub(lo, gpc_qp_fc[i])));
        th = hi_on ? th : 0.0f;
        tl = lo_on ? tl : 0.0f;
        gpc_qp_th[r] = hi_on ? th : tl;  /* a side that is off: the other's */
        gpc_qp_tl[r] = lo_on ? tl : th;
        gpc_qp_ubh[i] = GPC_QP_UB_HARD;
        gpc_qp_ubl[i] = GPC_QP_UB_HARD;
        gpc_qp_ubh[GPC_P + i] = GPC_QP_UB_HARD;
        gpc_qp_ubl[GPC_P + i] = GPC_QP_UB_HARD;
        gpc_qp_ubh[r] = hi_on ? gpc_qp_ub_soft[i] : 0.0f;
        gpc_qp_ubl[r] = lo_on ? gpc_qp_ub_soft[i] : 0.0f;
        GPC_COUNT(GPC_OP_store);
        GPC_COUNT(GPC_OP_store);
        GPC_COUNT(GPC_OP_store);
        GPC_COUNT(GPC_OP_store);
        GPC_COUNT(GPC_OP_store);
        GPC_COUNT(GPC_OP_store);
    }
}

/* z = z_u - H^-1 A' y for the multipliers at, into gpc_qp_z (the first rows moves) */
static void gpc_qp_moves(const float at[GPC_QP_ROWS], int32_t rows)
{
    int32_t i;
    int32_t j;
    float tail = 0.0f;
    float acc;
    float z;
    float v[GPC_P];  /* A' y */
    for (i = GPC_P - 1; i >= 0; --i) {
        GPC_COUNT(GPC_OP_branch);
        tail = gpc_mac(tail, gpc_qp_sc[i], at[GPC_P + i]);
        acc = gpc_mac(tail, gpc_qp_sa[i], at[i]);
        for (j = i; j < GPC_P; ++j) {
            GPC_COUNT(GPC_OP_branch);
            acc = gpc_mac(acc, gpc_qp_gs[j][i], at[(2 * GPC_P) + j]);
        }
        GPC_COUNT(GPC_OP_store);
        v[i] = acc;
    }
    for (i = 0; i < rows; ++i) {
        GPC_COUNT(GPC_OP_branch);
        z = gpc_qp_zu[i];
        for (j = 0; j < GPC_P; ++j) {
            GPC_COUNT(GPC_OP_branch);
            z = gpc_sub(z, gpc_mul(gpc_qp_hinv[i][j], v[j]));
        }
        GPC_COUNT(GPC_OP_store);
        gpc_qp_z[i] = z;
    }
}

/* one row's proximal ascent step: v = w + step a, y = clip(v - clip(v, tl, th), box) */
static float gpc_qp_prox(float w, float a, int32_t r)
{
    float v = gpc_add(w, gpc_mul(GPC_QP_STEP, a));
    float y = gpc_sub(v, gpc_sat(v, gpc_qp_th[r], gpc_qp_tl[r]));
    return gpc_sat(y, gpc_qp_ubh[r], -gpc_qp_ubl[r]);
}

/* the first move of the constrained problem after GPC_QP_N iterations, code */
static float gpc_qp_first_move(gpc_state_t *s, float u_prev, float sp)
{
    int32_t i;
    int32_t j;
    int32_t k;
    int32_t r;
    float acc;
    float cum;
    float z;
    float y;
    float yp[GPC_QP_ROWS];  /* the previous iterate */
    float w[GPC_QP_ROWS];   /* the extrapolated point */
    for (i = 0; i < GPC_P; ++i) {
        GPC_COUNT(GPC_OP_branch);
        acc = 0.0f;
        for (j = 0; j < GPC_P; ++j) {
            GPC_COUNT(GPC_OP_branch);
            acc = gpc_mac(acc, gpc_qp_kf[i][j], gpc_qp_rc[j]);
        }
        GPC_COUNT(GPC_OP_store);
        gpc_qp_zu[i] = acc;
    }
    gpc_qp_bounds(s, u_prev, sp);
    for (k = 0; k < 3; ++k) {  /* warm start: the last plan's multipliers, one move on */
        for (i = 0; i < GPC_P; ++i) {
            GPC_COUNT(GPC_OP_branch);
            r = (k * GPC_P) + i;
            y = (i < (GPC_P - 1)) ? s->qp_y[r + 1] : 0.0f;
            GPC_COUNT(GPC_OP_store);
            GPC_COUNT(GPC_OP_store);
            GPC_COUNT(GPC_OP_store);
            s->qp_y[r] = y;
            yp[r] = y;
            w[r] = y;
        }
    }
    for (k = 0; k < GPC_QP_N; ++k) {
        GPC_COUNT(GPC_OP_branch);
        gpc_qp_moves(w, GPC_P);
        cum = 0.0f;
        for (i = 0; i < GPC_P; ++i) {
            GPC_COUNT(GPC_OP_branch);
            z = gpc_qp_z[i];
            cum = gpc_add(cum, z);
            acc = 0.0f;
            for (j = 0; j <= i; ++j) {
                GPC_COUNT(GPC_OP_branch);
                acc = gpc_mac(acc, gpc_qp_gs[i][j], gpc_qp_z[j]);
            }
            GPC_COUNT(GPC_OP_store);
            GPC_COUNT(GPC_OP_store);
            GPC_COUNT(GPC_OP_store);
            yp[i] = s->qp_y[i];
            s->qp_y[i] = gpc_qp_prox(w[i], gpc_mul(gpc_qp_sa[i], z), i);
            r = GPC_P + i;
            yp[r] = s->qp_y[r];
            s->qp_y[r] = gpc_qp_prox(w[r], gpc_mul(gpc_qp_sc[i], cum), r);
            r = (2 * GPC_P) + i;
            yp[r] = s->qp_y[r];
            s->qp_y[r] = gpc_qp_prox(w[r], acc, r);
        }
        for (r = 0; r < GPC_QP_ROWS; ++r) {
            GPC_COUNT(GPC_OP_branch);
            GPC_COUNT(GPC_OP_store);
            y = s->qp_y[r];
            w[r] = gpc_add(y, gpc_mul(gpc_qp_beta[k], gpc_sub(y, yp[r])));
        }
    }
    gpc_qp_moves(s->qp_y, 1);
    return gpc_qp_z[0];
}
#endif

int32_t gpc_step(gpc_state_t *s, float rate_meas_dps, float rate_ref_dps)
{
    int32_t i;
    int32_t j;
    float y;
    float sp;
    float e;
    float big_e;
    float corr;
#if !GPC_QP
    float acc;
    float err;
#endif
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
#if GPC_QP
    {
        float step = gpc_sub(sp, y);  /* computed every call: a constant time */
        GPC_COUNT(GPC_OP_branch);
        if (sp != s->qp_sp) {  /* a new set-point: the envelope follows this step */
            s->qp_step = step;
            s->qp_sp = sp;
        }
    }
#else
    acc = 0.0f;
#endif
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
#if GPC_QP
        {
            float c = gpc_mul(gpc_qp_eps[j], corr);
            GPC_COUNT(GPC_OP_store);
            GPC_COUNT(GPC_OP_store);
            gpc_qp_rc[j] = gpc_sub(gpc_sub(w, f), c);
            gpc_qp_fc[j] = gpc_add(f, c);
        }
    }
    GPC_COUNT(GPC_OP_load);
    du = gpc_qp_first_move(s, s->u, sp);
#else
        err = gpc_sub(w, f);
        acc = gpc_mac(acc, gpc_k[j], err);
    }
    du = gpc_sub(acc, gpc_mul(GPC_KC, corr));
#endif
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
