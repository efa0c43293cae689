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
#if GPC_QP
    s->qp_sp = 0;
    s->qp_step = 0;
    for (i = 0; i < GPC_QP_ROWS; ++i) {
        s->qp_y[i] = 0;
    }
#endif
}

#if GPC_QP
/* The constrained step's solver (firmware/qp_solve.py, operation for operation): the
 * accelerated dual gradient projection on the signed multipliers of the scaled rows
 * l <= a z <= u, row r of group g at [g * GPC_P + r]; groups: the increments, the codes,
 * the predicted rates. Formats: row errors, the free response and rate bounds in the
 * row-error format, moves in QZ, multipliers and step-scaled bounds in QD, A'y in QV,
 * scaled rows in QR (gpc_params.h). */
static int32_t gpc_qp_ubh[GPC_QP_ROWS];  /* this period's multiplier bounds, upward */
static int32_t gpc_qp_ubl[GPC_QP_ROWS];  /* and downward (magnitudes) */
static int32_t gpc_qp_th[GPC_QP_ROWS];   /* step * upper bound of each scaled row */
static int32_t gpc_qp_tl[GPC_QP_ROWS];   /* step * lower bound */
static int32_t gpc_qp_rc[GPC_P];         /* corrected row errors */
static int32_t gpc_qp_fc[GPC_P];         /* corrected free response */
static int32_t gpc_qp_zu[GPC_P];         /* unconstrained moves */
static int32_t gpc_qp_z[GPC_P];          /* moves at the extrapolated point */

/* step * round(S x >> sh) in QD, both narrowed: a scaled bound made a threshold */
static int32_t gpc_qp_threshold(int64_t scale, int64_t x, int32_t sh, uint32_t *ovf)
{
    int32_t b = gpc_narrow(gpc_rshift_round(gpc_mul(scale, x), sh), ovf);
    return gpc_narrow(gpc_rshift_round(gpc_mul(GPC_QP_STEP, b), GPC_QP_SH_STEP), ovf);
}

/* each row's multiplier bounds and step-scaled bounds for this period */
static void gpc_qp_bounds(const gpc_state_t *s, int64_t u_prev, int64_t sp, uint32_t *ovf)
{
    int32_t i;
    int32_t r;
    int64_t step = s->qp_step;
    bool env = (GPC_QP_ENV != 0);
    int64_t rlim = GPC_QP_RLIM;
    int64_t sp_e = gpc_rshift_round(sp, GPC_QP_SH_YE);
    int64_t edge = sp_e + gpc_rshift_round(gpc_mul(GPC_QP_PCT, step), GPC_QP_SH_PCT);
    bool hi_on = (env && (step > 0)) || (rlim > 0);
    bool lo_on = (env && (step < 0)) || (rlim > 0);
    int64_t hi = (env && (step > 0)) ? edge : rlim;
    int64_t lo = (env && (step < 0)) ? edge : -rlim;
    int64_t du_z;
    int64_t up_z;
    int64_t dn_z;
    int32_t th;
    int32_t tl;
    if (rlim > 0) {
        hi = (hi < rlim) ? hi : rlim;
        lo = (lo > -rlim) ? lo : -rlim;
    }
    hi = gpc_narrow(hi, ovf);
    lo = gpc_narrow(lo, ovf);
    du_z = gpc_rshift_round(GPC_DU_MAX, GPC_QP_SH_UZ);
    up_z = gpc_rshift_round(GPC_U_MAX - u_prev, GPC_QP_SH_UZ);
    dn_z = gpc_rshift_round(-(int64_t)GPC_U_MAX - u_prev, GPC_QP_SH_UZ);
    for (i = 0; i < GPC_P; ++i) {
        GPC_COUNT(GPC_OP_branch);
        gpc_qp_th[i] = gpc_qp_threshold(gpc_qp_sa[i], du_z, GPC_QP_SH_SZ, ovf);
        gpc_qp_tl[i] = gpc_qp_threshold(gpc_qp_sa[i], -du_z, GPC_QP_SH_SZ, ovf);
        r = GPC_P + i;
        gpc_qp_th[r] = gpc_qp_threshold(gpc_qp_sc[i], up_z, GPC_QP_SH_SZ, ovf);
        gpc_qp_tl[r] = gpc_qp_threshold(gpc_qp_sc[i], dn_z, GPC_QP_SH_SZ, ovf);
        r = (2 * GPC_P) + i;
        /* a side that is off: S 0, then the other side's threshold (the same operations
         * either way) */
        th = gpc_qp_threshold(gpc_qp_sm[i], hi_on ? (hi - gpc_qp_fc[i]) : 0, GPC_QP_SH_SM, ovf);
        tl = gpc_qp_threshold(gpc_qp_sm[i], lo_on ? (lo - gpc_qp_fc[i]) : 0, GPC_QP_SH_SM, ovf);
        gpc_qp_th[r] = hi_on ? th : tl;
        gpc_qp_tl[r] = lo_on ? tl : th;
        gpc_qp_ubh[i] = GPC_QP_UB_HARD;
        gpc_qp_ubl[i] = GPC_QP_UB_HARD;
        gpc_qp_ubh[GPC_P + i] = GPC_QP_UB_HARD;
        gpc_qp_ubl[GPC_P + i] = GPC_QP_UB_HARD;
        gpc_qp_ubh[r] = hi_on ? gpc_qp_ub_soft[i] : 0;
        gpc_qp_ubl[r] = lo_on ? gpc_qp_ub_soft[i] : 0;
        GPC_COUNT(GPC_OP_store);
        GPC_COUNT(GPC_OP_store);
        GPC_COUNT(GPC_OP_store);
        GPC_COUNT(GPC_OP_store);
        GPC_COUNT(GPC_OP_store);
        GPC_COUNT(GPC_OP_store);
    }
}

