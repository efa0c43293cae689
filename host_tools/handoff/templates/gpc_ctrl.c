/* gpc_ctrl.c: the GPC rate-loop step, part of the gpcemu handoff; do not edit.
 * Written once over the primitives of gpc_arith.h (the bundle's arithmetic: Q-format
 * integers or the C28x FPU's single precision) and mirrors firmware/gpc_core.py
 * operation for operation; the design (sizes, correction mode, constants, shifts) comes
 * from gpc_params.h. The constrained step's solver is its arithmetic's own
 * (firmware/qp_solve.py, firmware/qp_solve_float.py). */
#include <stdbool.h>

#include "gpc_arith.h"
#include "gpc_ctrl.h"
#include "gpc_params.h"

void gpc_init(gpc_state_t *s)
{
    int32_t i;
    for (i = 0; i < GPC_NA1; ++i) {
        s->yh[i] = GPC_ZERO;
    }
    for (i = 0; i < GPC_NB_WORDS; ++i) {
        s->duh[i] = GPC_ZERO;
    }
    s->u = GPC_ZERO;
    s->e_int = GPC_ZERO;
    s->err = GPC_ZERO;
    s->pred = GPC_ZERO;
    s->corr = GPC_ZERO;
    s->sat_count = 0u;
#if GPC_ARITH_Q
    s->ovf_count = 0u;
#endif
#if GPC_QP
    s->qp_sp = GPC_ZERO;
    s->qp_step = GPC_ZERO;
    for (i = 0; i < GPC_QP_ROWS; ++i) {
        s->qp_y[i] = GPC_ZERO;
    }
#endif
}

#if GPC_QP && GPC_ARITH_Q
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
    int32_t b = gpc_narrow(gpc_shr(gpc_mul(scale, x), sh), ovf);
    return gpc_narrow(gpc_shr(gpc_mul(GPC_QP_STEP, b), GPC_QP_SH_STEP), ovf);
}

/* each row's multiplier bounds and step-scaled bounds for this period */
static void gpc_qp_bounds(const gpc_state_t *s, int64_t u_prev, int64_t sp, uint32_t *ovf)
{
    int32_t i;
    int32_t r;
    int64_t step = s->qp_step;
    bool env = (GPC_QP_ENV != 0);
    int64_t rlim = GPC_QP_RLIM;
    int64_t sp_e = gpc_shr(sp, GPC_QP_SH_YE);
    int64_t edge = sp_e + gpc_shr(gpc_mul(GPC_QP_PCT, step), GPC_QP_SH_PCT);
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
    du_z = gpc_shr(GPC_DU_MAX, GPC_QP_SH_UZ);
    up_z = gpc_shr(GPC_U_MAX - u_prev, GPC_QP_SH_UZ);
    dn_z = gpc_shr(-(int64_t)GPC_U_MAX - u_prev, GPC_QP_SH_UZ);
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
        v[i] = gpc_narrow(gpc_shr(acc_s, GPC_QP_SH_SY)
                          + gpc_shr(acc_g, GPC_QP_SH_GSY), ovf);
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
        gpc_qp_z[i] = gpc_narrow((int64_t)gpc_qp_zu[i] - gpc_shr(acc, GPC_QP_SH_HI),
                                 ovf);
    }
}

/* one row's proximal ascent step: v = w + step a, y = clip(v - clip(v, tl, th), box) */
static int32_t gpc_qp_prox(int32_t w, int64_t a, int32_t r, uint32_t *ovf)
{
    int32_t ar = gpc_narrow(a, ovf);
    int64_t v;
    GPC_COUNT(GPC_OP_add);
    v = gpc_narrow((int64_t)w + gpc_shr(gpc_mul(GPC_QP_STEP, ar), GPC_QP_SH_STEP),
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
        gpc_qp_zu[i] = gpc_narrow(gpc_shr(acc, GPC_QP_SH_KF), ovf);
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
            s->qp_y[i] = gpc_qp_prox(w[i], gpc_shr(gpc_mul(gpc_qp_sa[i], z),
                                                            GPC_QP_SH_SZ), i, ovf);
            r = GPC_P + i;
            yp[r] = s->qp_y[r];
            s->qp_y[r] = gpc_qp_prox(w[r], gpc_shr(gpc_mul(gpc_qp_sc[i], cum),
                                                            GPC_QP_SH_SZ), r, ovf);
            r = (2 * GPC_P) + i;
            yp[r] = s->qp_y[r];
            s->qp_y[r] = gpc_qp_prox(w[r], gpc_shr(acc, GPC_QP_SH_GSZ), r, ovf);
        }
        for (r = 0; r < GPC_QP_ROWS; ++r) {
            GPC_COUNT(GPC_OP_branch);
            y = s->qp_y[r];
            GPC_COUNT(GPC_OP_add);
            GPC_COUNT(GPC_OP_add);
            GPC_COUNT(GPC_OP_store);
            w[r] = gpc_narrow(
                y + gpc_shr(gpc_mul(gpc_qp_beta[k], y - yp[r]), GPC_QP_SH_BETA),
                ovf);
        }
    }
    gpc_qp_moves(s->qp_y, 1, ovf);
    return gpc_mul(gpc_qp_z[0], INT64_C(1) << GPC_QP_SH_ZU);
}
#endif

#if GPC_QP && !GPC_ARITH_Q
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
static float gpc_qp_first_move(gpc_state_t *s, float u_prev, float sp, uint32_t *ovf)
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
    (void)ovf;  /* no saturation in floating point */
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

