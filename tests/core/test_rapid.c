/* Unit tests for rapid heating, thesis eq. 6.3 (fig. 6.13):
 *   Pmax = Plo (R < Rt); Plo + (Phi - Plo)(R - Rt)/(Rramp - Rt) (Rt <= R <
 *   Rramp); Phi (R >= Rramp), with Plo 2.92 W, Phi 14.4 W, Rt 85, Rramp 90,
 * p_trust 0.1 W at Rnom 90 ohm; untrusted or implausible R -> Plo.
 *
 * Ramp error bound (RAMP_TOL, Q22 LSB) against the exact eq. 6.3 with the
 * ideal parameters, from ctl_rapid.h (R, Pmax) and ctl_rapid.c (design):
 *   Plo rounded to Q22                              0.5
 *   slope rounded to Q22 W/ohm: 0.5 LSB * (R - Rt) <= 0.5 * 5 ohm   2.5
 *   product rounded to Q22                          0.5
 *   Rt rounded to Q16 (85 is exact)                 0
 *   total 3.5 LSB.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "ctl_rapid.h"

#define PLO 2.92
#define PHI 14.4
#define RT 85.0
#define RRAMP 90.0
#define PTRUST 0.1
#define RNOM 90.0
#define RAMP_TOL 3.5 /* Q22 LSB, derived above */

static ctl_rapid_coef_t s_coef(void)
{
    ctl_rapid_coef_t c;
    assert_int_equal(ctl_rapid_design(&c, PLO, PHI, RT, RRAMP, PTRUST, RNOM), 0);
    return c;
}

static double s_exact_lsb(double r)
{
    double p;
    if (r < RT) {
        p = PLO;
    } else if (r < RRAMP) {
        p = PLO + (PHI - PLO) * (r - RT) / (RRAMP - RT);
    } else {
        p = PHI;
    }
    return p / LSB_Q22;
}

static void test_pmax_breakpoints_and_mid(void **state)
{
    (void)state;
    const ctl_rapid_coef_t c = s_coef();
    const int32_t plo = tq(PLO, 22), phi = tq(PHI, 22);
    const int32_t rt = tq(RT, 16), rr = tq(RRAMP, 16);
    /* Below Rt: Plo exactly; at Rt the ramp starts at Plo exactly. */
    assert_int_equal(ctl_rapid_pmax(&c, rt - 1), plo);
    assert_int_equal(ctl_rapid_pmax(&c, tq(81.4, 16)), plo); /* hot wire */
    assert_int_equal(ctl_rapid_pmax(&c, rt), plo);
    /* At and above Rramp: Phi exactly. */
    assert_int_equal(ctl_rapid_pmax(&c, rr), phi);
    assert_int_equal(ctl_rapid_pmax(&c, tq(94.0, 16)), phi); /* cold wire */
    /* Mid-ramp 87.5 ohm: (2.92 + 14.4) / 2 = 8.66 W. */
    ASSERT_NEAR(ctl_rapid_pmax(&c, tq(87.5, 16)), 8.66 / LSB_Q22, RAMP_TOL);
    ASSERT_NEAR(ctl_rapid_pmax(&c, tq(86.0, 16)), s_exact_lsb(86.0), RAMP_TOL);
    ASSERT_NEAR(ctl_rapid_pmax(&c, tq(89.0, 16)), s_exact_lsb(89.0), RAMP_TOL);
    /* Sweep across the whole ramp, every 1/64 ohm. */
    for (int32_t r = rt - 4096; r <= rr + 4096; r += 1024) {
        ASSERT_NEAR(ctl_rapid_pmax(&c, r), s_exact_lsb(fq(r, 16U)), RAMP_TOL);
    }
}

/* One Q16 LSB of R moves the ramp by slope * 2^-16 ohm =
 * 2.296 W/ohm * 2^-16 ohm = 3.5e-5 W = 147 Q22 LSB; plus RAMP_TOL. */
