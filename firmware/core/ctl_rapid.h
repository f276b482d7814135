/* Rapid heating, thesis eq. 6.3 (fig. 6.13): the power ceiling of a wire as
 * a function of its measured resistance R = V / I.
 *   Pmax = Plo                                   R < Rt
 *        = Plo + (Phi - Plo)(R - Rt)/(Rramp - Rt) Rt <= R < Rramp
 *        = Phi                                    R >= Rramp
 * Where R cannot be trusted (current too small to measure V/I, thesis
 * 6.3.2: below ~0.1 W; or a non-physical value) the answer is Plo, the
 * power that cannot overheat the wire even if applied indefinitely.
 */
#ifndef CTL_RAPID_H
#define CTL_RAPID_H

#include <stdint.h>

#include "ctl_compiler.h"
#include "q.h"

typedef struct {
    int32_t plo_q22, phi_q22;    /* W */
    int32_t rt_q16, rramp_q16;   /* ohm */
    int32_t slope_q22;           /* (Phi - Plo)/(Rramp - Rt), W/ohm */
    int32_t i_trust_q24;         /* smallest current for a valid R, A */
    /* R below r_floor (the larger of Rt and the plausible window's low
     * end) or above r_hi (its high end) gives Plo, ohm */
    int32_t r_floor_q16, r_hi_q16;
    /* Plo 2^16 + 2^15: the ramp product's accumulator start, so Plo and
     * the rounding come with the one UMLAL (ctl_rapid_pmax) */
    uint64_t plo_acc_q38;
} ctl_rapid_coef_t;

int ctl_rapid_design(ctl_rapid_coef_t *c, double plo_w, double phi_w,
                     double rt_ohm, double rramp_ohm, double p_trust_w,
                     double r_nom_ohm);

/* Reciprocal of a divisor d in [2^23, 2^24) for ctl_rapid_resistance:
 * returns m = x - 2^32 for an integer x with 0 < Z - x < 1.15, where
 * Z = 2^56 / d is in (2^32, 2^33]. A table seed and two Newton steps; no
 * division, every product unsigned and in range. The caller needs
 * 0 < Z - x < 2; the bound below, derived step by step (e0, e1: relative
 * errors of the reciprocal), is checked for every d in
 * tests/core/test_rapid.c (largest Z - x found: 1.125):
 *  1. Seed u0 ~ 2^39 / d from d's bits 22..15: entry j is
 *     round(2^40 / (lo + hi)) for the d range [lo, hi] = [(256 + j) 2^15,
 *     (257 + j) 2^15 - 1], so e0 = 1 - d u0 / 2^39 has
 *     |e0| < 1/513 (range) + 2^-16 (rounding) < 1.965e-3. Entries are in
 *     [32800, 65408]: u0^2 < 2^32.
 *  2. y1 ~ 2^46 / d. The exact Newton step y1* = 2^7 u0 (2 - d u0 / 2^39)
 *     = (2^46 / d)(1 - e0^2); y1 = 2^8 u0 - floor(d u0^2 / 2^32) - 1 is in
 *     [y1* - 1, y1*), so e1 = 1 - d y1 / 2^46 is in (0, e0^2 + d / 2^46],
 *     below 3.86e-6 + 2^-22 < 4.1e-6. E1 = 2^46 e1 = 2^46 - d y1 is then an
 *     integer in (0, 2^29), equal to -(d y1) mod 2^32 (2^46 = 0 mod 2^32).
 *  3. x ~ Z. The exact Newton step x* = 2^10 y1 (1 + e1) = Z (1 - e1^2);
 *     x = 2^10 y1 + floor(y1 E1 / 2^36) is in (x* - 1, x*], so
 *     0 < Z - x < 2^33 e1^2 + 1 < 1.15. Z - 2^32 >= 2^32 / d > 256, so m is
 *     in (254, 2^32), and 2^10 y1 mod 2^32 gives the same m. */
