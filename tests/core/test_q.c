/* Unit tests for firmware/core/q.h and q.c: saturating int32/int64
 * arithmetic, symmetric rounding shift, integer square root, rounded
 * division. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "q.h"

__extension__ typedef __int128 i128;

/* ---- saturation at the int32 edges ----------------------------------- */

static void test_add_sub_neg_saturate(void **state)
{
    (void)state;
    assert_int_equal(q_add(INT32_MAX, 1), INT32_MAX);
    assert_int_equal(q_add(INT32_MAX, INT32_MAX), INT32_MAX);
    assert_int_equal(q_add(INT32_MIN, -1), INT32_MIN);
    assert_int_equal(q_add(INT32_MIN, INT32_MIN), INT32_MIN);
    assert_int_equal(q_add(INT32_MAX, INT32_MIN), -1);
    assert_int_equal(q_add(-5, 3), -2);

    assert_int_equal(q_sub(INT32_MIN, 1), INT32_MIN);
    assert_int_equal(q_sub(INT32_MAX, -1), INT32_MAX);
    assert_int_equal(q_sub(0, INT32_MIN), INT32_MAX);
    assert_int_equal(q_sub(-1, INT32_MIN), INT32_MAX);
    assert_int_equal(q_sub(-2, INT32_MAX), INT32_MIN);
    assert_int_equal(q_sub(3, 5), -2);

    assert_int_equal(q_neg(INT32_MIN), INT32_MAX);
    assert_int_equal(q_neg(INT32_MAX), -INT32_MAX);
    assert_int_equal(q_neg(0), 0);
    assert_int_equal(q_neg(-7), 7);

    assert_int_equal(q_sat32((int64_t)INT32_MAX + 1), INT32_MAX);
    assert_int_equal(q_sat32((int64_t)INT32_MIN - 1), INT32_MIN);
    assert_int_equal(q_sat32(INT64_MAX), INT32_MAX);
    assert_int_equal(q_sat32(INT64_MIN), INT32_MIN);
}

/* q_sat32 (branch-free, by words) against the definition, clip to
 * [INT32_MIN, INT32_MAX]: every value within 2^12 of both int32 edges, of
 * zero and of the int64 ends, and random values of every magnitude. */
static int32_t s_ref_sat32(int64_t x)
{
    return x > INT32_MAX ? INT32_MAX : (x < INT32_MIN ? INT32_MIN : (int32_t)x);
}

static void test_sat32_matches_definition(void **state)
{
    (void)state;
    const int64_t centres[] = {(int64_t)INT32_MAX, (int64_t)INT32_MIN, 0,
                               (int64_t)1 << 32, -((int64_t)1 << 32),
                               INT64_MAX - 4096, INT64_MIN + 4096};
    for (size_t c = 0U; c < sizeof centres / sizeof centres[0]; ++c) {
        for (int64_t d = -4096; d <= 4096; ++d) {
            const int64_t x = centres[c] + d;
            assert_int_equal(q_sat32(x), s_ref_sat32(x));
        }
    }
    uint64_t seed = 0x5a7325a7325a7325ULL;
    for (int i = 0; i < 200000; ++i) {
        /* Magnitudes below 2^63 of either sign: the negation cannot
         * overflow. */
        const unsigned bits = 1U + (unsigned)(tu_rand(&seed) % 63U);
        int64_t x = (int64_t)(tu_rand(&seed) >> (64U - bits));
        if ((tu_rand(&seed) & 1U) != 0U) {
            x = -x;
        }
        assert_int_equal(q_sat32(x), s_ref_sat32(x));
    }
}

/* q_clamp / q_clamp64 (max then min) are the clip to [lo, hi] for every
 * ordered pair lo <= hi: random triples of every magnitude, and x at and
 * next to both bounds. */
