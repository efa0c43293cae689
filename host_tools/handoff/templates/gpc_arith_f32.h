/* gpc_arith.h: the single-precision arithmetic of the GPC step, part of the gpcemu
 * handoff; do not edit. IEEE binary32 with the C28x FPU's semantics: every operation
 * rounded to nearest even, no fused multiply-add (build with -ffp-contract=off), no
 * division, every subnormal input and result taken as +0, the code converted to the
 * nearest integer, ties to even. The primitives of firmware/arith.py on float32, one for
 * one; gpc_ctrl.c is written once over them (gpc_arith.h of a Q-format bundle supplies
 * the same names in integers). Included by gpc_ctrl.c only.
 *
 * GPC_FPU_FTZ: define it when the FPU itself flushes subnormal results to zero (the C28x
 * FPU always; a Cortex-M4F with FPSCR.FZ set): the flush of each result then compiles to
 * nothing. Without it the flush is a compare and a select after every operation. */
#ifndef GPC_ARITH_H
#define GPC_ARITH_H

#include <float.h>
#include <stdint.h>

#include "gpc_ctrl.h"

#if defined(FLT_EVAL_METHOD) && (FLT_EVAL_METHOD != 0)
#error "gpc_ctrl.c needs FLT_EVAL_METHOD == 0: each float operation rounded to single"
#endif

typedef float gpc_word_t;  /* a state, parameter or rate word */
typedef float gpc_acc_t;   /* a product or a sum of products */
#define GPC_ZERO 0.0f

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

/* no shift in floating point: x as it is (the shift count, a Q-format constant, is
 * not evaluated) */
#define gpc_shr(x, s) (x)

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

/* a store to a single: nothing to saturate (an overflow would be an infinity, which the
 * design's bounds exclude) */
static float gpc_narrow(float x, uint32_t *ovf)
{
    (void)ovf;
    return x;
}

/* a rate as the step takes it: flushed (a load does not go through the FPU's flush) */
static float gpc_entry(float x)
{
    return gpc_flush(x);
}

/* what the free response's sum over the increments starts from: the sum over the
 * outputs (one running sum) */
static float gpc_first_sum(float acc_f)
{
    return acc_f;
}

/* the free response: the running sum (the shift counts, Q-format constants, are not
 * evaluated) */
#define gpc_join(acc_f, acc_h, sh_f, sh_h) (acc_h)

/* u (|u| < 2^22) to the nearest integer, ties to even, as F32TOI16R does: adding and
 * removing 1.5 * 2^23 leaves no fraction bit; the cast is then exact */
static int32_t gpc_round_code(float u)
{
    float big;
    float whole;
    GPC_COUNT(GPC_OP_fconv);
    big = u + 0x1.8p23f;
    whole = big - 0x1.8p23f;
    return (int32_t)whole;
}

/* the code written to the FPGA (the shift count, a Q-format constant, is not evaluated) */
#define gpc_code(u, sh_code) gpc_round_code(u)

#endif