static void test_pmax_continuity(void **state)
{
    (void)state;
    const ctl_rapid_coef_t c = s_coef();
    const int32_t rt = tq(RT, 16), rr = tq(RRAMP, 16);
    const double step = (PHI - PLO) / (RRAMP - RT) * LSB_Q16 / LSB_Q22;
    ASSERT_NEAR(ctl_rapid_pmax(&c, rt + 1) - ctl_rapid_pmax(&c, rt), step, RAMP_TOL);
    ASSERT_NEAR(ctl_rapid_pmax(&c, rt) - ctl_rapid_pmax(&c, rt - 1), 0.0, 0.0);
    ASSERT_NEAR(ctl_rapid_pmax(&c, rr) - ctl_rapid_pmax(&c, rr - 1), step, RAMP_TOL);
    ASSERT_NEAR(ctl_rapid_pmax(&c, rr + 1) - ctl_rapid_pmax(&c, rr), 0.0, 0.0);
    /* Monotone non-decreasing in R over the trusted window. */
    int32_t prev = ctl_rapid_pmax(&c, tq(30.0, 16));
    for (int32_t r = tq(30.0, 16); r <= tq(300.0, 16); r += 97) {
        const int32_t p = ctl_rapid_pmax(&c, r);
        assert_true(p >= prev);
        prev = p;
    }
}

static void test_untrusted_current_gives_plo(void **state)
{
    (void)state;
    const ctl_rapid_coef_t c = s_coef();
    const int32_t plo = tq(PLO, 22), phi = tq(PHI, 22);
    /* Trust level: I = sqrt(0.1 W / 90 ohm) = 33.3 mA, Q24 rounded. */
    const int32_t it = tq(sqrt(PTRUST / RNOM), 24);
    ASSERT_NEAR(c.i_trust_q24, it, 0.0);
    /* A cold wire (94 ohm, would mean Phi) seen with a tiny current. */
    const int32_t i_lo = it - 1;
    const int32_t v = tq(94.0 * fq(i_lo, 24U), 16);
    assert_int_equal(ctl_rapid_resistance(&c, v, i_lo), -1);
    assert_int_equal(ctl_rapid_pmax(&c, ctl_rapid_resistance(&c, v, i_lo)), plo);
    assert_int_equal(ctl_rapid_resistance(&c, v, 0), -1);
    assert_int_equal(ctl_rapid_resistance(&c, v, -tq(0.2, 24)), -1);
    assert_int_equal(ctl_rapid_resistance(&c, tq(10.0, 16), tq(0.01, 24)), -1);
    assert_int_equal(ctl_rapid_pmax(&c, -1), plo);
    /* Right at the trust level the measurement is used. */
    const int32_t v2 = tq(94.0 * fq(it, 24U), 16);
    const int32_t r2 = ctl_rapid_resistance(&c, v2, it);
    assert_true(r2 > 0);
    assert_int_equal(ctl_rapid_pmax(&c, r2), phi);
}

static void test_implausible_r_gives_plo(void **state)
{
    (void)state;
    const ctl_rapid_coef_t c = s_coef();
    const int32_t plo = tq(PLO, 22), phi = tq(PHI, 22);
    /* Window: Rnom/4 .. 4 Rnom = 22.5 .. 360 ohm. */
    assert_int_equal(ctl_rapid_pmax(&c, tq(200.0, 16)), phi);
    assert_int_equal(ctl_rapid_pmax(&c, tq(360.0, 16)), phi);
    /* Open wire: R far above nominal must not license Phi. */
    assert_int_equal(ctl_rapid_pmax(&c, tq(360.0, 16) + 1), plo);
    assert_int_equal(ctl_rapid_pmax(&c, tq(1000.0, 16)), plo);
    assert_int_equal(ctl_rapid_pmax(&c, tq(30000.0, 16)), plo);
    assert_int_equal(ctl_rapid_pmax(&c, INT32_MAX), plo);
    /* Short: R far below nominal. */
    assert_int_equal(ctl_rapid_pmax(&c, tq(22.5, 16) - 1), plo);
    assert_int_equal(ctl_rapid_pmax(&c, 0), plo);
    assert_int_equal(ctl_rapid_pmax(&c, INT32_MIN), plo);
    /* Through the measurement: full-scale voltage with 0.18 A is 555 ohm
     * (open), negative voltage gives a negative R. */
    const int32_t i = tq(0.18, 24);
    assert_int_equal(ctl_rapid_pmax(&c, ctl_rapid_resistance(&c, tq(100.0, 16), i)), plo);
    assert_int_equal(ctl_rapid_pmax(&c, ctl_rapid_resistance(&c, tq(-17.0, 16), i)), plo);
    assert_int_equal(ctl_rapid_pmax(&c, ctl_rapid_resistance(&c, INT32_MAX, c.i_trust_q24)), plo);
}