static void test_clamp_ordered(void **state)
{
    (void)state;
    uint64_t seed = 0xc1a3bc1a3bc1a3b1ULL;
    for (int i = 0; i < 200000; ++i) {
        int32_t a = (int32_t)(uint32_t)tu_rand(&seed);
        int32_t b = (int32_t)(uint32_t)tu_rand(&seed);
        const int32_t lo = a < b ? a : b;
        const int32_t hi = a < b ? b : a;
        const int32_t xs[5] = {(int32_t)(uint32_t)tu_rand(&seed), lo, hi,
                               lo > INT32_MIN ? lo - 1 : lo, hi < INT32_MAX ? hi + 1 : hi};
        for (unsigned k = 0U; k < 5U; ++k) {
            const int32_t x = xs[k];
            const int32_t want = x < lo ? lo : (x > hi ? hi : x);
            assert_int_equal(q_clamp(x, lo, hi), want);
            const int64_t x64 = (int64_t)x * 4096 + (int64_t)(tu_rand(&seed) % 4096U);
            const int64_t lo64 = (int64_t)lo * 4096;
            const int64_t hi64 = (int64_t)hi * 4096;
            const int64_t want64 = x64 < lo64 ? lo64 : (x64 > hi64 ? hi64 : x64);
            ASSERT_I64_EQ(q_clamp64(x64, lo64, hi64), want64);
        }
    }
}

static void test_mul_saturate_and_round(void **state)
{
    (void)state;
    /* 1.5 * 2.0 = 3.0 in Q22, exact. */
    assert_int_equal(q_mul(tq(1.5, 22), tq(2.0, 22), 22U), tq(3.0, 22));
    /* -1.5 LSB rounds away from zero to -2; +1.5 to +2; 0.5 to 1. */
    assert_int_equal(q_mul(-3, 1, 1U), -2);
    assert_int_equal(q_mul(3, 1, 1U), 2);
    assert_int_equal(q_mul(1, 1, 1U), 1);
    assert_int_equal(q_mul(-1, 1, 1U), -1);
    /* 1.25 -> 1, -1.25 -> -1 (below the tie). */
    assert_int_equal(q_mul(5, 1, 2U), 1);
    assert_int_equal(q_mul(-5, 1, 2U), -1);
    /* Saturation, sh == 0 path and shifted path. */
    assert_int_equal(q_mul(INT32_MAX, INT32_MAX, 0U), INT32_MAX);
    assert_int_equal(q_mul(INT32_MIN, INT32_MAX, 0U), INT32_MIN);
    assert_int_equal(q_mul(INT32_MIN, INT32_MIN, 0U), INT32_MAX);
    /* (-2^31)^2 / 2^31 = 2^31: one above INT32_MAX -> saturates. */
    assert_int_equal(q_mul(INT32_MIN, INT32_MIN, 31U), INT32_MAX);
    /* -2^31 * 2^30 / 2^30 = -2^31 exactly representable. */
    assert_int_equal(q_mul(INT32_MIN, 1 << 30, 30U), INT32_MIN);
    assert_int_equal(q_mul(INT32_MAX, 1 << 30, 30U), INT32_MAX);
    /* 1000 W (Q22 would be 2^32) saturates instead of wrapping negative. */
    assert_int_equal(q_mul(tq(100.0, 22), tq(10.0, 16), 16U), INT32_MAX);
    assert_int_equal(q_mul(tq(-100.0, 22), tq(10.0, 16), 16U), INT32_MIN);
}

static void test_add64_saturate(void **state)
{
    (void)state;
    ASSERT_I64_EQ(q_add64(INT64_MAX, 1), INT64_MAX);
    ASSERT_I64_EQ(q_add64(INT64_MAX, INT64_MAX), INT64_MAX);
    ASSERT_I64_EQ(q_add64(INT64_MIN, -1), INT64_MIN);
    ASSERT_I64_EQ(q_add64(INT64_MIN, INT64_MIN), INT64_MIN);
    ASSERT_I64_EQ(q_add64(INT64_MAX, INT64_MIN), -1);
    ASSERT_I64_EQ(q_add64(INT64_MAX - 5, 5), INT64_MAX);
    ASSERT_I64_EQ(q_add64(INT64_MIN + 5, -5), INT64_MIN);
    ASSERT_I64_EQ(q_add64(-3, 10), 7);
}

