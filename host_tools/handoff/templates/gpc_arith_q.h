/* gpc_arith.h: the Q-format arithmetic of the GPC step, part of the gpcemu handoff; do not
 * edit. int32 words, int64 accumulators, right shifts that round half up, stores to 32
 * bits that saturate and count. The primitives of firmware/arith.py on integers, one
 * for one; gpc_ctrl.c is written once over them (gpc_arith.h of a single-precision bundle
 * supplies the same names in float). Included by gpc_ctrl.c only. */
#ifndef GPC_ARITH_H
#define GPC_ARITH_H

#include <stdint.h>

#include "gpc_ctrl.h"

typedef int32_t gpc_word_t;  /* a state, parameter or rate word */
typedef int64_t gpc_acc_t;   /* a product or a sum of products, before its shift */
#define GPC_ZERO 0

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
static int64_t gpc_shr(int64_t x, int32_t s)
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

/* a + b */
static int64_t gpc_add(int64_t a, int64_t b)
{
    GPC_COUNT(GPC_OP_add);
    return a + b;
}

/* a - b */
static int64_t gpc_sub(int64_t a, int64_t b)
{
    GPC_COUNT(GPC_OP_add);
    return a - b;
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

/* a rate word as the step takes it: as it is */
static int32_t gpc_entry(int32_t x)
{
    return x;
}

/* what the free response's sum over the increments starts from: 0 (its products have
 * a format of their own) */
static int64_t gpc_first_sum(int64_t acc_f)
{
    (void)acc_f;
    return 0;
}

/* the free response: each sum shifted to the rate format, then added */
static int64_t gpc_join(int64_t acc_f, int64_t acc_h, int32_t sh_f, int32_t sh_h)
{
    GPC_COUNT(GPC_OP_add);
    return gpc_shr(acc_f, sh_f) + gpc_shr(acc_h, sh_h);
}

/* the code written to the FPGA: u rounded to a whole code (halves up) */
static int32_t gpc_code(int64_t u, int32_t sh_code)
{
    return (int32_t)gpc_shr(u, sh_code);
}

#endif
