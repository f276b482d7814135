/* Fixed-point helpers for the control core.
 *
 * Conventions (used everywhere in firmware/core):
 *  - Names are <quantity>_q<N>: an integer holding the value times 2^N,
 *    in the unit its quantity implies (f, fm, fraw: N; p, pmax: W; r:
 *    ohm; v: V; i: A; theta: degrees; ref: N, degrees or W by mode,
 *    ctl_io.h) and that its declaration's comment states; a unit appears
 *    in the name only where the quantity is a ratio, <a>_per_<b>_q<N>
 *    (deg_per_count_q30, code2_per_w_q16, a_per_code_q32). Signals are
 *    int32_t; phases uint32_t Q32 fractions of a cycle (ph_q32,
 *    ctl_wave.h); accumulators 64-bit (plo_acc_q38).
 *  - Formats (ctl_io.h tlm_snapshot_t, ctl_cal.h): force, power and angle
 *    Q22 (N, W, degrees: range +-512, step 2^-22 = 0.24e-6), resistance
 *    Q16 ohm, voltage Q16 V, current Q24 A; coefficients take the format
 *    their range allows (gains Q16..Q38, ratios <= 1 Q30).
 *  - The int32 operations saturate instead of wrapping, so an out-of-range
 *    result clips instead of flipping sign (and no signed overflow, no
 *    UB): q_sat32, q_add, q_sub, q_neg, q_mul, q_div_sym. q_add64 and
 *    q_lshift64 saturate in int64. Unsaturated: q_rshift64_sym (its result
 *    always fits) and, by a bound the caller proves from its formats,
 *    q_rshift64_half_up_fast, q_rshift64_sym_fast, q_mul64_sym, q_mul_pos.
 *  - Rounding is to nearest, |err| <= 0.5 LSB, with two tie rules:
 *    symmetric, ties away from zero (round(-x) = -round(x), no bias
 *    between signs): q_rshift64_sym, q_rshift64_sym_fast, q_mul64_sym, q_mul,
 *    q_div_sym; half up, ties towards +infinity (one add and a shift, no
 *    sign test): q_rshift64_half_up_fast (the PID's P and D terms,
 *    ctl_pid.h) and q_mul_pos (operands >= 0, so the same values as
 *    symmetric). q_isqrt32 rounds down (floor).
 */
#ifndef SMA_Q_H
#define SMA_Q_H

#include <stdint.h>

#define Q_ONE(n) ((int64_t)1 << (n))

/* Cortex-M4 (DSP extension): QADD / QSUB are the saturating 32-bit sum and
 * difference in one instruction, the same values as the portable forms
 * below (the QEMU harness checks the target's outputs against the host's
 * bit for bit; docs/firmware.md, "ISR cost"). */
#if defined(__ARM_FEATURE_DSP) && (__ARM_FEATURE_DSP == 1)
#include <arm_acle.h>
#define Q_HAVE_QADD 1
#endif

/* x clipped to int32. x fits iff its high word is the sign extension of
 * its low word; otherwise the sign of x (its high word's top bit) picks
 * INT32_MAX or INT32_MIN (0x7FFFFFFF ^ 0xFFFFFFFF). Branch-free: a compare
 * with a shifted operand and two conditional instructions (two 64-bit
 * range tests would take two compare pairs and a branch). Unsigned words
 * throughout: no shift of a negative
 * value. */
static inline int32_t q_sat32(int64_t x)
{
    const uint64_t ux = (uint64_t)x;
    const uint32_t lo = (uint32_t)ux;
    const uint32_t hi = (uint32_t)(ux >> 32U);
    const uint32_t lo_sign = 0U - (lo >> 31U);
    if (hi != lo_sign) {
        const uint32_t clipped = 0x7FFFFFFFU ^ (0U - (hi >> 31U));
        return (int32_t)clipped;
    }
    return (int32_t)lo;
}

static inline int32_t q_add(int32_t a, int32_t b)
{
#ifdef Q_HAVE_QADD
    return __qadd(a, b);
#else
    return q_sat32((int64_t)a + (int64_t)b);
#endif
}

static inline int32_t q_sub(int32_t a, int32_t b)
{
#ifdef Q_HAVE_QADD
    return __qsub(a, b);
#else
    return q_sat32((int64_t)a - (int64_t)b);
#endif
}