static void test_lshift64_saturate(void **state)
{
    (void)state;
    ASSERT_I64_EQ(q_lshift64(1, 62U), (int64_t)1 << 62);
    ASSERT_I64_EQ(q_lshift64(-1, 62U), -((int64_t)1 << 62));
    ASSERT_I64_EQ(q_lshift64(2, 62U), INT64_MAX);
    ASSERT_I64_EQ(q_lshift64(INT64_MAX, 1U), INT64_MAX);
    const int64_t lim = INT64_MAX >> 28;
    ASSERT_I64_EQ(q_lshift64(lim, 28U), lim * ((int64_t)1 << 28));
    ASSERT_I64_EQ(q_lshift64(lim + 1, 28U), INT64_MAX);
    ASSERT_I64_EQ(q_lshift64(-lim, 28U), -lim * ((int64_t)1 << 28));
    /* Negative saturation is symmetric by design (q.h: clip to the
     * symmetric range): -INT64_MAX. INT64_MIN would also be a correct
     * clip; anything above -INT64_MAX would be wrapping. */
    assert_true(q_lshift64(-2, 62U) <= -INT64_MAX);
    assert_true(q_lshift64(-lim - 2, 28U) <= -INT64_MAX);
    assert_true(q_lshift64(INT64_MIN, 1U) <= -INT64_MAX);
    /* The PID's use: int32 Q22 << 28 never saturates. */
    ASSERT_I64_EQ(q_lshift64(INT32_MIN, 28U), (int64_t)INT32_MIN * (1 << 28));
    ASSERT_I64_EQ(q_lshift64(INT32_MAX, 28U), (int64_t)INT32_MAX * (1 << 28));
}

/* ---- symmetric rounding of q_rshift64_sym --------------------------------- */

/* Independent reference: round(x / 2^sh), ties away from zero, computed
 * from quotient and remainder of |x| (no overflow anywhere). */
static int64_t ref_rshift(int64_t x, unsigned sh)
{
    const uint64_t mag = (x < 0) ? (uint64_t)0 - (uint64_t)x : (uint64_t)x;
    const uint64_t half = (uint64_t)1 << (sh - 1U);
    const uint64_t q = (mag >> sh) + (((mag & ((half << 1) - 1U)) >= half) ? 1U : 0U);
    return (x < 0) ? -(int64_t)q : (int64_t)q;
}

static void test_rshift64_small_exhaustive(void **state)
{
    (void)state;
    for (unsigned sh = 1U; sh <= 12U; ++sh) {
        const int64_t one = (int64_t)1 << sh;
        for (int64_t x = -20000; x <= 20000; ++x) {
            const int64_t r = q_rshift64_sym(x, sh);
            /* |err| <= 0.5 LSB: |x - r 2^sh| <= 2^(sh-1). */
            const int64_t err = x - r * one;
            if (err > one / 2 || err < -one / 2) {
                print_error("x=%" PRId64 " sh=%u r=%" PRId64 "\n", x, sh, r);
                fail();
            }
            /* Ties go away from zero. */
            if (err == one / 2 || err == -one / 2) {
                assert_true((x > 0 && r * one > x) || (x < 0 && r * one < x));
            }
            /* Odd symmetry: round(-x) = -round(x). */
            ASSERT_I64_EQ(q_rshift64_sym(-x, sh), -r);
        }
    }
    /* Named cases, negative values. */
    ASSERT_I64_EQ(q_rshift64_sym(-1, 1U), -1);  /* -0.5 -> -1 */
    ASSERT_I64_EQ(q_rshift64_sym(-3, 1U), -2);  /* -1.5 -> -2 */
    ASSERT_I64_EQ(q_rshift64_sym(-5, 2U), -1);  /* -1.25 -> -1 */
    ASSERT_I64_EQ(q_rshift64_sym(-7, 2U), -2);  /* -1.75 -> -2 */
    ASSERT_I64_EQ(q_rshift64_sym(-6, 2U), -2);  /* -1.5 -> -2 */
    ASSERT_I64_EQ(q_rshift64_sym(6, 2U), 2);    /* 1.5 -> 2 */
    ASSERT_I64_EQ(q_rshift64_sym(-1, 2U), 0);   /* -0.25 -> 0 */
}

static void test_rshift64_random_large(void **state)
{
    (void)state;
    uint64_t seed = 0x1234567887654321ULL;
    for (int i = 0; i < 200000; ++i) {
        const unsigned sh = 1U + (unsigned)(tu_rand(&seed) % 62U);
        /* Magnitudes up to 2^62 (below the internal clip). */
        const unsigned bits = (unsigned)(tu_rand(&seed) % 63U);
        int64_t x = (int64_t)(tu_rand(&seed) >> (64U - (bits == 0U ? 1U : bits)));
        if ((tu_rand(&seed) & 1U) != 0U) {
            x = -x;
        }
        ASSERT_I64_EQ(q_rshift64_sym(x, sh), ref_rshift(x, sh));
    }
}

