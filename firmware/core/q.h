/* Fixed-point helpers for the control core.
 *
 * Conventions (used everywhere in firmware/core):
 *  - A signal named x_<unit>_q<N> is an int32_t holding x * 2^N in <unit>.
 *    Common formats: force and power Q22 (range +-512, step 0.24 micro),
 *    resistance Q16 ohm, voltage Q16 V, current Q24 A, angle Q16 degrees.
 *  - Every operation saturates to the int32 range instead of wrapping, so an
 *    out-of-range intermediate clips instead of flipping sign (no UB either).
 *  - Right shifts round to nearest, ties away from zero (symmetric), so the
 *    rounding error has zero mean for signed signals: |err| <= 0.5 LSB.
 */
#ifndef SMA_Q_H
#define SMA_Q_H

#include <stdint.h>

#define Q_ONE(n) ((int64_t)1 << (n))

/* Cortex-M4 (DSP extension): QADD / QSUB are the saturating 32-bit sum and
 * difference in one instruction, the same values as the portable forms
 * below (the QEMU harness checks the target's outputs against the host's
 * bit for bit; docs/firmware.md, ISR cost round 3). */
#if defined(__ARM_FEATURE_DSP) && (__ARM_FEATURE_DSP == 1)
#include <arm_acle.h>
#define Q_HAVE_QADD 1
#endif