/* R = V / I. Against the exact quotient of the Q16/Q24 inputs the result
 * is the rounded value: |err| <= 0.5 Q16 LSB. Against the physical R the
 * input quantisation adds R * (0.5 LSB_V / V + 0.5 LSB_I / I). */
static void test_resistance_accuracy(void **state)
{
    (void)state;
    const ctl_rapid_coef_t c = s_coef();
    const double rs[] = {81.4, 85.0, 87.5, 90.0, 94.0, 95.0, 120.0};
    const double is[] = {0.0334, 0.05, 0.18, 0.4, 0.8};
    for (size_t a = 0; a < sizeof rs / sizeof rs[0]; ++a) {
        for (size_t b = 0; b < sizeof is / sizeof is[0]; ++b) {
            const int32_t iq = tq(is[b], 24);
            const int32_t vq = tq(rs[a] * is[b], 16);
            const int32_t r = ctl_rapid_resistance(&c, vq, iq);
            const double exact_q = (double)vq * 16777216.0 / (double)iq;
            ASSERT_NEAR(r, exact_q, 0.5 + 1e-6);
            const double v = rs[a] * is[b];
            const double tol = 0.5 + rs[a] * (0.5 * LSB_Q16 / v + 0.5 * LSB_Q24 / is[b]) / LSB_Q16;
            ASSERT_NEAR(r, rs[a] / LSB_Q16, tol);
        }
    }
    /* The hot/cold decision is right through the full path. */
    const int32_t i = tq(0.18, 24);
    assert_int_equal(ctl_rapid_pmax(&c, ctl_rapid_resistance(&c, tq(0.18 * 95.0, 16), i)), tq(PHI, 22));
    assert_int_equal(ctl_rapid_pmax(&c, ctl_rapid_resistance(&c, tq(0.18 * 82.0, 16), i)), tq(PLO, 22));
}

/* ctl_rapid_resistance's 32-bit long division (V >= 0, 0 < I < 2^24) is
 * q_div_sym(V 2^24, I) exactly, the generic path (docs/firmware.md
 * "ISR cost"): random V over the whole int32 range and I over [1, 2^24),
 * exhaustive near-tie and saturation cases (R just below / at / above
 * 2^31 - 1, first quotient 127 / 128), and the cases that still take
 * q_div_sym (V < 0, I >= 2^24). i_trust 1 so every I >= 1 is trusted. */
static void test_resistance_fast_division(void **state)
{
    (void)state;
    ctl_rapid_coef_t c = s_coef();
    c.i_trust_q24 = 1;
    uint64_t seed = 0x5eed0123abcdef01ULL;
    for (int k = 0; k < 300000; ++k) {
        const int32_t v = (int32_t)(tu_rand(&seed) >> (33U + (unsigned)(tu_rand(&seed) % 31U)));
        const int32_t i = 1 + (int32_t)(tu_rand(&seed) >> (40U + (unsigned)(tu_rand(&seed) % 24U)));
        const int32_t want = q_div_sym((int64_t)v * ((int64_t)1 << 24), i);
        if (ctl_rapid_resistance(&c, v, i) != want) {
            print_error("v=%d i=%d want %d\n", (int)v, (int)i, (int)want);
            fail();
        }
    }
    /* Ties and saturation: V = q I / 2^24 + small offsets for quotients
     * around 2^31 and around ties (I odd, V I-multiples). */
    const int32_t is[] = {1, 2, 3, 255, 256, 257, 65535, 65536, 0xFFFFFF, 0x800001};
    for (size_t b = 0; b < sizeof is / sizeof is[0]; ++b) {
        const int32_t i = is[b];
        for (int32_t dv = -300; dv <= 300; ++dv) {
            const int64_t base[] = {(int64_t)127 * i, (int64_t)128 * i, (int64_t)i / 2, 0, INT32_MAX};
            for (size_t m = 0; m < sizeof base / sizeof base[0]; ++m) {
                const int64_t v64 = base[m] + dv;
                if (v64 < 0 || v64 > INT32_MAX) {
                    continue;
                }
                const int32_t v = (int32_t)v64;
                assert_int_equal(ctl_rapid_resistance(&c, v, i),
                                 q_div_sym((int64_t)v * ((int64_t)1 << 24), i));
            }
        }
    }
    assert_int_equal(ctl_rapid_resistance(&c, INT32_MAX, 1), INT32_MAX);
    assert_int_equal(ctl_rapid_resistance(&c, -tq(3.0, 16), tq(0.2, 24)),
                     q_div_sym(-(int64_t)tq(3.0, 16) * ((int64_t)1 << 24), tq(0.2, 24)));
    assert_int_equal(ctl_rapid_resistance(&c, tq(3.0, 16), 1 << 24),
                     q_div_sym((int64_t)tq(3.0, 16) * ((int64_t)1 << 24), 1 << 24));
}