/* q_rshift64_sym_fast (the PID's rounding) is q_rshift64_sym wherever its
 * precondition x <= INT64_MAX - 2^(sh-1) holds: random magnitudes up to
 * 2^63 of both signs for every sh, exhaustive small values around the
 * ties, and the two ends of its domain (INT64_MIN, INT64_MAX - 2^(sh-1)). */
static void test_rshift64_sym_fast(void **state)
{
    (void)state;
    uint64_t seed = 0x0badc0ffee123457ULL;
    for (int i = 0; i < 200000; ++i) {
        const unsigned sh = 1U + (unsigned)(tu_rand(&seed) % 62U);
        const unsigned bits = 1U + (unsigned)(tu_rand(&seed) % 63U);
        int64_t x = (int64_t)(tu_rand(&seed) >> (64U - bits));
        if ((tu_rand(&seed) & 1U) != 0U) {
            x = -x;
        }
        if (x > INT64_MAX - ((int64_t)1 << (sh - 1U))) {
            continue;
        }
        ASSERT_I64_EQ(q_rshift64_sym_fast(x, sh), ref_rshift(x, sh));
    }
    for (unsigned sh = 1U; sh <= 10U; ++sh) {
        for (int64_t x = -5000; x <= 5000; ++x) {
            ASSERT_I64_EQ(q_rshift64_sym_fast(x, sh), q_rshift64_sym(x, sh));
        }
    }
    for (unsigned sh = 1U; sh <= 62U; ++sh) {
        const int64_t top = INT64_MAX - ((int64_t)1 << (sh - 1U));
        ASSERT_I64_EQ(q_rshift64_sym_fast(top, sh), ref_rshift(top, sh));
        ASSERT_I64_EQ(q_rshift64_sym_fast(INT64_MIN, sh), ref_rshift(INT64_MIN, sh));
        ASSERT_I64_EQ(q_rshift64_sym_fast(INT64_MIN + 1, sh), ref_rshift(INT64_MIN + 1, sh));
    }
}

/* q_mul64_sym (the sign from the factors, one SMLAL) is
 * q_rshift64_sym_fast of the product for every int32 pair and sh <= 32:
 * random
 * factors of every magnitude and sign (zero against negatives among them),
 * and the corners INT32_MIN / INT32_MAX / 0 / +-1 for every sh. */
static void test_mul64_sym(void **state)
{
    (void)state;
    uint64_t seed = 0x6d756c363473796dULL;
    for (int i = 0; i < 400000; ++i) {
        const unsigned sh = 1U + (unsigned)(tu_rand(&seed) % 32U);
        const unsigned ba = 1U + (unsigned)(tu_rand(&seed) % 32U);
        const unsigned bb = 1U + (unsigned)(tu_rand(&seed) % 32U);
        /* ba = 32 gives any int32 bit pattern, negatives included. */
        int32_t a = (int32_t)((uint32_t)tu_rand(&seed) >> (32U - ba));
        if ((tu_rand(&seed) & 1U) != 0U && a != INT32_MIN) {
            a = -a;
        }
        const int32_t b = (i % 11 == 0) ? 0 : (int32_t)(uint32_t)(tu_rand(&seed) >> (64U - bb));
        ASSERT_I64_EQ(q_mul64_sym(a, b, sh), q_rshift64_sym_fast((int64_t)a * b, sh));
        ASSERT_I64_EQ(q_mul64_sym(b, a, sh), q_rshift64_sym_fast((int64_t)a * b, sh));
    }
    const int32_t corner[] = {INT32_MIN, INT32_MIN + 1, -2, -1, 0, 1, 2, INT32_MAX - 1, INT32_MAX};
    for (unsigned sh = 1U; sh <= 32U; ++sh) {
        for (size_t i = 0U; i < sizeof corner / sizeof corner[0]; ++i) {
            for (size_t j = 0U; j < sizeof corner / sizeof corner[0]; ++j) {
                const int32_t a = corner[i];
                const int32_t b = corner[j];
                ASSERT_I64_EQ(q_mul64_sym(a, b, sh), ref_rshift((int64_t)a * b, sh));
            }
        }
    }
}

