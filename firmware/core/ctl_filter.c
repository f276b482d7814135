/* 4th-order Butterworth force filter, see ctl_filter.h for the structure. */
#include "ctl_filter.h"

#include <math.h>
#include <string.h>

#include "ctl_compiler.h"
#include "q.h"

static int32_t s_round_q30(double v)
{
    return (int32_t)lround(v * (double)Q_ONE(CTL_BIQUAD_Q));
}

int ctl_biquad_design_lowpass(ctl_biquad_coef_t *c, double wc_rad_s,
                              double rate_hz, double q_factor)
{
    const double pi = 3.14159265358979323846;
    if (!(rate_hz > 0.0) || !(wc_rad_s > 0.0) || !(q_factor > 0.0) ||
        wc_rad_s >= pi * rate_hz) {
        return -1;
    }
    /* Pre-warped bilinear transform of 1 / (s^2/wc^2 + s/(Q wc) + 1). */
    const double k = tan(wc_rad_s / (2.0 * rate_hz));
    const double norm = 1.0 / (1.0 + k / q_factor + k * k);
    const double a1 = 2.0 * (k * k - 1.0) * norm;
    const double a2 = (1.0 - k / q_factor + k * k) * norm;

    c->a1 = s_round_q30(a1);
    c->a2 = s_round_q30(a2);
    /* Exact unity DC gain: the b's sum to exactly 1 + a1 + a2 (in Q30). */
    const int64_t sum = Q_ONE(CTL_BIQUAD_Q) + (int64_t)c->a1 + (int64_t)c->a2;
    const int64_t b0 = (sum + 2) / 4;
    c->b0 = (int32_t)b0;
    c->b1 = (int32_t)(sum - 2 * b0);
    return 0;
}

int ctl_filter_design(ctl_filter_coef_t *c, double wc_rad_s, double rate_hz)
{
    /* Butterworth pole pairs of order 4 at +-(pi/8) and +-(3 pi/8) from the
     * negative real axis: Q = 1 / (2 cos(theta)). */
    const double pi = 3.14159265358979323846;
    const double q1 = 1.0 / (2.0 * cos(pi / 8.0));
    const double q2 = 1.0 / (2.0 * cos(3.0 * pi / 8.0));
    if (ctl_biquad_design_lowpass(&c->sec[0], wc_rad_s, rate_hz, q1) != 0) {
        return -1;
    }
    return ctl_biquad_design_lowpass(&c->sec[1], wc_rad_s, rate_hz, q2);
}

void ctl_filter_reset(ctl_filter_state_t *s, int32_t x_q22)
{
    s->x[0] = x_q22;
    s->x[1] = x_q22;
    for (unsigned i = 0U; i < CTL_FILTER_SECTIONS; ++i) {
        s->y[i][0] = x_q22;
        s->y[i][1] = x_q22;
        s->e[i][0] = 0;
        s->e[i][1] = 0;
    }
}

/* Two's complement bits as int32 (C11 7.20.1.1: int32_t has no padding and
 * is two's complement, so this is exact for every value; GCC keeps it in
 * the register). */
static inline int32_t s_bits_i32(uint32_t u)
{
    int32_t v;
    (void)memcpy(&v, &u, sizeof v);
    return v;
}