static inline int32_t q_neg(int32_t a)
{
#ifdef Q_HAVE_QADD
    return __qsub(0, a);
#else
    return q_sat32(-(int64_t)a);
#endif
}

/* Symmetric rounding right shift of a 64-bit value (sh in 1..62): rounds
 * to nearest, ties away from zero, exact over the whole int64 range. The
 * magnitude is taken as uint64 (|INT64_MIN| = 2^63 fits), and the half-LSB
 * is added as the bit below the cut, so nothing can overflow. */
static inline int64_t q_rshift64_sym(int64_t x, unsigned sh)
{
    const uint64_t mag = (x < 0) ? (uint64_t)(-(x + 1)) + 1U : (uint64_t)x;
    const uint64_t r = (mag >> sh) + ((mag >> (sh - 1U)) & 1U);
    return (x < 0) ? -(int64_t)r : (int64_t)r;
}

/* Round-half-up right shift, floor((x + 2^(sh-1)) / 2^sh): a tie goes
 * towards +infinity (-1.5 -> -1), unlike q_rshift64_sym's (-1.5 -> -2). For
 * sh in 1..62 and x <= INT64_MAX - 2^(sh-1),
 * a precondition the caller proves from its Q formats: branch-free and
 * without shifting a negative number, by biasing x into the unsigned range
 * (x + 2^63 is exact modulo 2^64 for every int64 x). */
static inline int64_t q_rshift64_half_up_fast(int64_t x, unsigned sh)
{
    const uint64_t bias = (uint64_t)1 << 63; /* a multiple of 2^sh */
    const uint64_t u = (uint64_t)x + bias + ((uint64_t)1 << (sh - 1U));
    return (int64_t)(u >> sh) - (int64_t)(bias >> sh);
}

/* q_rshift64_sym's value (round to nearest, ties away from zero) for
 * x <= INT64_MAX - 2^(sh-1), a precondition the caller proves from its Q
 * formats (sh in 1..62). With h = 2^(sh-1): round(x / 2^sh) =
 * floor((x + h - [x < 0]) / 2^sh) (for x = -y < 0: floor((h - 1 - y) /
 * 2^sh) = -floor((y + h) / 2^sh), as 2^sh - h = h); the floor is taken on
 * x + 2^63, exact modulo 2^64 (as q_rshift64_half_up_fast), so no
 * negative number is shifted. Branch-free: the PID's 64-bit terms
 * (docs/firmware.md). */
static inline int64_t q_rshift64_sym_fast(int64_t x, unsigned sh)
{
    const uint64_t ux = (uint64_t)x;
    const uint64_t bias = (uint64_t)1 << 63; /* a multiple of 2^sh */
    const unsigned sh_half = sh - 1U;
    const uint64_t half = (uint64_t)1 << sh_half;
    const uint64_t neg = ux >> 63; /* [x < 0] */
    const uint64_t u = ux + bias + half - neg;
    const uint64_t floor_biased = u >> sh;
    const uint64_t bias_out = bias >> sh;
    return (int64_t)floor_biased - (int64_t)bias_out;
}

/* q_rshift64_sym_fast(a b, sh) for int32 a, b (sh in 1..32), unsaturated.
 * The same floor((x + h - [x < 0]) / 2^sh) on x + 2^63, with [x < 0] read
 * off the factors' signs, (a ^ b) < 0: for a product of zero that may be
 * 1, and floor((h - 1) / 2^sh) is 0 all the same. So the whole offset
 * 2^63 + h - [x < 0] (its low word h - [x < 0] >= 0, no borrow) is the
 * accumulator's start and the product is formed once, by one SMLAL (the
 * form through q_rshift64_sym_fast multiplies twice to learn the sign).
 * |a b| <= 2^62: the biased sum
 * cannot wrap. */
static inline int64_t q_mul64_sym(int32_t a, int32_t b, unsigned sh)
{
    const uint32_t neg = ((uint32_t)a ^ (uint32_t)b) >> 31U;
    const uint32_t lo_init = ((uint32_t)1 << (sh - 1U)) - neg;
    const uint64_t bias = (uint64_t)1 << 63U; /* a multiple of 2^sh */
    const uint64_t init = bias | (uint64_t)lo_init;
    const int64_t p = (int64_t)a * (int64_t)b;
    const uint64_t u = init + (uint64_t)p;
    const uint64_t floor_biased = u >> sh;
    const uint64_t bias_out = bias >> sh;
    return (int64_t)floor_biased - (int64_t)bias_out;
}