/* Regression test for a bug found and fixed (was: q.h q_rshift64_sym, the magnitude clip "x = INT64_MAX - half"): for
 * |x| within half an output LSB of 2^63 the clip changes the result, so
 * the error reaches 1 LSB instead of <= 0.5 LSB, e.g.
 * q_rshift64_sym(INT64_MIN, 1) = -2^62 + 1 although -2^63 / 2 = -2^62 is exact,
 * and q_rshift64_sym(INT64_MAX, 30) = 2^33 - 1 instead of 2^33. */
static void test_rshift64_int64_edges(void **state)
{
    (void)state;
    ASSERT_I64_EQ(q_rshift64_sym(INT64_MIN, 1U), -((int64_t)1 << 62));
    ASSERT_I64_EQ(q_rshift64_sym(INT64_MIN, 30U), -((int64_t)1 << 33));
    ASSERT_I64_EQ(q_rshift64_sym(INT64_MIN, 62U), -2);
    ASSERT_I64_EQ(q_rshift64_sym(INT64_MAX, 30U), (int64_t)1 << 33);
    ASSERT_I64_EQ(q_rshift64_sym(INT64_MAX, 1U), (int64_t)1 << 62); /* tie, away */
    ASSERT_I64_EQ(q_rshift64_sym(-INT64_MAX, 1U), -((int64_t)1 << 62));
}

/* q_rshift64_half_up_fast: round half up, floor((x + 2^(sh-1)) / 2^sh), for
 * x <= INT64_MAX - 2^(sh-1) (its precondition), |err| <= 0.5 LSB. Checked
 * against an exact 128-bit floor division, including INT64_MIN and the
 * top of the precondition range. */
static int64_t ref_round_half_up(int64_t x, unsigned sh)
{
    const i128 num = (i128)x + ((i128)1 << (sh - 1U));
    const i128 den = (i128)1 << sh;
    i128 q = num / den;
    if (num % den != 0 && num < 0) {
        q -= 1;
    }
    return (int64_t)q;
}

static void test_rshift64_half_up_fast(void **state)
{
    (void)state;
    ASSERT_I64_EQ(q_rshift64_half_up_fast(-3, 1U), -1); /* -1.5 -> -1 (half up) */
    ASSERT_I64_EQ(q_rshift64_half_up_fast(3, 1U), 2);   /* 1.5 -> 2 */
    ASSERT_I64_EQ(q_rshift64_half_up_fast(-5, 2U), -1); /* -1.25 -> -1 */
    ASSERT_I64_EQ(q_rshift64_half_up_fast(-7, 2U), -2); /* -1.75 -> -2 */
    ASSERT_I64_EQ(q_rshift64_half_up_fast(-1, 2U), 0);
    ASSERT_I64_EQ(q_rshift64_half_up_fast(INT64_MIN, 1U), -((int64_t)1 << 62));
    ASSERT_I64_EQ(q_rshift64_half_up_fast(INT64_MIN, 30U), -((int64_t)1 << 33));
    for (unsigned sh = 1U; sh <= 62U; ++sh) {
        const int64_t top = INT64_MAX - ((int64_t)1 << (sh - 1U));
        ASSERT_I64_EQ(q_rshift64_half_up_fast(top, sh), ref_round_half_up(top, sh));
        ASSERT_I64_EQ(q_rshift64_half_up_fast(INT64_MIN, sh), ref_round_half_up(INT64_MIN, sh));
        ASSERT_I64_EQ(q_rshift64_half_up_fast(INT64_MIN + 1, sh),
                      ref_round_half_up(INT64_MIN + 1, sh));
    }
    for (unsigned sh = 1U; sh <= 12U; ++sh) {
        for (int64_t x = -5000; x <= 5000; ++x) {
            const int64_t r = q_rshift64_half_up_fast(x, sh);
            ASSERT_I64_EQ(r, ref_round_half_up(x, sh));
            const int64_t err = x - r * ((int64_t)1 << sh);
            assert_true(err >= -((int64_t)1 << (sh - 1U)) && err < ((int64_t)1 << (sh - 1U)));
        }
    }
    uint64_t seed = 0xABCDEFU;
    for (int i = 0; i < 200000; ++i) {
        const unsigned sh = 1U + (unsigned)(tu_rand(&seed) % 62U);
        int64_t x = (int64_t)tu_rand(&seed);
        if (x > INT64_MAX - ((int64_t)1 << (sh - 1U))) {
            continue;
        }
        ASSERT_I64_EQ(q_rshift64_half_up_fast(x, sh), ref_round_half_up(x, sh));
    }
}

