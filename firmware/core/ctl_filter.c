/* 4th-order Butterworth force filter, see ctl_filter.h for the structure. */
#include "ctl_filter.h"

#include <math.h>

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
    c->b2 = (int32_t)b0;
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

/* round((a1 e1 + a2 e2) / 2^30) (half up) for residuals kept as e4 = 4 e:
 * the high word of a1 e4_1 + a2 e4_2 + 2^31, one SMULL and one SMLAL (the
 * bias 2^63 + 2^31 keeps the shift on an unsigned value). |a1| < 2^31,
 * |a2| < 2^30 (Q30 of |a1| < 2, |a2| < 1) and |e4| <= 2^31, so the sum is
 * inside (-2^63 + 2^31, 2^63 - 2^31): one rounding of the sum, at most 0.5
 * accumulator units (ctl_filter.h). */
static int32_t s_fb2(int32_t a1_q30, int32_t e4_1, int32_t a2_q30, int32_t e4_2)
{
    const uint64_t u = (uint64_t)((int64_t)a1_q30 * e4_1 + (int64_t)a2_q30 * e4_2) +
                       0x8000000080000000ULL;
    return (int32_t)((int64_t)(u >> 32) - 0x80000000LL);
}

/* One section: input x0 with history xh, own output history yh and
 * residuals (times 4) e4h; returns the output and its residual in *e4_out.
 * The caller shifts the histories (xh may be the previous section's yh,
 * still needed unshifted here). */
static int32_t s_biquad(const ctl_biquad_coef_t *c, int32_t x0,
                        const int32_t xh[2], const int32_t yh[2],
                        const int32_t e4h[2], int32_t *e4_out)
{
    /* Worst case |acc| ~ (|b| sum + |a1| + |a2|) * 2^31 * 2^30 < 2^63 since
     * |a1| < 2, |a2| < 1 and sum(b) < 1 for a low-pass section: one SMLAL
     * per tap, no intermediate saturation. */
    int64_t acc = (int64_t)c->b0 * x0 + (int64_t)c->b1 * xh[0] +
                  (int64_t)c->b2 * xh[1] - (int64_t)c->a1 * yh[0] -
                  (int64_t)c->a2 * yh[1];
    /* Error feedback: the residuals are the parts of y[n-1], y[n-2] below
     * one LSB (acc units); feeding them through the same a-coefficients
     * makes the recursion act on the unrounded outputs. Their sum is
     * rounded once (s_fb2: below 1.5 * 2^30, fits int32); |acc| < 2^62 +
     * 2^61 even for saturated Q22 histories: inside q_rshift64_fast's
     * precondition. */
    acc -= (int64_t)s_fb2(c->a1, e4h[0], c->a2, e4h[1]);

    const int64_t y = q_rshift64_fast(acc, CTL_BIQUAD_Q);
    const int32_t y32 = q_sat32(y);
    /* acc - y 2^30 is in [-2^29, 2^29) by the rounding (ctl_filter.h), so
     * 4 times it fits int32. */
    *e4_out = (y32 == y) ? (int32_t)(acc - y * (int64_t)Q_ONE(CTL_BIQUAD_Q)) * 4 : 0;
    return y32;
}

static inline int32_t s_step(ctl_filter_state_t *s, const ctl_filter_coef_t *c,
                             int32_t x_q22)
{
    /* Section i reads section i - 1's history before it is shifted, so
     * each history is shifted right after the next section has used it. */
    int32_t v = x_q22;
    int32_t e = 0;
    const int32_t *xh = s->x;
    int32_t v_prev = x_q22;
    for (unsigned i = 0U; i < CTL_FILTER_SECTIONS; ++i) {
        v = s_biquad(&c->sec[i], v_prev, xh, s->y[i], s->e[i], &e);
        if (i == 0U) {
            s->x[1] = s->x[0];
            s->x[0] = x_q22;
        } else {
            s->y[i - 1U][1] = s->y[i - 1U][0];
            s->y[i - 1U][0] = v_prev;
        }
        s->e[i][1] = s->e[i][0];
        s->e[i][0] = e;
        xh = s->y[i];
        v_prev = v;
    }
    s->y[CTL_FILTER_SECTIONS - 1U][1] = s->y[CTL_FILTER_SECTIONS - 1U][0];
    s->y[CTL_FILTER_SECTIONS - 1U][0] = v;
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
    /* ctl_filter_step's body for each channel, in one call from the tick
     * instead of two (docs/firmware.md, ISR cost round 5). */
    const int32_t x0 = x_q22[0];
    const int32_t x1 = x_q22[1];
    y_q22[0] = s_step(&s[0], c, x0);
    y_q22[1] = s_step(&s[1], c, x1);
}