/* ctl_rapid_recip, the reciprocal behind the tick's R = V / I: for every
 * divisor d in [2^23, 2^24), x = 2^32 + m satisfies 0 < 2^56 / d - x < 1.15
 * (the bound derived in ctl_rapid.h; the caller needs < 2). In integers:
 * 0 < 2^56 - d x < 1.15 d. d x < 2^57, so it fits uint64. */
static void test_resistance_recip_every_divisor(void **state)
{
    (void)state;
    uint64_t worst = 0U; /* max (2^56 - d x) * 2^20 / d, for the message */
    for (uint32_t d = 1U << 23; d < (1U << 24); ++d) {
        const uint32_t m = ctl_rapid_recip(d);
        const uint64_t dx = ((uint64_t)d << 32) + ((uint64_t)d * m);
        if (dx >= ((uint64_t)1 << 56)) {
            print_error("d=%u: x = 2^32 + %u >= 2^56 / d\n", (unsigned)d, (unsigned)m);
            fail();
        }
        const uint64_t err = ((uint64_t)1 << 56) - dx;
        if ((err * 20U) >= ((uint64_t)d * 23U)) {
            print_error("d=%u: 2^56/d - x = %.4f >= 1.15\n", (unsigned)d, (double)err / d);
            fail();
        }
        const uint64_t e = (err << 20) / d;
        worst = (e > worst) ? e : worst;
    }
    print_message("ctl_rapid_recip: max 2^56/d - x = %.4f\n", (double)worst / 1048576.0);
}

/* One (V, I) against q_div_sym; counts the calls for the message. */
static unsigned long s_n_checked;

static void s_check_r(const ctl_rapid_coef_t *c, int64_t v64, int32_t i)
{
    if ((v64 < 0) || (v64 > INT32_MAX)) {
        return;
    }
    const int32_t v = (int32_t)v64;
    const int32_t want = q_div_sym((int64_t)v * ((int64_t)1 << 24), i);
    const int32_t got = ctl_rapid_resistance(c, v, i);
    ++s_n_checked;
    if (got != want) {
        print_error("ctl_rapid_resistance(v=%d, i=%d) = %d, q_div_sym %d\n", (int)v, (int)i,
                    (int)got, (int)want);
        fail();
    }
}

/* V just below and just above a tie for I: V 2^24 mod I nearest I / 2 from
 * either side. An exact tie (2 V 2^24 = (2k + 1) I) is impossible for
 * I < 2^24 (I has at most 23 factors of 2, V 2^25 at least 25), so these
 * are the closest cases to one. With I = 2^t o (o odd, o > 1) the
 * remainders are 2^t j for j = (o - 1)/2 and (o + 1)/2: V 2^(24-t) = j
 * mod o, V = j 2^-(24-t) mod o, then V plus multiples of o: the smallest
 * and the largest below 128 I (the saturation edge). */
