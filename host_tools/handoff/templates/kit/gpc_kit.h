/* gpc_kit.h: part of the gpcemu handoff, the target kit. The kit replays the bundle's
 * vectors from const tables (gpc_kit_vectors.c, no file I/O), checks every code and the
 * digest of the state after every call, times every call, and leaves what it saw in
 * gpc_kit_result, a struct a debugger can read. The target's timer, output and end are
 * in a port file (gpc_kit_port.h: port_f28335.c here). */
#ifndef GPC_KIT_H
#define GPC_KIT_H

#include <stdint.h>

#define GPC_KIT_DONE UINT32_C(0xC0DE)   /* gpc_kit_result.done when the run has ended */

#ifndef GPC_KIT_SAMPLES
#define GPC_KIT_SAMPLES 1024u           /* calls kept for the median (one word each) */
#endif

struct gpc_kit_result {
    uint32_t vectors;          /* vectors replayed */
    uint32_t expected;         /* vectors vectors.txt holds (GPC_VECTOR_COUNT) */
    uint32_t table_ok;         /* 1: the tables' digest is vectors.txt's (GPC_VECTOR_DIGEST) */
    uint32_t mismatches;       /* vectors whose code or state differed */
    uint32_t first_mismatch;   /* the first of them, counted from 1 (0: none) */
    uint32_t first_what;       /* 1: its code differed, 2: only its state */
    uint32_t cycles_min;       /* timer counts of one gpc_step call, the timer's own */
    uint32_t cycles_median;    /*   overhead taken off; the median is the lower median */
    uint32_t cycles_max;       /*   of median_of calls, every k-th call, k = */
    uint32_t median_of;        /*   ceil(vectors / GPC_KIT_SAMPLES) */
    uint64_t cycles_sum;       /* of every call (the mean: cycles_sum / vectors) */
    uint32_t overhead;         /* timer counts of an empty start/stop pair (subtracted) */
    uint32_t passed;           /* 1: all vectors seen, the tables are vectors.txt, none differed */
    uint32_t done;             /* GPC_KIT_DONE once the run has ended */
};

extern volatile struct gpc_kit_result gpc_kit_result;

/* Replays every vector into gpc_kit_result; returns gpc_kit_result.passed. */
uint32_t gpc_kit_run(void);

#endif