/* a (Qa) * b (Qb) -> Q(a+b-sh), rounded (ties away from zero), saturated
 * (sh in 0..62; q_mul64_sym up to 32, where its half-LSB is a word). */
static inline int32_t q_mul(int32_t a, int32_t b, unsigned sh)
{
    const int64_t p = (int64_t)a * (int64_t)b;
    return q_sat32((sh == 0U) ? p : ((sh <= 32U) ? q_mul64_sym(a, b, sh) : q_rshift64_sym_fast(p, sh)));
}

/* q_mul's value for a >= 0, b >= 0 with a b < 2^62 and a result below
 * 2^31, which the caller proves from its formats (sh in 1..31): for a
 * non-negative product ties away from zero is half up, and nothing needs
 * saturating, so this is one UMULL, one 64-bit add and the shift. */
static inline int32_t q_mul_pos(int32_t a, int32_t b, unsigned sh)
{
    const uint64_t ua = (uint32_t)a;
    const uint64_t ub = (uint32_t)b;
    const uint64_t one = (uint64_t)1 << sh;
    const uint64_t r = ((ua * ub) + (one >> 1U)) >> sh;
    return (int32_t)r;
}

/* 64-bit saturating add, for accumulators. */
static inline int64_t q_add64(int64_t a, int64_t b)
{
    if (b > 0 && a > INT64_MAX - b) {
        return INT64_MAX;
    }
    if (b < 0 && a < INT64_MIN - b) {
        return INT64_MIN;
    }
    return a + b;
}

static inline int32_t q_min(int32_t a, int32_t b)
{
    return a < b ? a : b;
}

static inline int32_t q_max(int32_t a, int32_t b)
{
    return a > b ? a : b;
}

/* x clipped to [lo, hi]; requires lo <= hi (every caller's bounds are
 * ordered: a ceiling >= 0 = Plo's lower limit, ctl_rapid_design). As
 * max-then-min it is two compares with conditional moves and no branch;
 * with lo > hi it would give hi. */
static inline int32_t q_clamp(int32_t x, int32_t lo, int32_t hi)
{
    const int32_t above_lo = (x > lo) ? x : lo;
    return (above_lo < hi) ? above_lo : hi;
}

static inline int64_t q_min64(int64_t a, int64_t b)
{
    return (a < b) ? a : b;
}

static inline int64_t q_max64(int64_t a, int64_t b)
{
    return (a > b) ? a : b;
}

