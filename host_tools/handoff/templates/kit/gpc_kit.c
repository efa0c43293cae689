/* gpc_kit.c: part of the gpcemu handoff, the target kit. Replays the bundle's vectors
 * from const tables through gpc_step, as the host driver replays vectors.txt: every code
 * and the digest of the state after every call compared, every call timed by the port's
 * timer, the digest of every word of the tables compared with vectors.txt's
 * (gpc_vectors.h), so that a table shorter or other than vectors.txt fails. The result
 * is gpc_kit_result (gpc_kit.h); the port prints it where it has an output:
 *   "GPC-KIT vectors N of M, table ok|differs, mismatches X, first K code|state|-"
 *   "GPC-KIT cycles min A median B max C of S calls, sum T, overhead O"
 *   "GPC-KIT PASS" or "GPC-KIT FAIL"                                                */
#include <stdint.h>
#include "gpc_ctrl.h"
#include "gpc_digest.h"
#include "gpc_vectors.h"
#include "gpc_kit.h"
#include "gpc_kit_port.h"
#include "gpc_kit_vectors.h"

#if GPC_KIT_FLOAT32
#include <string.h>
typedef float gpc_kit_in_t;

static gpc_kit_in_t gpc_kit_input(uint32_t w)  /* a rate: the bit pattern of its float */
{
    float x;
    (void)memcpy(&x, &w, sizeof x);
    return x;
}
#else
typedef int32_t gpc_kit_in_t;

static gpc_kit_in_t gpc_kit_input(uint32_t w)  /* a rate: its two's complement word */
{
    return (w <= UINT32_C(0x7FFFFFFF)) ? (int32_t)w
                                       : (int32_t)(-(int32_t)(UINT32_C(0xFFFFFFFF) - w) - 1);
}
#endif

volatile struct gpc_kit_result gpc_kit_result;
static gpc_state_t state;
static uint32_t samples[GPC_KIT_SAMPLES];

static void gpc_kit_sort(uint32_t n)  /* Shell's sort of samples[0..n) */
{
    uint32_t gap, i, j, x;
    for (gap = n / 2u; gap > 0u; gap /= 2u) {
        for (i = gap; i < n; ++i) {
            x = samples[i];
            for (j = i; (j >= gap) && (samples[j - gap] > x); j -= gap) {
                samples[j] = samples[j - gap];
            }
            samples[j] = x;
        }
    }
}

static uint32_t gpc_kit_overhead(void)  /* the fewest counts of an empty timed span */
{
    uint32_t i, c, least = UINT32_MAX;
    for (i = 0u; i < 16u; ++i) {
        gpc_kit_port_start();
        c = gpc_kit_port_stop();
        least = (c < least) ? c : least;
    }
    return least;
}