/* One section, x0 the input, x1 x2 its history, y1 y2 the section's own
 * output history and e1 e2 the residuals times 4 (ctl_filter.h); returns
 * the output and its residual times 4 in *e_out. All Q30 coefficient
 * ranges below are those of ctl_biquad_coef_t (|a1| <= 2^31, |a2| <= 2^30,
 * any int32 b) and every state and input value is any int32.
 *
 * What is computed, in exact integers (the recursion the header describes,
 * tests/core/test_filter.c keeps it as its reference):
 *   S   = a1 e1 + a2 e2,  fb = floor((S + 2^31) / 2^32)   (the error
 *         feedback, rounded once: at most 0.5 accumulator units)
 *   acc = b0 x0 + b1 x1 + b2 x2 - a1 y1 - a2 y2 - fb       (Q52 for Q22)
 *   y   = floor((acc + 2^29) / 2^30), saturated to int32; the residual
 *         acc - y 2^30 is in [-2^29, 2^29) (times 4 fits int32), 0 while
 *         y saturates.
 * How, for the Cortex-M4 (docs/firmware.md, ISR cost): three SMULL/SMLAL
 * chains (fb, the feedback part m, the feed-forward part b), one 64-bit
 * subtraction, and the result read off w = acc + 2^29 modulo 2^64:
 *  - fb: the high word of S + 2^31 + 2^32 C modulo 2^64 is floor((S +
 *    2^31) / 2^32) + C = fb + C modulo 2^32, for any S (the 64-bit sum's
 *    bits 32..63). With C = -2^29 (the rounding bias of y folded in) that
 *    word, as int32, is g = fb - 2^29 exactly: |S| <= 2^62 + 2^61, so
 *    |fb| <= 3 * 2^29 and g is in [-2^31, 2^30]. Both biases in one
 *    constant, 0xE000000080000000, start the chain (SMULL, SMLAL, one
 *    ADDS/ADC pair).
 *  - m = g + a1 y1 + a2 y2: |m| <= 2^31 + 2^62 + 2^61 < 2^63, int64 for
 *    every value.
 *  - b in uint64 (modulo 2^64: with b0 + b1 + b2 up to 4 in Q30 near
 *    Nyquist b may exceed int64), w = b - m = acc + 2^29 modulo 2^64.
 *    b2 = b0 in every section (ctl_filter.h: the bilinear transform of a
 *    low-pass has numerator (1 + z^-1)^2), so b0 stays in its register for
 *    both products (b0 (x0 + x2) itself would need 33 bits).
 *  - y fits int32 iff acc + 2^29 is in [-2^61, 2^61), i.e. iff the high
 *    word of w plus 2^29 is below 2^30 (modulo 2^32); then y is bits 30..61
 *    of w and the residual times 4 is (low word << 2) - 2^31. Otherwise y
 *    saturates with the sign of acc + 2^29, bit 63 of w.
 * This equals the formula whenever acc + 2^29 lies in [-2^63, 2^63), which
 * is what the formula itself needs in 64 bits. Below the quarter sampling
 * rate (a1 < 0; b >= 0 for these low-pass designs) that holds for every
 * state and input: b0 + b1 + b2 = 1 + a1 + a2 (real values), so |acc| <=
 * (1 + a2 + |a2|) 2^61 + |fb| <= 3 * 2^61 + 3 * 2^29. ctl_config admits
 * wc <= 5000 rad/s, below the quarter rate for every rate >= 3.2 kHz
 * (5 kHz: the default 600 rad/s). Above it (lower rates) the sum
 * b0 + b1 + b2 + |a1| + |a2| reaches 4.9 at 0.8 of Nyquist, and an arbitrary
 * state (not shown reachable) could take acc beyond 64 bits: the
 * result here stays defined (w modulo 2^64, no int64 overflow), it is the
 * formula wherever the formula fits. */