/* ---- integer square root ---------------------------------------------- */

static int is_floor_sqrt(uint64_t x, uint32_t r)
{
    const uint64_t r64 = r;
    if (r64 * r64 > x) {
        return 0;
    }
    if (r == UINT32_MAX) {
        return 1; /* (r+1)^2 = 2^64 > any x */
    }
    return (r64 + 1U) * (r64 + 1U) > x;
}

static void test_isqrt_edges(void **state)
{
    (void)state;
    assert_int_equal(q_isqrt32(0U), 0U);
    assert_int_equal(q_isqrt32(1U), 1U);
    assert_int_equal(q_isqrt32(2U), 1U);
    assert_int_equal(q_isqrt32(3U), 1U);
    assert_int_equal(q_isqrt32(4U), 2U);
    assert_int_equal(q_isqrt32(UINT32_MAX), 65535U);
    assert_int_equal(q_isqrt32(65535U * 65535U), 65535U);
    assert_int_equal(q_isqrt32(65535U * 65535U - 1U), 65534U);
    assert_int_equal(q_isqrt32(1U << 30), 1U << 15);
    assert_int_equal(q_isqrt32((1U << 30) - 1U), (1U << 15) - 1U);
    assert_int_equal(q_isqrt32(1U << 31), 46340U);
    /* Every perfect square k^2 and its neighbours: for k >= 2^15 these are
     * both ends of every root's range of normalised x, and q_isqrt32's
     * estimate is non-decreasing (q.h), so they check every x. */
    for (uint32_t k = 1U; k <= 65535U; ++k) {
        const uint32_t sq = k * k;
        assert_int_equal(q_isqrt32(sq), k);
        assert_int_equal(q_isqrt32(sq - 1U), k - 1U);
        if (k < 65535U) {
            assert_int_equal(q_isqrt32(sq + 2U * k), k); /* (k+1)^2 - 1 */
        }
    }
}

/* q_isqrt32's correction tests (y + 1)^2 <= xn as the 32-bit y (y + 2) <
 * xn (q.h): the two agree for every estimate y < 2^16 at both sides of
 * the threshold, xn = (y + 1)^2 - 1 and (y + 1)^2 (where it fits), and
 * at xn = UINT32_MAX, the largest input. */
static void test_isqrt_correction_equals_64bit_form(void **state)
{
    (void)state;
    for (uint32_t y = 0U; y < 65536U; ++y) {
        const uint64_t sq1 = ((uint64_t)y + 1U) * ((uint64_t)y + 1U);
        const uint64_t xs[] = {sq1 - 1U, sq1, UINT32_MAX};
        for (size_t i = 0; i < sizeof xs / sizeof xs[0]; ++i) {
            if (xs[i] > UINT32_MAX) {
                continue;
            }
            const uint32_t xn = (uint32_t)xs[i];
            assert_int_equal((y * (y + 2U)) < xn, sq1 <= xn);
        }
    }
}

static void test_isqrt_random_floor(void **state)
{
    (void)state;
    uint64_t seed = 42U;
    for (int i = 0; i < 200000; ++i) {
        const unsigned bits = 1U + (unsigned)(tu_rand(&seed) % 32U);
        const uint32_t x = (uint32_t)(tu_rand(&seed) >> (64U - bits));
        const uint32_t r = q_isqrt32(x);
        if (!is_floor_sqrt(x, r)) {
            print_error("isqrt(%u) = %u\n", x, r);
            fail();
        }
    }
}

/* q_isqrt32 interpolates a 193-entry table indexed by the top 8 bits of x
 * normalised to [2^30, 2^32) (q.h): both ends of every table interval, at
 * every even normalisation shift, and the values next to them. */
static void test_isqrt_seed_intervals(void **state)
{
    (void)state;
    for (unsigned k = 0U; k < 16U; ++k) {
        for (uint32_t top = 64U; top < 256U; ++top) {
            const uint32_t lo_n = top << 24;
            const uint32_t hi_n = lo_n | 0x00FFFFFFU;
            const uint32_t xs[4] = {lo_n >> (2U * k), (lo_n >> (2U * k)) + 1U,
                                    hi_n >> (2U * k), (hi_n >> (2U * k)) - 1U};
            for (unsigned j = 0U; j < 4U; ++j) {
                const uint32_t r = q_isqrt32(xs[j]);
                if (!is_floor_sqrt(xs[j], r)) {
                    print_error("isqrt(%u) = %u\n", xs[j], r);
                    fail();
                }
            }
        }
    }
}