/* z = z_u - H^-1 A' y for the multipliers at, into gpc_qp_z (the first rows moves) */
static void gpc_qp_moves(const int32_t at[GPC_QP_ROWS], int32_t rows, uint32_t *ovf)
{
    int32_t i;
    int32_t j;
    int64_t tail = 0;
    int64_t acc_s;
    int64_t acc_g;
    int64_t acc;
    int32_t v[GPC_P];  /* A' y */
    for (i = GPC_P - 1; i >= 0; --i) {
        GPC_COUNT(GPC_OP_branch);
        tail = gpc_mac(tail, gpc_qp_sc[i], at[GPC_P + i]);
        acc_s = gpc_mac(tail, gpc_qp_sa[i], at[i]);
        acc_g = 0;
        for (j = i; j < GPC_P; ++j) {
            GPC_COUNT(GPC_OP_branch);
            acc_g = gpc_mac(acc_g, gpc_qp_gs[j][i], at[(2 * GPC_P) + j]);
        }
        GPC_COUNT(GPC_OP_add);
        GPC_COUNT(GPC_OP_store);
        v[i] = gpc_narrow(gpc_rshift_round(acc_s, GPC_QP_SH_SY)
                          + gpc_rshift_round(acc_g, GPC_QP_SH_GSY), ovf);
    }
    for (i = 0; i < rows; ++i) {
        GPC_COUNT(GPC_OP_branch);
        acc = 0;
        for (j = 0; j < GPC_P; ++j) {
            GPC_COUNT(GPC_OP_branch);
            acc = gpc_mac(acc, gpc_qp_hinv[i][j], v[j]);
        }
        GPC_COUNT(GPC_OP_add);
        GPC_COUNT(GPC_OP_store);
        gpc_qp_z[i] = gpc_narrow((int64_t)gpc_qp_zu[i] - gpc_rshift_round(acc, GPC_QP_SH_HI),
                                 ovf);
    }
}

/* one row's proximal ascent step: v = w + step a, y = clip(v - clip(v, tl, th), box) */
static int32_t gpc_qp_prox(int32_t w, int64_t a, int32_t r, uint32_t *ovf)
{
    int32_t ar = gpc_narrow(a, ovf);
    int64_t v;
    GPC_COUNT(GPC_OP_add);
    v = gpc_narrow((int64_t)w + gpc_rshift_round(gpc_mul(GPC_QP_STEP, ar), GPC_QP_SH_STEP),
                   ovf);
    GPC_COUNT(GPC_OP_add);
    v = v - gpc_clamp(v, gpc_qp_tl[r], gpc_qp_th[r]);
    return (int32_t)gpc_clamp(v, -(int64_t)gpc_qp_ubl[r], gpc_qp_ubh[r]);
}

