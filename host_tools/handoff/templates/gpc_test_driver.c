/* gpc_test_driver.c: part of the gpcemu handoff. Replays vectors.txt through gpc_step
 * and compares every code, and the whole state after the call, with the emulator's.
 * Lines: "R" resets the state; "V rate_meas rate_ref code digest" is one call: its two
 * rate words (Q format: decimal integers; single precision: the hexadecimal bit patterns
 * of their floats), its expected code and the expected digest of the state after it
 * (gpc_digest.h); "#" a comment. Exit code 0: every vector matched; 1: a mismatch; 2:
 * the file. */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>
#include "gpc_ctrl.h"
#include "gpc_digest.h"
#include "gpc_vectors.h"

#if GPC_ARITH_Q
#define GPC_RATE_SCN "%" SCNd32   /* a rate word of vectors.txt: a decimal int32 */
#define GPC_RATE_PRI "%" PRId32
typedef int32_t gpc_rate_word_t;
static int32_t gpc_rate_of(int32_t w)
{
    return w;
}
#else
#define GPC_RATE_SCN "%" SCNx32   /* a rate word of vectors.txt: a float's bit pattern */
#define GPC_RATE_PRI "0x%08" PRIx32
typedef uint32_t gpc_rate_word_t;
static float gpc_rate_of(uint32_t w)
{
    float x;
    memcpy(&x, &w, sizeof x);
    return x;
}
#endif

static gpc_state_t state;

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "vectors.txt";
    FILE *fh = fopen(path, "r");
    char kind[2];
    gpc_rate_word_t meas, ref;
    int32_t expect, got;
    uint32_t digest, checked = 0;
    uint32_t seen = UINT32_C(2166136261); /* FNV-1a of the file's words (gpc_vectors.h) */
    if (fh == NULL) {
        printf("FAIL: cannot open %s\n", path);
        return 2;
    }
    gpc_init(&state);
    while (fscanf(fh, "%1s", kind) == 1) {
        if (kind[0] == '#') {
            int ch;   /* host-side driver: fgetc returns int */
            while ((ch = fgetc(fh)) != '\n' && ch != EOF) {
            }
            continue;
        }
        if (kind[0] == 'R') {
            gpc_init(&state);
            seen = gpc_digest_word(seen, GPC_VECTOR_RESET_WORD);
            continue;
        }
        if (kind[0] != 'V') {
            printf("FAIL: a line that is not R, V or # after %" PRIu32 " vectors\n", checked);
            fclose(fh);
            return 2;
        }
        if (fscanf(fh, GPC_RATE_SCN " " GPC_RATE_SCN " %" SCNd32 " %" SCNu32, &meas, &ref,
                   &expect, &digest) != 4) {
            printf("FAIL: malformed vector after %" PRIu32 " vectors\n", checked);
            fclose(fh);
            return 2;
        }
        seen = gpc_digest_word(seen, (uint32_t)meas);
        seen = gpc_digest_word(seen, (uint32_t)ref);
        seen = gpc_digest_word(seen, (uint32_t)expect);
        seen = gpc_digest_word(seen, digest);
        got = gpc_step(&state, gpc_rate_of(meas), gpc_rate_of(ref));
        if (got != expect) {
            printf("FAIL at vector %" PRIu32 ": gpc_step(" GPC_RATE_PRI ", " GPC_RATE_PRI
                   ") = %" PRId32 ", expected %" PRId32 "\n", checked + 1, meas, ref, got,
                   expect);
            fclose(fh);
            return 1;
        }
        if (gpc_state_digest(&state) != digest) {
            printf("FAIL at vector %" PRIu32 ": the state after gpc_step(" GPC_RATE_PRI ", "
                   GPC_RATE_PRI ") has digest %" PRIu32 ", expected %" PRIu32 "\n",
                   checked + 1, meas, ref, gpc_state_digest(&state), digest);
            fclose(fh);
            return 1;
        }
        checked++;
    }
    if (ferror(fh)) {
        printf("FAIL: %s could not be read after %" PRIu32 " vectors\n", path, checked);
        fclose(fh);
        return 2;
    }
    fclose(fh);
    if (checked != GPC_VECTOR_COUNT || seen != GPC_VECTOR_DIGEST) {
        printf("FAIL: %s holds %" PRIu32 " vectors of digest %" PRIu32 "; this bundle's are %"
               PRIu32 " of digest %" PRIu32 " (gpc_vectors.h): a truncated, edited or other "
               "file\n", path, checked, seen, GPC_VECTOR_COUNT, GPC_VECTOR_DIGEST);
        return 2;
    }
    printf("PASS: %" PRIu32 " vectors (codes and states)\n", checked);
    return 0;
}