static inline int64_t q_clamp64(int64_t x, int64_t lo, int64_t hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* Saturating int64 left shift (sh < 63): x * 2^sh clipped to int64. */
static inline int64_t q_lshift64(int64_t x, unsigned sh)
{
    const int64_t lim = INT64_MAX >> sh;
    if (x > lim) {
        return INT64_MAX;
    }
    if (x < -lim) {
        return -INT64_MAX;
    }
    return x * ((int64_t)1 << sh);
}

/* Integer square root without a division: floor(sqrt(x)). With x
 * normalised to xn = x * 4^k in [2^30, 2^32) (floor(sqrt(x)) =
 * floor(sqrt(xn)) >> k), u = xn / 2^24 lies in [64, 256) and sqrt(xn) =
 * 2^12 sqrt(u). A 193-entry table of 2^16 sqrt(i + 64) (the root in Q4,
 * rounded) is interpolated linearly at u, and one exact correction makes
 * the result exact:
 *  - the chord of the concave sqrt lies below it by at most
 *    h^2 max|f''| / 8 = 2^16 / (4 * 64^1.5) / 8 = 4 Q4 units (h = 1 in u);
 *    the rounded entries move it by at most 0.5; the fraction cut to 16
 *    bits and the product's floor take up to 0.06 + 1 more; minus the 1
 *    below: v in [16 sqrt(xn) - 6.6, 16 sqrt(xn) - 0.5], so
 *    y = v / 16 rounded down is floor(sqrt(xn)) or one less;
 *  - y + 1 when (y + 1)^2 <= xn, i.e. y (y + 2) < xn: exact.
 * y is non-decreasing in xn (d >= 0 inside an interval, and the last value
 * of interval i is at most T[i + 1] - 1, the first of the next), so
 * checking y at xn = m^2 and (m + 1)^2 - 1 for every root m checks every
 * xn (tests/core/test_q.c, every perfect square and its neighbours). d <
 * 2^12 and the fraction < 2^16: the product fits 32 bits. Cost: two table
 * loads, a multiply and a 64-bit compare instead of a UDIV (12 cycles at
 * the cost model's bound, docs/firmware.md "ISR cost") and a loop;
 * inline, as the tick takes two. */
static inline uint32_t q_isqrt32(uint32_t x)
{
    /* round(2^16 sqrt(i + 64)) for i = 0..192 (2^20 at the end), generated
     * with Python's decimal module at 50 digits. */
    static const uint32_t root_q4[193] = {
        524288, 528368, 532417, 536435, 540424, 544383, 548314, 552216, 556091, 559940,
        563762, 567558, 571330, 575076, 578798, 582497, 586172, 589824, 593454, 597061,
        600647, 604212, 607756, 611279, 614782, 618265, 621729, 625174, 628599, 632006,
        635395, 638766, 642119, 645455, 648773, 652075, 655360, 658629, 661881, 665118,
        668339, 671544, 674734, 677910, 681070, 684216, 687347, 690465, 693568, 696657,
        699733, 702795, 705844, 708880, 711903, 714913, 717911, 720896, 723869, 726829,
        729778, 732715, 735640, 738553, 741455, 744346, 747225, 750094, 752951, 755798,
        758634, 761460, 764275, 767079, 769874, 772658, 775432, 778197, 780952, 783697,
        786432, 789158, 791875, 794582, 797280, 799969, 802649, 805320, 807982, 810636,
        813280, 815917, 818544, 821164, 823775, 826378, 828972, 831559, 834137, 836708,
        839270, 841825, 844372, 846912, 849444, 851968, 854485, 856994, 859497, 861991,
        864479, 866960, 869433, 871900, 874359, 876812, 879258, 881697, 884129, 886555,
        888974, 891386, 893792, 896191, 898584, 900971, 903351, 905726, 908093, 910455,
        912811, 915160, 917504, 919842, 922173, 924499, 926819, 929133, 931442, 933744,
        936041, 938333, 940619, 942899, 945174, 947443, 949707, 951965, 954219, 956466,
        958709, 960946, 963179, 965406, 967627, 969844, 972056, 974263, 976464, 978661,
        980853, 983040, 985222, 987399, 989572, 991740, 993903, 996061, 998215, 1000364,
        1002508, 1004648, 1006783, 1008914, 1011040, 1013162, 1015279, 1017392, 1019501, 1021605,
        1023705, 1025801, 1027892, 1029979, 1032062, 1034141, 1036215, 1038286, 1040352, 1042414,
        1044472, 1046526, 1048576
    };

    uint32_t r = 0U;
    if (x != 0U) {
        const unsigned k = (unsigned)__builtin_clz(x) >> 1; /* xn >= 2^30 */
        const uint32_t xn = x << (2U * k);
        const uint32_t i = (xn >> 24) - 64U;
        const uint32_t d = root_q4[i + 1U] - root_q4[i];
        const uint32_t v = (root_q4[i] + ((d * ((xn & 0x00FFFFFFU) >> 8)) >> 16)) - 1U;
        uint32_t y = v >> 4;
        /* (y + 1)^2 <= xn as y (y + 2) < xn: the same integers less 1,
         * and y < 2^16 (v < 16 sqrt(xn) < 2^20), so y (y + 2) <=
         * 2^32 - 1 is a 32-bit product (one MUL and a compare, where
         * (y + 1)^2 took a UMULL and a 64-bit compare). */
        if ((y * (y + 2U)) < xn) {
            ++y;
        }
        r = y >> k;
    }
    return r;
}

/* Division a / b of 64-bit values rounded to nearest, ties away from zero
 * (symmetric, as q_rshift64_sym), saturated to int32; b == 0 gives
 * the saturated sign of a (callers treat that as "no measurement").
 * |b| < 2^24 and |a| < 2^56 (the tick's R = V / I) take four 32-bit UDIVs;
 * anything else the 64-bit library division. */
int32_t q_div_sym(int64_t a, int64_t b);

#endif