static inline uint32_t ctl_rapid_recip(uint32_t d)
{
    static const uint16_t seed[256] = {
        65408, 65154, 64902, 64652, 64404, 64158, 63913, 63671, 63430, 63191,
        62954, 62719, 62485, 62253, 62023, 61795, 61568, 61343, 61119, 60897,
        60677, 60458, 60241, 60026, 59812, 59599, 59388, 59179, 58971, 58764,
        58559, 58356, 58153, 57952, 57753, 57555, 57358, 57163, 56968, 56776,
        56584, 56394, 56205, 56017, 55831, 55646, 55462, 55279, 55098, 54917,
        54738, 54560, 54383, 54207, 54033, 53859, 53687, 53516, 53346, 53177,
        53009, 52842, 52676, 52511, 52347, 52184, 52022, 51862, 51702, 51543,
        51385, 51228, 51072, 50917, 50763, 50610, 50458, 50306, 50156, 50007,
        49858, 49710, 49563, 49417, 49272, 49128, 48985, 48842, 48700, 48559,
        48419, 48280, 48141, 48003, 47867, 47730, 47595, 47460, 47326, 47193,
        47061, 46929, 46798, 46668, 46539, 46410, 46282, 46155, 46028, 45902,
        45777, 45652, 45528, 45405, 45283, 45161, 45040, 44919, 44799, 44680,
        44561, 44443, 44326, 44209, 44093, 43977, 43862, 43748, 43634, 43521,
        43408, 43296, 43185, 43074, 42963, 42854, 42745, 42636, 42528, 42420,
        42313, 42207, 42101, 41996, 41891, 41786, 41683, 41579, 41476, 41374,
        41272, 41171, 41070, 40970, 40870, 40771, 40672, 40574, 40476, 40378,
        40281, 40185, 40089, 39993, 39898, 39804, 39709, 39616, 39522, 39429,
        39337, 39245, 39153, 39062, 38971, 38881, 38791, 38702, 38613, 38524,
        38436, 38348, 38260, 38173, 38087, 38000, 37915, 37829, 37744, 37659,
        37575, 37491, 37407, 37324, 37241, 37159, 37077, 36995, 36914, 36833,
        36752, 36672, 36592, 36512, 36433, 36354, 36275, 36197, 36119, 36041,
        35964, 35887, 35810, 35734, 35658, 35583, 35507, 35432, 35358, 35283,
        35209, 35136, 35062, 34989, 34916, 34844, 34771, 34700, 34628, 34557,
        34486, 34415, 34344, 34274, 34204, 34135, 34065, 33996, 33928, 33859,
        33791, 33723, 33655, 33588, 33521, 33454, 33387, 33321, 33255, 33189,
        33124, 33059, 32994, 32929, 32864, 32800
    };
    const uint32_t u0 = seed[(d >> 15) & 0xFFU];
    const uint32_t u0sq = u0 * u0;
    const uint32_t hi = (uint32_t)(((uint64_t)d * (uint64_t)u0sq) >> 32);
    const uint32_t y1 = (u0 << 8) - (hi + 1U);
    const uint32_t e1 = 0U - (d * y1);
    return (y1 << 10) + (uint32_t)(((uint64_t)y1 * (uint64_t)e1) >> 36);
}

/* q_div_sym(V 2^24, I) for any V, I: ctl_rapid_resistance outside the
 * tick's case (ctl_rapid.c, out of line: rare). V >= 128 I with V >= 0
 * and 0 < I < 2^24 (R >= 2^31) saturates without a division. */
int32_t ctl_rapid_resistance_slow(int32_t v_q16, int32_t i_q24);

/* R in Q16 ohm from V (Q16 V) and the current that was flowing (Q24 A).
 * Returns -1 (untrusted) when I is below the trust level. */