static void s_check_near_ties(const ctl_rapid_coef_t *c, int32_t i)
{
    unsigned t = 0U;
    uint32_t o = (uint32_t)i;
    while ((o & 1U) == 0U) {
        o >>= 1;
        ++t;
    }
    if (o == 1U) {
        return; /* a power of two divides V 2^24: remainder 0 */
    }
    for (uint32_t j = (o - 1U) / 2U; j <= (o + 1U) / 2U; ++j) {
        uint32_t x = j; /* x = j 2^-(24 - t) mod o, halving mod o */
        for (unsigned k = t; k < 24U; ++k) {
            x = ((x & 1U) == 0U) ? (x >> 1) : (uint32_t)(((uint64_t)x + o) >> 1);
        }
        const int64_t lim = (int64_t)128 * i; /* first saturated V */
        const int64_t vs[] = {x, x + (int64_t)o, x + (lim - 1 - x) / (int64_t)o * (int64_t)o};
        for (size_t n = 0; n < sizeof vs / sizeof vs[0]; ++n) {
            const int64_t rem = (vs[n] * ((int64_t)1 << 24)) % i;
            assert_int_equal(rem, (int64_t)j << t); /* the construction */
            s_check_r(c, vs[n], i);
        }
    }
}

/* Every V class for one I: 0 and small, around I, the saturation edge
 * 128 I (R crosses 2^31 there), INT32_MAX, near ties, two random V. */
static void s_check_i(const ctl_rapid_coef_t *c, int32_t i, uint64_t *seed)
{
    const int64_t lim = (int64_t)128 * i;
    const int64_t vs[] = {0, 1, 2, (int64_t)i - 1, i, (int64_t)i + 1, (int64_t)127 * i,
                          lim - 2, lim - 1, lim, lim + 1, INT32_MAX};
    for (size_t n = 0; n < sizeof vs / sizeof vs[0]; ++n) {
        s_check_r(c, vs[n], i);
    }
    s_check_near_ties(c, i);
    const uint64_t top = (lim < INT32_MAX) ? (uint64_t)lim : (uint64_t)INT32_MAX;
    s_check_r(c, (int64_t)(tu_rand(seed) % top), i);
    s_check_r(c, (int64_t)(tu_rand(seed) % top), i);
}

/* The reciprocal path of ctl_rapid_resistance against q_div_sym: every
 * I up to 4096, then I up to 2^24 with a stride of 37 (from below i_trust), all
 * powers of two and +-1 around them (2^24 and above take the slow path),
 * the seed table's bucket edges (d = (256 + j) 2^15 + {-1, 0, 1}) at
 * several scales of I; and 3 million random pairs (V over [0, 128 I) and
 * over the whole int32 range, I log-uniform in [1, 2^25)). i_trust 1. */
static void test_resistance_reciprocal(void **state)
{
    (void)state;
    ctl_rapid_coef_t c = s_coef();
    c.i_trust_q24 = 1;
    uint64_t seed = 0x0123456789abcdefULL;
    s_n_checked = 0U;
    for (int32_t i = 1; i <= 4096; ++i) {
        s_check_i(&c, i, &seed);
    }
    for (int32_t i = 4097; i < 0x01000000; i += 37) {
        s_check_i(&c, i, &seed);
    }
    for (unsigned k = 0U; k <= 25U; ++k) {
        const int32_t p = (int32_t)1 << k;
        s_check_i(&c, p, &seed);
        s_check_i(&c, p + 1, &seed);
        if (p > 1) {
            s_check_i(&c, p - 1, &seed);
        }
    }
    for (unsigned k = 0U; k <= 15U; k += 5U) {
        for (int32_t j = 0; j <= 256; ++j) {
            const int32_t e = (256 + j) << (15U - k);
            s_check_i(&c, e - 1, &seed);
            s_check_i(&c, e, &seed);
            s_check_i(&c, e + 1, &seed);
        }
    }
    const unsigned long structured = s_n_checked;
    for (int n = 0; n < 3000000; ++n) {
        const uint64_t a = tu_rand(&seed);
        const int32_t i = 1 + (int32_t)((a >> 39) >> (a % 25U)); /* [1, 2^25) */
        const uint64_t b = tu_rand(&seed);
        int64_t v;
        if ((b & 1U) != 0U) {
            v = (int64_t)((b >> 1) % ((uint64_t)128 * (uint64_t)i));
        } else {
            v = (int64_t)(int32_t)(uint32_t)(b >> 32);
        }
        if (v < 0) {
            const int32_t want = q_div_sym(v * ((int64_t)1 << 24), i);
            assert_int_equal(ctl_rapid_resistance(&c, (int32_t)v, i), want);
        } else {
            s_check_r(&c, v, i);
        }
    }
    print_message("ctl_rapid_resistance: %lu structured + 3000000 random pairs equal to q_div_sym\n",
                  structured);
}