int32_t gpc_step(gpc_state_t *s, gpc_word_t rate_meas, gpc_word_t rate_ref)
{
    uint32_t ovf = 0u;
    int32_t i;
    int32_t j;
    gpc_acc_t y;
    gpc_acc_t sp;
    gpc_acc_t e;
    gpc_acc_t big_e;
    gpc_acc_t corr;
#if !GPC_QP
    gpc_acc_t acc;
    gpc_acc_t err;
#endif
    gpc_acc_t w;
    gpc_acc_t free1;
    gpc_acc_t acc_f;
    gpc_acc_t acc_h;
    gpc_acc_t f;
    gpc_acc_t du;
    gpc_acc_t u;
    gpc_acc_t u_prev;
    bool clamped;
    y = gpc_clamp(gpc_entry(rate_meas), -GPC_RATE_MAX, GPC_RATE_MAX);
    sp = gpc_clamp(gpc_entry(rate_ref), -GPC_RATE_MAX, GPC_RATE_MAX);
    for (i = GPC_NA1 - 1; i > 0; --i) {
        GPC_COUNT(GPC_OP_branch);
        GPC_COUNT(GPC_OP_load);
        GPC_COUNT(GPC_OP_store);
        s->yh[i] = s->yh[i - 1];
    }
    GPC_COUNT(GPC_OP_store);
    s->yh[0] = (gpc_word_t)y;
    e = gpc_clamp(gpc_narrow(gpc_sub(y, s->pred), &ovf), -GPC_E_MAX, GPC_E_MAX);
    big_e = gpc_clamp(gpc_narrow(gpc_add(s->e_int, e), &ovf), -GPC_E_MAX, GPC_E_MAX);
    GPC_COUNT(GPC_OP_store);
    GPC_COUNT(GPC_OP_store);
    s->err = (gpc_word_t)e;
    s->e_int = (gpc_word_t)big_e;
#if GPC_MODE == 2
    corr = big_e;
#elif GPC_MODE == 1
    corr = e;
#else
    corr = GPC_ZERO;
#endif
    GPC_COUNT(GPC_OP_store);
    s->corr = (gpc_word_t)corr;
#if GPC_QP
    {
        uint32_t ovf_step = 0u;
        gpc_word_t step = gpc_narrow(gpc_sub(sp, y), &ovf_step);  /* every call: constant time */
        GPC_COUNT(GPC_OP_branch);
        if (sp != s->qp_sp) {  /* a new set-point: the envelope follows this step */
            s->qp_step = step;
            s->qp_sp = (gpc_word_t)sp;
            ovf += ovf_step;
        }
    }
#else
    acc = GPC_ZERO;
#endif
    w = y;
    free1 = GPC_ZERO;
    for (j = 0; j < GPC_P; ++j) {
        GPC_COUNT(GPC_OP_branch);
        acc_f = GPC_ZERO;
        for (i = 0; i < GPC_NA1; ++i) {
            GPC_COUNT(GPC_OP_branch);
            acc_f = gpc_mac(acc_f, gpc_F[j][i], s->yh[i]);
        }
        acc_h = gpc_first_sum(acc_f);
#if GPC_NB > 0
        for (i = 0; i < GPC_NB; ++i) {
            GPC_COUNT(GPC_OP_branch);
            acc_h = gpc_mac(acc_h, gpc_H[j][i], s->duh[i]);
        }
#endif
        f = gpc_join(acc_f, acc_h, GPC_SH_F, GPC_SH_H);
        if (j == 0) {
            free1 = gpc_narrow(f, &ovf);
        }
        GPC_COUNT(GPC_OP_branch);
        w = gpc_shr(gpc_mac(gpc_mul(GPC_ALPHA, w), GPC_OMA, sp), GPC_SH_ALPHA);
#if GPC_QP
        {
            gpc_acc_t c = gpc_shr(gpc_mul(gpc_qp_eps[j], corr), GPC_QP_SH_EPS);
            GPC_COUNT(GPC_OP_store);
            GPC_COUNT(GPC_OP_store);
            gpc_qp_rc[j] = gpc_narrow(gpc_sub(gpc_shr(gpc_sub(w, f), GPC_SH_ERR), c), &ovf);
            gpc_qp_fc[j] = gpc_narrow(gpc_add(gpc_shr(f, GPC_SH_ERR), c), &ovf);
        }
    }
    GPC_COUNT(GPC_OP_load);
    du = gpc_qp_first_move(s, s->u, sp, &ovf);
#else
        err = gpc_narrow(gpc_shr(gpc_sub(w, f), GPC_SH_ERR), &ovf);
        acc = gpc_mac(acc, gpc_k[j], err);
    }
    du = gpc_sub(gpc_shr(acc, GPC_SH_K), gpc_shr(gpc_mul(GPC_KC, corr), GPC_SH_KC));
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
    s->duh[0] = (gpc_word_t)du;
#endif
    GPC_COUNT(GPC_OP_store);
    s->u = (gpc_word_t)u;
    GPC_COUNT(GPC_OP_store);
    s->pred = gpc_narrow(gpc_add(gpc_add(free1, gpc_shr(gpc_mul(GPC_G1, du), GPC_SH_G1)),
                                 gpc_shr(gpc_mul(GPC_C1, corr), GPC_SH_C1)), &ovf);
#if GPC_ARITH_Q
    s->ovf_count += ovf;
#else
    (void)ovf;  /* no saturation in floating point */
#endif
    return gpc_code(u, GPC_SH_CODE);
}