static inline int32_t s_biquad(const ctl_biquad_coef_t *c, int32_t x0, int32_t x1,
                               int32_t x2, int32_t y1, int32_t y2, int32_t e1,
                               int32_t e2, int32_t *e_out)
{
    /* The products as int64 (each fits), summed modulo 2^64 where a sum
     * may not fit (sum_biased, b). b0 is b2 (ctl_filter.h).
     * The sums are exact in any order; b's (the two b0 products first) and
     * m's (g last) are kept for the code they give on the Cortex-M4
     * (docs/firmware.md, "ISR cost"). */
    const int64_t p_e1 = (int64_t)c->a1 * e1;
    const int64_t p_e2 = (int64_t)c->a2 * e2;
    const int64_t p_x0 = (int64_t)c->b0 * x0;
    const int64_t p_x1 = (int64_t)c->b1 * x1;
    const int64_t p_x2 = (int64_t)c->b0 * x2;
    const uint64_t sum_biased = 0xE000000080000000ULL + (uint64_t)p_e1 + (uint64_t)p_e2;
    const int32_t g = s_bits_i32((uint32_t)(sum_biased >> 32));
    const int64_t m = ((int64_t)c->a1 * y1) + ((int64_t)c->a2 * y2) + (int64_t)g;
    const uint64_t b = (uint64_t)p_x2 + (uint64_t)p_x0 + (uint64_t)p_x1;
    const uint64_t w = b - (uint64_t)m;
    const uint32_t w_hi = (uint32_t)(w >> 32);
    uint32_t y_bits = (uint32_t)(w >> 30);
    uint32_t e_bits = ((uint32_t)w << 2) ^ 0x80000000U;
    /* Saturation is rare (a full-scale step): keep the in-range case the
     * straight path. The saturated value is computed, not a constant, so
     * GCC keeps the next section's product a 32 x 32 SMLAL. */
    if (CTL_UNLIKELY((w_hi + 0x20000000U) >= 0x40000000U)) {
        y_bits = ((w_hi >> 31) - 1U) ^ 0x80000000U; /* INT32_MAX, or INT32_MIN if negative */
        e_bits = 0U;
    }
    *e_out = s_bits_i32(e_bits);
    return s_bits_i32(y_bits);
}

/* One channel: section 1's output history is section 2's input history
 * (ctl_filter.h), each history loaded once and stored shifted. The order
 * (every load first, each store once its value exists) is the one GCC
 * schedules with the fewest spills and the most LDRD/STRD pairs
 * (docs/firmware.md, ISR cost). */
static inline int32_t s_step(ctl_filter_state_t *s, const ctl_filter_coef_t *c,
                             int32_t x_q22)
{
    const int32_t x1 = s->x[0];
    const int32_t x2 = s->x[1];
    const int32_t u1 = s->y[0][0];
    const int32_t u2 = s->y[0][1];
    const int32_t eu1 = s->e[0][0];
    const int32_t eu2 = s->e[0][1];
    const int32_t v1 = s->y[1][0];
    const int32_t v2 = s->y[1][1];
    const int32_t ev1 = s->e[1][0];
    const int32_t ev2 = s->e[1][1];
    s->x[0] = x_q22;
    s->x[1] = x1;
    int32_t eu = 0;
    int32_t ev = 0;
    const int32_t u = s_biquad(&c->sec[0], x_q22, x1, x2, u1, u2, eu1, eu2, &eu);
    s->e[0][1] = eu1;
    s->e[0][0] = eu;
    s->y[0][0] = u;
    s->y[0][1] = u1;
    const int32_t v = s_biquad(&c->sec[1], u, u1, u2, v1, v2, ev1, ev2, &ev);
    s->e[1][1] = ev1;
    s->e[1][0] = ev;
    s->y[1][0] = v;
    s->y[1][1] = v1;
    return v;
}

int32_t ctl_filter_step(ctl_filter_state_t *s, const ctl_filter_coef_t *c,
                        int32_t x_q22)
{
    return s_step(s, c, x_q22);
}

void ctl_filter_step2(ctl_filter_state_t s[2], const ctl_filter_coef_t *c,
                      const int32_t x_q22[2], int32_t y_q22[2])
{
    /* ctl_filter_step's body for each channel: one call from the tick for
     * both (docs/firmware.md, "ISR cost"). */
    const int32_t x0 = x_q22[0];
    const int32_t x1 = x_q22[1];
    y_q22[0] = s_step(&s[0], c, x0);
    y_q22[1] = s_step(&s[1], c, x1);
}