/* The slow path alone is q_div_sym for any input, including the fast
 * path's range (it is correct on its own, not only where it is called). */
static void test_resistance_slow(void **state)
{
    (void)state;
    const int32_t is[] = {INT32_MIN, -0x01000000, -1, 0, 1, 3, 0x7FFF, 0xFFFFFF, 0x01000000,
                          0x01000001, INT32_MAX};
    const int32_t vs[] = {INT32_MIN, -1, 0, 1, 0x10000, 0x7FFFFF, 0x7FFFFFFF};
    for (size_t b = 0; b < sizeof is / sizeof is[0]; ++b) {
        for (size_t a = 0; a < sizeof vs / sizeof vs[0]; ++a) {
            const int32_t want = q_div_sym((int64_t)vs[a] * ((int64_t)1 << 24), is[b]);
            assert_int_equal(ctl_rapid_resistance_slow(vs[a], is[b]), want);
            if ((is[b] > 0) && (is[b] < 0x00800000)) {
                const int32_t v = 128 * is[b];
                assert_int_equal(ctl_rapid_resistance_slow(v - 1, is[b]),
                                 q_div_sym((int64_t)(v - 1) * ((int64_t)1 << 24), is[b]));
                assert_int_equal(ctl_rapid_resistance_slow(v, is[b]), INT32_MAX);
            }
        }
    }
}

static void test_design_rejects(void **state)
{
    (void)state;
    ctl_rapid_coef_t c;
    assert_int_equal(ctl_rapid_design(&c, PLO, PHI, 90.0, 90.0, PTRUST, RNOM), -1);
    assert_int_equal(ctl_rapid_design(&c, PLO, PHI, 95.0, 90.0, PTRUST, RNOM), -1);
    assert_int_equal(ctl_rapid_design(&c, 15.0, PHI, RT, RRAMP, PTRUST, RNOM), -1);
    assert_int_equal(ctl_rapid_design(&c, -1.0, PHI, RT, RRAMP, PTRUST, RNOM), -1);
    assert_int_equal(ctl_rapid_design(&c, PLO, PHI, RT, RRAMP, PTRUST, 0.0), -1);
    assert_int_equal(ctl_rapid_design(&c, PLO, NAN, RT, RRAMP, PTRUST, RNOM), -1);
    /* Phi == Plo turns rapid heating off: Plo everywhere. */
    assert_int_equal(ctl_rapid_design(&c, PLO, PLO, RT, RRAMP, PTRUST, RNOM), 0);
    assert_int_equal(ctl_rapid_pmax(&c, tq(87.5, 16)), tq(PLO, 22));
    assert_int_equal(ctl_rapid_pmax(&c, tq(95.0, 16)), tq(PLO, 22));
}

/* Regression test for a bug found and fixed (was: ctl_rapid.c ctl_rapid_design, slope_q22 = lround(...) with no range
 * check): a steep ramp that the parameter ranges allow (Plo 0, Phi 57.6 W,
 * Rt 85, Rramp 85.1 ohm: 576 W/ohm = 2.4e9 in Q22 > INT32_MAX) wraps the
 * slope to a negative int32, so mid-ramp Pmax comes out negative
 * (about -22 W) instead of 28.8 W. The design must either reject the set or
 * compute the ramp correctly. Expected: eq. 6.3 at the Q16 R actually
 * passed, 576 W/ohm * (R - 85); tolerance: slope rounding 0.5 LSB * 0.05
 * ohm + product rounding 0.5 LSB -> 0.525, rounded up to 1 LSB. */
static void test_design_steep_ramp(void **state)
{
    (void)state;
    ctl_rapid_coef_t c;
    if (ctl_rapid_design(&c, 0.0, 57.6, 85.0, 85.1, PTRUST, RNOM) != 0) {
        return; /* rejecting the set is also correct */
    }
    const int32_t r = tq(85.05, 16);
    const int32_t p = ctl_rapid_pmax(&c, r);
    ASSERT_NEAR(p, 57.6 / 0.1 * (fq(r, 16U) - 85.0) / LSB_Q22, 1.0);
    assert_true(p >= 0);
}

