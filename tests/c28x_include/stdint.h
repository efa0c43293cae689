/* stdint.h: the C28x's type set, for compiling gpcemu's bundles on the host (tests only).
 * TI's C2000 <stdint.h> has no 8-bit types (CHAR_BIT is 16): int8_t, uint8_t and their
 * limits and macros are left out here on purpose, so that C using them fails to compile.
 * The least and fast 8-bit types exist there, 16 bits wide. The host's widths stand in
 * for the C28x's (int16_t short, int32_t int, int64_t long long): this header checks the
 * names the C uses, not the sizes (the cppcheck platform file checks those). */
#ifndef GPCEMU_C28X_STDINT_H
#define GPCEMU_C28X_STDINT_H

typedef short int16_t;
typedef unsigned short uint16_t;
typedef int int32_t;
typedef unsigned int uint32_t;
typedef long long int64_t;
typedef unsigned long long uint64_t;

typedef short int_least8_t;
typedef unsigned short uint_least8_t;
typedef short int_least16_t;
typedef unsigned short uint_least16_t;
typedef int int_least32_t;
typedef unsigned int uint_least32_t;
typedef long long int_least64_t;
typedef unsigned long long uint_least64_t;

typedef short int_fast8_t;
typedef unsigned short uint_fast8_t;
typedef short int_fast16_t;
typedef unsigned short uint_fast16_t;
typedef int int_fast32_t;
typedef unsigned int uint_fast32_t;
typedef long long int_fast64_t;
typedef unsigned long long uint_fast64_t;

typedef long intptr_t;
typedef unsigned long uintptr_t;
typedef long long intmax_t;
typedef unsigned long long uintmax_t;

#define INT16_MIN (-32767 - 1)
#define INT16_MAX 32767
#define UINT16_MAX 65535
#define INT32_MIN (-2147483647 - 1)
#define INT32_MAX 2147483647
#define UINT32_MAX 4294967295U
#define INT64_MIN (-9223372036854775807LL - 1)
#define INT64_MAX 9223372036854775807LL
#define UINT64_MAX 18446744073709551615ULL
#define INTMAX_MIN INT64_MIN
#define INTMAX_MAX INT64_MAX
#define UINTMAX_MAX UINT64_MAX
#define SIZE_MAX (~0UL)

#define INT16_C(x) (x)
#define UINT16_C(x) (x##U)
#define INT32_C(x) (x)
#define UINT32_C(x) (x##U)
#define INT64_C(x) (x##LL)
#define UINT64_C(x) (x##ULL)
#define INTMAX_C(x) (x##LL)
#define UINTMAX_C(x) (x##ULL)

#endif