/* ---- rounded division --------------------------------------------------- */

/* Exact reference in 128 bits: nearest, ties away from zero, saturated. */
static int32_t s_div_ref(int64_t a, int64_t b)
{
    const i128 A = a, B = b;
    const i128 aa = A < 0 ? -A : A, bb = B < 0 ? -B : B;
    i128 q = (2 * aa + bb) / (2 * bb);
    if ((A < 0) != (B < 0)) {
        q = -q;
    }
    return (int32_t)(q > INT32_MAX ? INT32_MAX : (q < INT32_MIN ? INT32_MIN : q));
}

/* The word-by-word path of q_div_sym (|b| < 2^24, |a| < 2^56: the tick's
 * R = V / I) against the reference, at its edges and at random, with
 * quotients around the saturation point 2^31 and the early-out 2^32. */
static void test_div_round_word_path(void **state)
{
    (void)state;
    const int64_t a_edge[] = {0, 1, ((int64_t)1 << 55) - 1, ((int64_t)1 << 56) - 1,
                              (int64_t)1 << 56, (int64_t)2147483647 * 16777215};
    const int64_t b_edge[] = {1, 2, 3, 255, 256, 65535, (1 << 24) - 1, 1 << 24};
    for (unsigned i = 0U; i < sizeof a_edge / sizeof a_edge[0]; ++i) {
        for (unsigned j = 0U; j < sizeof b_edge / sizeof b_edge[0]; ++j) {
            for (int sg = 0; sg < 4; ++sg) {
                const int64_t a = (sg & 1) ? -a_edge[i] : a_edge[i];
                const int64_t b = (sg & 2) ? -b_edge[j] : b_edge[j];
                assert_int_equal(q_div_sym(a, b), s_div_ref(a, b));
            }
        }
    }
    uint64_t seed = 11U;
    for (int i = 0; i < 200000; ++i) {
        const int64_t b = 1 + (int64_t)(tu_rand(&seed) >> (64U - 1U - (unsigned)(tu_rand(&seed) % 24U)));
        /* Quotients up to ~2^33, half of them near 2^31 (round and saturate). */
        const int64_t q = (i & 1) ? (int64_t)(tu_rand(&seed) >> 31)
                                  : (int64_t)INT32_MAX - 4 + (int64_t)(tu_rand(&seed) % 9U);
        int64_t a = q * b + (int64_t)(tu_rand(&seed) % (uint64_t)b);
        if (a >= ((int64_t)1 << 56)) {
            a = ((int64_t)1 << 56) - 1;
        }
        if ((tu_rand(&seed) & 1U) != 0U) {
            a = -a;
        }
        const int32_t r = q_div_sym(a, b);
        if (r != s_div_ref(a, b)) {
            print_error("q_div_sym(%" PRId64 ", %" PRId64 ") = %d, expected %d\n",
                        a, b, r, s_div_ref(a, b));
            fail();
        }
    }
}

static void test_div_round_basic(void **state)
{
    (void)state;
    assert_int_equal(q_div_sym(7, 2), 4);    /* 3.5 -> 4 */
    assert_int_equal(q_div_sym(-7, 2), -4);  /* -3.5 -> -4 */
    assert_int_equal(q_div_sym(5, 3), 2);    /* 1.67 -> 2 */
    assert_int_equal(q_div_sym(4, 3), 1);    /* 1.33 -> 1 */
    assert_int_equal(q_div_sym(-4, 3), -1);
    assert_int_equal(q_div_sym(0, 5), 0);
    /* Negative divisor. */
    assert_int_equal(q_div_sym(7, -2), -4);
    assert_int_equal(q_div_sym(-7, -2), 4);
    assert_int_equal(q_div_sym(5, -2), -3);  /* -2.5 -> -3 */
    assert_int_equal(q_div_sym(1, -3), 0);
    assert_int_equal(q_div_sym(2, -3), -1);
    assert_int_equal(q_div_sym(-2, -3), 1);
    /* b == 0: saturated sign of a. */
    assert_int_equal(q_div_sym(5, 0), INT32_MAX);
    assert_int_equal(q_div_sym(0, 0), INT32_MAX);
    assert_int_equal(q_div_sym(-1, 0), INT32_MIN);
    assert_int_equal(q_div_sym(INT64_MIN, 0), INT32_MIN);
    /* Saturation of the quotient. */
    assert_int_equal(q_div_sym((int64_t)1 << 40, 2), INT32_MAX);
    assert_int_equal(q_div_sym(-((int64_t)1 << 40), 2), INT32_MIN);
    assert_int_equal(q_div_sym((int64_t)1 << 40, -2), INT32_MIN);
    /* INT64_MIN: no UB, right sign. */
    assert_int_equal(q_div_sym(INT64_MIN, 1), INT32_MIN);
    assert_int_equal(q_div_sym(INT64_MIN, -1), INT32_MAX);
    assert_int_equal(q_div_sym(INT64_MIN, INT64_MIN), 1);
    assert_int_equal(q_div_sym(INT64_MAX, INT64_MIN), -1);
    assert_int_equal(q_div_sym(INT64_MIN, INT64_MAX), -1);
    assert_int_equal(q_div_sym(1, INT64_MIN), 0);
    assert_int_equal(q_div_sym(INT64_MIN, (int64_t)1 << 33), -(1 << 30));
}