/* the first move of the constrained problem after GPC_QP_N iterations, code format */
static int64_t gpc_qp_first_move(gpc_state_t *s, int64_t u_prev, int64_t sp, uint32_t *ovf)
{
    int32_t i;
    int32_t j;
    int32_t k;
    int32_t r;
    int64_t acc;
    int64_t cum;
    int64_t z;
    int64_t y;
    int32_t yp[GPC_QP_ROWS];  /* the previous iterate */
    int32_t w[GPC_QP_ROWS];   /* the extrapolated point */
    for (i = 0; i < GPC_P; ++i) {
        GPC_COUNT(GPC_OP_branch);
        acc = 0;
        for (j = 0; j < GPC_P; ++j) {
            GPC_COUNT(GPC_OP_branch);
            acc = gpc_mac(acc, gpc_qp_kf[i][j], gpc_qp_rc[j]);
        }
        GPC_COUNT(GPC_OP_store);
        gpc_qp_zu[i] = gpc_narrow(gpc_rshift_round(acc, GPC_QP_SH_KF), ovf);
    }
    gpc_qp_bounds(s, u_prev, sp, ovf);
    for (k = 0; k < 3; ++k) {  /* warm start: the last plan's multipliers, one move on */
        for (i = 0; i < GPC_P; ++i) {
            GPC_COUNT(GPC_OP_branch);
            r = (k * GPC_P) + i;
            y = (i < (GPC_P - 1)) ? s->qp_y[r + 1] : 0;
            GPC_COUNT(GPC_OP_store);
            GPC_COUNT(GPC_OP_store);
            GPC_COUNT(GPC_OP_store);
            s->qp_y[r] = (int32_t)y;
            yp[r] = (int32_t)y;
            w[r] = (int32_t)y;
        }
    }
    for (k = 0; k < GPC_QP_N; ++k) {
        GPC_COUNT(GPC_OP_branch);
        gpc_qp_moves(w, GPC_P, ovf);
        cum = 0;
        for (i = 0; i < GPC_P; ++i) {
            GPC_COUNT(GPC_OP_branch);
            z = gpc_qp_z[i];
            GPC_COUNT(GPC_OP_add);
            cum = gpc_narrow(cum + z, ovf);
            acc = 0;
            for (j = 0; j <= i; ++j) {
                GPC_COUNT(GPC_OP_branch);
                acc = gpc_mac(acc, gpc_qp_gs[i][j], gpc_qp_z[j]);
            }
            GPC_COUNT(GPC_OP_store);
            GPC_COUNT(GPC_OP_store);
            GPC_COUNT(GPC_OP_store);
            yp[i] = s->qp_y[i];
            s->qp_y[i] = gpc_qp_prox(w[i], gpc_rshift_round(gpc_mul(gpc_qp_sa[i], z),
                                                            GPC_QP_SH_SZ), i, ovf);
            r = GPC_P + i;
            yp[r] = s->qp_y[r];
            s->qp_y[r] = gpc_qp_prox(w[r], gpc_rshift_round(gpc_mul(gpc_qp_sc[i], cum),
                                                            GPC_QP_SH_SZ), r, ovf);
            r = (2 * GPC_P) + i;
            yp[r] = s->qp_y[r];
            s->qp_y[r] = gpc_qp_prox(w[r], gpc_rshift_round(acc, GPC_QP_SH_GSZ), r, ovf);
        }
        for (r = 0; r < GPC_QP_ROWS; ++r) {
            GPC_COUNT(GPC_OP_branch);
            y = s->qp_y[r];
            GPC_COUNT(GPC_OP_add);
            GPC_COUNT(GPC_OP_add);
            GPC_COUNT(GPC_OP_store);
            w[r] = gpc_narrow(
                y + gpc_rshift_round(gpc_mul(gpc_qp_beta[k], y - yp[r]), GPC_QP_SH_BETA),
                ovf);
        }
    }
    gpc_qp_moves(s->qp_y, 1, ovf);
    return gpc_mul(gpc_qp_z[0], INT64_C(1) << GPC_QP_SH_ZU);
}
#endif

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
#if !GPC_QP
    int64_t acc;
    int64_t err;
#endif
    int64_t w;
    int64_t free1;
    int64_t acc_f;
    int64_t f;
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
#if GPC_QP
    {
        uint32_t ovf_step = 0;
        int32_t step;
        GPC_COUNT(GPC_OP_add);
        step = gpc_narrow(sp - y, &ovf_step);  /* computed every call: a constant time */
        GPC_COUNT(GPC_OP_branch);
        if (sp != s->qp_sp) {  /* a new set-point: the envelope follows this step */
            s->qp_step = step;
            s->qp_sp = (int32_t)sp;
            ovf += ovf_step;
        }
    }
#endif
#if !GPC_QP
    acc = 0;
#endif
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
#if GPC_QP
        {
            int64_t c = gpc_rshift_round(gpc_mul(gpc_qp_eps[j], corr), GPC_QP_SH_EPS);
            GPC_COUNT(GPC_OP_add);
            GPC_COUNT(GPC_OP_add);
            GPC_COUNT(GPC_OP_add);
            GPC_COUNT(GPC_OP_store);
            GPC_COUNT(GPC_OP_store);
            gpc_qp_rc[j] = gpc_narrow(gpc_rshift_round(w - f, GPC_SH_ERR) - c, &ovf);
            gpc_qp_fc[j] = gpc_narrow(gpc_rshift_round(f, GPC_SH_ERR) + c, &ovf);
        }
    }
    GPC_COUNT(GPC_OP_load);
    du = gpc_qp_first_move(s, s->u, sp, &ovf);
#else
        GPC_COUNT(GPC_OP_add);
        err = gpc_narrow(gpc_rshift_round(w - f, GPC_SH_ERR), &ovf);
        acc = gpc_mac(acc, gpc_k[j], err);
    }
    GPC_COUNT(GPC_OP_add);
    du = gpc_rshift_round(acc, GPC_SH_K) - gpc_rshift_round(gpc_mul(GPC_KC, corr), GPC_SH_KC);
#endif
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
