/* Shared helpers for the control-core unit tests (tests/core/test_*.c).
 * Header-only (static inline) so every test stays one translation unit.
 * Include after <cmocka.h>.
 */
#ifndef CORE_TEST_UTIL_H
#define CORE_TEST_UTIL_H

#include <inttypes.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "ctl_config.h"
#include "ctl_params.h"

/* One LSB of the Q formats used by the core. */
#define LSB_Q16 (1.0 / 65536.0)
#define LSB_Q22 (1.0 / 4194304.0)
#define LSB_Q24 (1.0 / 16777216.0)

/* |actual - expected| <= tol, all as double, with a readable failure. */
#define ASSERT_NEAR(actual, expected, tol)                                    \
    do {                                                                      \
        const double an_a = (double)(actual);                                 \
        const double an_e = (double)(expected);                               \
        const double an_t = (double)(tol);                                    \
        if (!(fabs(an_a - an_e) <= an_t)) {                                   \
            print_error("%s:%d: %s = %.17g, expected %.17g +- %.6g "          \
                        "(off by %.6g)\n",                                    \
                        __FILE__, __LINE__, #actual, an_a, an_e, an_t,        \
                        fabs(an_a - an_e));                                   \
            fail();                                                           \
        }                                                                     \
    } while (0)

/* Signed 64-bit equality with both values printed. */
#define ASSERT_I64_EQ(actual, expected)                                       \
    do {                                                                      \
        const int64_t ae_a = (int64_t)(actual);                               \
        const int64_t ae_e = (int64_t)(expected);                             \
        if (ae_a != ae_e) {                                                   \
            print_error("%s:%d: %s = %" PRId64 ", expected %" PRId64 "\n",    \
                        __FILE__, __LINE__, #actual, ae_a, ae_e);             \
            fail();                                                           \
        }                                                                     \
    } while (0)

/* Physical value -> Q format, rounded to nearest (test side, double). */
static inline int32_t tq(double v, unsigned q)
{
    return (int32_t)lround(v * ldexp(1.0, (int)q));
}

static inline double fq(int64_t v, unsigned q)
{
    return (double)v * ldexp(1.0, -(int)q);
}

/* Default parameter set compiled; fails the test if it does not compile. */
static inline void tu_default_cfg(ctl_cfg_t *cfg)
{
    ctl_params_t p;
    int bad = -1;
    ctl_params_defaults(&p);
    const prm_err_t e = ctl_config_compile(&p, cfg, &bad);
    if (e != PRM_OK) {
        print_error("default parameters do not compile: err %d key %d\n",
                    (int)e, bad);
        fail();
    }
}

/* Marsaglia's xorshift64 (shifts 13, 7, 17), bits 16..47 of the state:
 * the generator test_wave and test_sweep were written with, kept so their
 * random cases (and the counts docs/firmware.md quotes) stay the same. */
static inline uint32_t tu_xorshift32(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return (uint32_t)(*s >> 16);
}

/* Small deterministic PRNG (xorshift64*) for sweeps. */
static inline uint64_t tu_rand(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return *s * 0x2545F4914F6CDD1DULL;
}

#endif