static inline int32_t ctl_rapid_resistance(const ctl_rapid_coef_t *c, int32_t v_q16,
                             int32_t i_q24)
{
    if (i_q24 < c->i_trust_q24) {
        return -1;
    }
    /* R_q16 = V_q16 * 2^24 / I_q24, rounded half away from zero, equal to
     * q_div_sym(V 2^24, I) for every input. The tick's case,
     * 0 < I < 2^24 (I < 1 A) and 0 <= V < 128 I, is a multiplication by
     * the reciprocal and one exact correction, no UDIV (up to 12 cycles
     * each, Cortex-M4 TRM table 3-1; a long division takes four):
     *  - sh = clz(I) - 8 in [0, 23]; d = I 2^sh in [2^23, 2^24);
     *    Vn = V 2^sh < 2^7 d < 2^31. The exact quotient is
     *    A = V 2^24 / I = Vn Z / 2^32 with Z = 2^56 / d, and the result is
     *    R = floor(A + 1/2) (positive, so half away from zero is half up).
     *    V <= 128 I - 1 gives A <= 2^31 - 2^24 / I < 2^31 - 1: R < 2^31,
     *    no saturation here.
     *  - Estimate q = floor((Vn x + 2^31) / 2^32) + 1 with x = 2^32 + m
     *    from ctl_rapid_recip (0 < Z - x < 1.15): Vn x / 2^32 is below A
     *    by Vn (Z - x) / 2^32 < 2^31 1.15 / 2^32 < 0.58, at most 1, so
     *    q - 1 = floor(Vn x / 2^32 + 1/2) is R or R - 1: q is R + 1 or R.
     *    Vn m < 2^63, so the 64-bit sum cannot wrap, and q <= 2^31.
     *  - Exact remainder t = 2 V 2^24 + I - 2 q I = 2 I (A + 1/2 - q), in
     *    [-2 I, 2 I): |t| <= 2^25, so its value mod 2^32 (the uint32
     *    arithmetic) determines it and bit 31 is its sign. t < 0 iff
     *    q = R + 1: R = q - (t >> 31). One correction, no loop. (An exact
     *    tie, 2 V 2^24 = (2k + 1) I, cannot occur for I < 2^24; the
     *    rounding needs no special case anyway.)
     * V >= 128 I (R >= 2^31), V < 0, I <= 0 and I >= 1 A go to
     * ctl_rapid_resistance_slow. The fast case is marked likely so that it
     * is the straight-line path of the tick. */
    const uint32_t vu = (uint32_t)v_q16;
    const uint32_t iu = (uint32_t)i_q24;
    int32_t r_q16;
    if (CTL_LIKELY((iu < 0x01000000U) && (vu < (iu << 7)))) {
        /* Here 0 < I < 2^24 (I = 0 would need vu < 0) and 0 <= V < 128 I
         * (a negative V is >= 2^31 as uint32, and 128 I < 2^31). */
        const uint32_t sh = (uint32_t)__builtin_clz(iu) - 8U;
        const uint32_t vn = vu << sh;
        const uint32_t m = ctl_rapid_recip(iu << sh);
        /* 2^31 rounds to nearest, 2^32 is the + 1 of the estimate. */
        const uint32_t q = (uint32_t)((((uint64_t)vn * (uint64_t)m)
                                       + ((uint64_t)3U << 31)) >> 32) + vn;
        const uint32_t t = ((vu << 25) + iu) - ((q * iu) << 1);
        const uint32_t r = q - (t >> 31);
        r_q16 = (int32_t)r;
    } else {
        r_q16 = ctl_rapid_resistance_slow(v_q16, i_q24);
    }
    return r_q16;
}

/* Ceiling in Q22 W for a resistance (Q16 ohm, or -1 = untrusted). */
static inline int32_t ctl_rapid_pmax(const ctl_rapid_coef_t *c, int32_t r_q16)
{
    if (r_q16 < c->r_floor_q16 || r_q16 > c->r_hi_q16) {
        return c->plo_q22;
    }
    if (r_q16 >= c->rramp_q16) {
        return c->phi_q22;
    }
    /* (R - Rt) in Q16 times slope in Q22 W/ohm -> Q22 W. Here
     * 0 <= R - Rt < Rramp - Rt and slope >= 0 (Plo <= Phi, Rt < Rramp:
     * ctl_config_compile), so ramp = q_mul_pos(R - Rt, slope, 16) is
     * floor(((R - Rt) slope + 2^15) / 2^16), and Plo + ramp =
     * floor((Plo 2^16 + 2^15 + (R - Rt) slope) / 2^16) (Plo 2^16 a
     * multiple of 2^16): one UMLAL on plo_acc_q38. That sum is what
     * q_add(Plo, ramp) gave: slope rounded is at most 1/2 LSB above
     * (Phi - Plo) / (Rramp - Rt) and R - Rt <= Rramp - Rt (in ohm, below
     * 30000), so ramp <= (Phi - Plo) + (R - Rt) / 2 + 1/2 < Phi - Plo +
     * 2^14 LSB, and Plo + ramp < Phi + 2^14 < 500 2^22 + 2^14 < 2^31
     * (Phi < 500 W, ctl_rapid_design): no saturation. The 64-bit sum is
     * below 2^47 (tests/core/test_rapid.c checks it against q_add). */
    const uint32_t d = (uint32_t)r_q16 - (uint32_t)c->rt_q16; /* R >= Rt: no wrap */
    const uint64_t acc = c->plo_acc_q38 + ((uint64_t)d * (uint32_t)c->slope_q22);
    return q_min((int32_t)(uint32_t)(acc >> 16U), c->phi_q22);
}

#endif