static inline int32_t q_sat32(int64_t x)
{
    if (x > INT32_MAX) {
        return INT32_MAX;
    }
    if (x < INT32_MIN) {
        return INT32_MIN;
    }
    return (int32_t)x;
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
static inline int64_t q_rshift64(int64_t x, unsigned sh)
{
    const uint64_t mag = (x < 0) ? (uint64_t)(-(x + 1)) + 1U : (uint64_t)x;
    const uint64_t r = (mag >> sh) + ((mag >> (sh - 1U)) & 1U);
    return (x < 0) ? -(int64_t)r : (int64_t)r;
}

/* Round-half-up right shift (sh in 1..62) for x <= INT64_MAX - 2^(sh-1),
 * a precondition the caller proves from its Q formats: branch-free and
 * without shifting a negative number, by biasing x into the unsigned range
 * (x + 2^63 is exact modulo 2^64 for every int64 x). */
static inline int64_t q_rshift64_fast(int64_t x, unsigned sh)
{
    const uint64_t bias = (uint64_t)1 << 63; /* a multiple of 2^sh */
    const uint64_t u = (uint64_t)x + bias + ((uint64_t)1 << (sh - 1U));
    return (int64_t)(u >> sh) - (int64_t)(bias >> sh);
}

/* q_rshift64's value (round to nearest, ties away from zero) for
 * x <= INT64_MAX - 2^(sh-1), a precondition the caller proves from its Q
 * formats (sh in 1..62). With h = 2^(sh-1): round(x / 2^sh) =
 * floor((x + h - [x < 0]) / 2^sh) (for x = -y < 0: floor((h - 1 - y) /
 * 2^sh) = -floor((y + h) / 2^sh), as 2^sh - h = h); the floor is taken on
 * x + 2^63, exact modulo 2^64 (as q_rshift64_fast), so no negative number
 * is shifted. Branch-free: the PID's 64-bit terms (docs/firmware.md). */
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

/* a (Qa) * b (Qb) -> Q(a+b-sh), rounded (ties away from zero), saturated.
 * |a b| <= 2^62 <= INT64_MAX - 2^(sh-1): inside q_rshift64_sym_fast's
 * precondition for every int32 pair. */
static inline int32_t q_mul(int32_t a, int32_t b, unsigned sh)
{
    const int64_t p = (int64_t)a * (int64_t)b;
    return q_sat32(sh == 0U ? p : q_rshift64_sym_fast(p, sh));
}

/* q_mul's value for a >= 0, b >= 0 with a b < 2^62 and a result below
 * 2^31, which the caller proves from its formats (sh in 1..31): for a
 * non-negative product ties away from zero is half up, and nothing needs
 * saturating, so this is one UMULL, one 64-bit add and the shift
 * (docs/firmware.md, ISR cost round 4). */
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

static inline int32_t q_clamp(int32_t x, int32_t lo, int32_t hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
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

/* Integer square root: table seed plus one integer Newton step, then an
 * exact correction. With x normalised to xn = x * 4^k in [2^30, 2^32), the
 * seed y0 exceeds sqrt(xn) by at most 2^12 / (2 sqrt(64)) = 256 (the root's
 * slope over one table interval), so one step y1 = (y0 + xn / y0) / 2
 * leaves y1 - sqrt(xn) <= 256^2 / (2 * 2^15) = 1, and y1 >= floor(sqrt(xn))
 * (an integer Newton step never goes below the floor root): at most two
 * decrements make it exact (the loop is the proof, not the bound: any
 * positive seed ends exact). floor(sqrt(x)) = floor(sqrt(xn)) >> k.
 * Cost: one UDIV instead of 16 passes of the bit-by-bit method; inline,
 * as the tick takes two (docs/firmware.md, ISR cost round 4). */
static inline uint32_t q_isqrt32(uint32_t x)
{
    /* ceil(sqrt((i + 65) * 2^24)) for i = 0..191 (65535 for the last, the
     * largest possible root): a first root estimate, from above, for xn
     * whose top 8 bits are i + 64. Generated with Python's math.isqrt. A
     * wrong entry could only cost time, never the result: the correction
     * makes any positive seed exact. */
    static const uint16_t seed[192] = {
        33024, 33277, 33528, 33777, 34024, 34270, 34514, 34756, 34997, 35236, 35473, 35709,
        35943, 36175, 36407, 36636, 36864, 37091, 37317, 37541, 37764, 37985, 38205, 38424,
        38642, 38859, 39074, 39288, 39501, 39713, 39923, 40133, 40341, 40549, 40755, 40960,
        41165, 41368, 41570, 41772, 41972, 42171, 42370, 42567, 42764, 42960, 43155, 43348,
        43542, 43734, 43925, 44116, 44306, 44494, 44683, 44870, 45056, 45242, 45427, 45612,
        45795, 45978, 46160, 46341, 46522, 46702, 46881, 47060, 47238, 47415, 47592, 47768,
        47943, 48118, 48292, 48465, 48638, 48810, 48982, 49152, 49323, 49493, 49662, 49830,
        49999, 50166, 50333, 50499, 50665, 50831, 50995, 51160, 51323, 51486, 51649, 51811,
        51973, 52134, 52295, 52455, 52615, 52774, 52932, 53091, 53248, 53406, 53563, 53719,
        53875, 54030, 54185, 54340, 54494, 54648, 54801, 54954, 55107, 55259, 55410, 55561,
        55712, 55862, 56012, 56162, 56311, 56460, 56608, 56756, 56904, 57051, 57198, 57344,
        57491, 57636, 57782, 57927, 58071, 58216, 58360, 58503, 58646, 58789, 58932, 59074,
        59216, 59357, 59498, 59639, 59780, 59920, 60060, 60199, 60338, 60477, 60616, 60754,
        60892, 61030, 61167, 61304, 61440, 61577, 61713, 61849, 61984, 62119, 62254, 62389,
        62523, 62657, 62791, 62924, 63058, 63191, 63323, 63455, 63588, 63719, 63851, 63982,
        64113, 64244, 64374, 64504, 64634, 64764, 64893, 65022, 65151, 65280, 65408, 65535};

    uint32_t r = 0U;
    if (x != 0U) {
        const unsigned k = (unsigned)__builtin_clz(x) >> 1; /* xn >= 2^30 */
        const uint32_t xn = x << (2U * k);
        uint32_t y = seed[(xn >> 24) - 64U];
        y = (y + (xn / y)) >> 1;
        while (((uint64_t)y * y) > xn) {
            --y;
        }
        r = y >> k;
    }
    return r;
}

/* Rounded division a / b of 64-bit values, saturated to int32; b == 0 gives
 * the saturated sign of a (callers treat that as "no measurement").
 * |b| < 2^24 and |a| < 2^56 (the tick's R = V / I) take four 32-bit UDIVs;
 * anything else the 64-bit library division. */
int32_t q_div_round(int64_t a, int64_t b);

#endif