static void test_div_round_random(void **state)
{
    (void)state;
    uint64_t seed = 7U;
    for (int i = 0; i < 200000; ++i) {
        /* |a| < 2^61, |b| >= 1; the quotient may saturate. */
        const unsigned abits = 1U + (unsigned)(tu_rand(&seed) % 61U);
        const unsigned bbits = 1U + (unsigned)(tu_rand(&seed) % 61U);
        int64_t a = (int64_t)(tu_rand(&seed) >> (64U - abits));
        int64_t b = (int64_t)(tu_rand(&seed) >> (64U - bbits));
        if (b == 0) {
            b = 1;
        }
        if ((tu_rand(&seed) & 1U) != 0U) {
            a = -a;
        }
        if ((tu_rand(&seed) & 1U) != 0U) {
            b = -b;
        }
        const int32_t r = q_div_sym(a, b);
        const int32_t want = s_div_ref(a, b);
        if (r != want) {
            print_error("q_div_sym(%" PRId64 ", %" PRId64 ") = %d, expected %d\n",
                        a, b, r, want);
            fail();
        }
    }
}

/* Regression test for a bug found and fixed (was: q.c q_div_sym, the "a > INT64_MAX - half ? a / b" and
 * "a < INT64_MIN + half ? a / b" fallbacks): near the int64 edges the
 * quotient is truncated instead of rounded, an error of up to 1 LSB, e.g.
 * q_div_sym(INT64_MAX, 2^33) = 2^30 - 1 (exact 2^30 - 2^-33 -> 2^30) and
 * q_div_sym(INT64_MIN + 1, 2^33) = -2^30 + 1 (should be -2^30). */
static void test_div_round_int64_edges(void **state)
{
    (void)state;
    const int64_t b = (int64_t)1 << 33;
    assert_int_equal(q_div_sym(INT64_MAX, b), 1 << 30);
    assert_int_equal(q_div_sym(INT64_MIN + 1, b), -(1 << 30));
    assert_int_equal(q_div_sym(INT64_MAX, -b), -(1 << 30));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_add_sub_neg_saturate),
        cmocka_unit_test(test_sat32_matches_definition),
        cmocka_unit_test(test_clamp_ordered),
        cmocka_unit_test(test_mul_saturate_and_round),
        cmocka_unit_test(test_add64_saturate),
        cmocka_unit_test(test_lshift64_saturate),
        cmocka_unit_test(test_rshift64_small_exhaustive),
        cmocka_unit_test(test_rshift64_random_large),
        cmocka_unit_test(test_rshift64_int64_edges),
        cmocka_unit_test(test_rshift64_half_up_fast),
        cmocka_unit_test(test_rshift64_sym_fast),
        cmocka_unit_test(test_mul64_sym),
        cmocka_unit_test(test_isqrt_edges),
        cmocka_unit_test(test_isqrt_correction_equals_64bit_form),
        cmocka_unit_test(test_isqrt_random_floor),
        cmocka_unit_test(test_isqrt_seed_intervals),
        cmocka_unit_test(test_div_round_word_path),
        cmocka_unit_test(test_div_round_basic),
        cmocka_unit_test(test_div_round_random),
        cmocka_unit_test(test_div_round_int64_edges),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