/* ctl_rapid_pmax's ramp with Plo and the rounding in the accumulator
 * (plo_acc_q38) against the form it replaced, q_min(q_add(Plo,
 * q_mul_pos(R - Rt, slope, 16)), Phi), bit for bit: designs at the corners
 * of the ranges ctl_rapid_design accepts (Plo 0 to 57.6 W, Phi up to
 * 499 W, Rt 1 to 999 ohm, Rramp up to 29 999 ohm, a slope below 511 W/ohm
 * or the set is refused), Rnom chosen so that the plausible window
 * [Rnom / 4, 4 Rnom] holds the ramp where it can; for each, every R at
 * both ends of the ramp, then 20 000 random R from below Rt to above
 * Rramp. */
static int32_t s_pmax_q_add(const ctl_rapid_coef_t *c, int32_t r_q16)
{
    if (r_q16 < c->r_floor_q16 || r_q16 > c->r_hi_q16) {
        return c->plo_q22;
    }
    if (r_q16 >= c->rramp_q16) {
        return c->phi_q22;
    }
    const int32_t ramp = q_mul_pos(r_q16 - c->rt_q16, c->slope_q22, 16U);
    return q_min(q_add(c->plo_q22, ramp), c->phi_q22);
}

static void test_pmax_equals_q_add_form(void **state)
{
    (void)state;
    const double plos[] = {0.0, 2.92, 57.6};
    const double phis[] = {0.0, 14.4, 57.6, 499.0};
    const double rts[] = {1.0, 85.0, 999.0};
    const double spans[] = {0.2, 5.0, 999.0, 29000.0};
    uint64_t seed = 0x94D049BB133111EBULL;
    unsigned designs = 0U;
    for (size_t a = 0; a < sizeof plos / sizeof plos[0]; ++a) {
        for (size_t b = 0; b < sizeof phis / sizeof phis[0]; ++b) {
            for (size_t t = 0; t < sizeof rts / sizeof rts[0]; ++t) {
                for (size_t w = 0; w < sizeof spans / sizeof spans[0]; ++w) {
                    const double rramp = rts[t] + spans[w];
                    const double rnom = fmin(4.0 * rts[t], 8000.0);
                    ctl_rapid_coef_t c;
                    if (rramp >= 30000.0 ||
                        ctl_rapid_design(&c, plos[a], phis[b], rts[t], rramp, PTRUST, rnom) != 0) {
                        continue;
                    }
                    ++designs;
                    for (int32_t k = -300; k <= 300; ++k) {
                        const int32_t r0 = c.rt_q16 + k;
                        const int32_t r1 = c.rramp_q16 + k;
                        assert_int_equal(ctl_rapid_pmax(&c, r0), s_pmax_q_add(&c, r0));
                        assert_int_equal(ctl_rapid_pmax(&c, r1), s_pmax_q_add(&c, r1));
                    }
                    const uint64_t lo = (uint64_t)c.rt_q16 - 1000U;
                    const uint64_t n = (uint64_t)(c.rramp_q16 - c.rt_q16) + 2001U;
                    for (unsigned i = 0U; i < 20000U; ++i) {
                        const int32_t r = (int32_t)(lo + (tu_rand(&seed) % n));
                        assert_int_equal(ctl_rapid_pmax(&c, r), s_pmax_q_add(&c, r));
                    }
                }
            }
        }
    }
    print_message("ctl_rapid_pmax: %u designs equal to the q_add form\n", designs);
    assert_true(designs >= 40U);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pmax_breakpoints_and_mid),
        cmocka_unit_test(test_pmax_continuity),
        cmocka_unit_test(test_pmax_equals_q_add_form),
        cmocka_unit_test(test_untrusted_current_gives_plo),
        cmocka_unit_test(test_implausible_r_gives_plo),
        cmocka_unit_test(test_resistance_accuracy),
        cmocka_unit_test(test_resistance_fast_division),
        cmocka_unit_test(test_resistance_recip_every_divisor),
        cmocka_unit_test(test_resistance_reciprocal),
        cmocka_unit_test(test_resistance_slow),
        cmocka_unit_test(test_design_rejects),
        cmocka_unit_test(test_design_steep_ramp),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