uint32_t gpc_kit_run(void)
{
    volatile struct gpc_kit_result *r = &gpc_kit_result;
    const uint32_t n = gpc_kit_n_vectors;
    uint32_t k, c, seg = 0u, kept = 0u, lo = UINT32_MAX, hi = 0u, bad = 0u;
    uint32_t stride = (n + GPC_KIT_SAMPLES - 1u) / GPC_KIT_SAMPLES;
    uint64_t sum = 0u;
    uint32_t seen = UINT32_C(2166136261);  /* FNV-1a of the tables' words, as of the file's */
    const uint32_t ovh = gpc_kit_overhead();
    struct gpc_kit_vec v;
    gpc_kit_in_t meas, ref;
    int32_t got;
    int differs;
    r->done = 0u;
    r->passed = 0u;
    r->first_mismatch = 0u;
    r->first_what = 0u;
    stride = (stride == 0u) ? 1u : stride;
    gpc_init(&state);
    for (k = 0u; k < n; ++k) {
        while ((seg < gpc_kit_n_segments) && (gpc_kit_segment_start[seg] == k)) {
            gpc_init(&state);
            seen = gpc_digest_word(seen, GPC_VECTOR_RESET_WORD);
            seg++;
        }
        gpc_kit_vector(k, &v);
        seen = gpc_digest_word(seen, v.meas);
        seen = gpc_digest_word(seen, v.ref);
        seen = gpc_digest_word(seen, v.code);
        seen = gpc_digest_word(seen, v.digest);
        meas = gpc_kit_input(v.meas);
        ref = gpc_kit_input(v.ref);
        gpc_kit_port_start();
        got = gpc_step(&state, meas, ref);
        c = gpc_kit_port_stop();
        c = (c > ovh) ? (c - ovh) : 0u;
        lo = (c < lo) ? c : lo;
        hi = (c > hi) ? c : hi;
        sum += c;
        if (((k % stride) == 0u) && (kept < GPC_KIT_SAMPLES)) {
            samples[kept] = c;
            kept++;
        }
        differs = ((uint32_t)got != v.code) ? 1 : ((gpc_state_digest(&state) != v.digest) ? 2 : 0);
        if (differs != 0) {
            bad++;
            if (r->first_mismatch == 0u) {
                r->first_mismatch = k + 1u;
                r->first_what = (uint32_t)differs;
            }
        }
    }
    while ((seg < gpc_kit_n_segments) && (gpc_kit_segment_start[seg] == n)) {
        seen = gpc_digest_word(seen, GPC_VECTOR_RESET_WORD);  /* a reset after the last */
        seg++;
    }
    gpc_kit_sort(kept);
    r->vectors = n;
    r->expected = GPC_VECTOR_COUNT;
    r->table_ok = ((seen == GPC_VECTOR_DIGEST) && (seg == gpc_kit_n_segments)) ? 1u : 0u;
    r->mismatches = bad;
    r->cycles_min = (n > 0u) ? lo : 0u;
    r->cycles_median = (kept > 0u) ? samples[(kept - 1u) / 2u] : 0u;
    r->cycles_max = hi;
    r->median_of = kept;
    r->cycles_sum = sum;
    r->overhead = ovh;
    r->passed = ((n == GPC_VECTOR_COUNT) && (n > 0u) && (r->table_ok == 1u) && (bad == 0u)) ? 1u : 0u;
    return r->passed;
}

static void gpc_kit_puts(const char *s)
{
    while (*s != '\0') {
        gpc_kit_port_putc(*s);
        s++;
    }
}

static void gpc_kit_putu(uint64_t x)
{
    char digits[20];
    uint16_t i = 0u;
    do {
        digits[i] = (char)('0' + (char)(x % 10u));
        x /= 10u;
        i++;
    } while (x > 0u);
    while (i > 0u) {
        i--;
        gpc_kit_port_putc(digits[i]);
    }
}

static void gpc_kit_report(void)
{
    const volatile struct gpc_kit_result *r = &gpc_kit_result;
    gpc_kit_puts("GPC-KIT vectors ");
    gpc_kit_putu(r->vectors);
    gpc_kit_puts(" of ");
    gpc_kit_putu(r->expected);
    gpc_kit_puts((r->table_ok == 1u) ? ", table ok" : ", table differs");
    gpc_kit_puts(", mismatches ");
    gpc_kit_putu(r->mismatches);
    gpc_kit_puts(", first ");
    gpc_kit_putu(r->first_mismatch);
    gpc_kit_puts((r->first_what == 1u) ? " code" : ((r->first_what == 2u) ? " state" : " -"));
    gpc_kit_puts("\nGPC-KIT cycles min ");
    gpc_kit_putu(r->cycles_min);
    gpc_kit_puts(" median ");
    gpc_kit_putu(r->cycles_median);
    gpc_kit_puts(" max ");
    gpc_kit_putu(r->cycles_max);
    gpc_kit_puts(" of ");
    gpc_kit_putu(r->median_of);
    gpc_kit_puts(" calls, sum ");
    gpc_kit_putu(r->cycles_sum);
    gpc_kit_puts(", overhead ");
    gpc_kit_putu(r->overhead);
    gpc_kit_puts((r->passed == 1u) ? "\nGPC-KIT PASS\n" : "\nGPC-KIT FAIL\n");
}

int main(void)
{
    uint32_t passed;
    gpc_kit_port_init();
    passed = gpc_kit_run();
    gpc_kit_report();
    gpc_kit_result.done = GPC_KIT_DONE;
    gpc_kit_port_end(passed);
    return (passed == 1u) ? 0 : 1;
}
