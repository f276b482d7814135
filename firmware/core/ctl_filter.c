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
    for (unsigned i = 0U; i < CTL_FILTER_SECTIONS; ++i) {
        ctl_biquad_state_t *b = &s->sec[i];
        b->x1 = x_q22;
        b->x2 = x_q22;
        b->y1 = x_q22;
        b->y2 = x_q22;
        b->e1 = 0;
        b->e2 = 0;
    }
}

static int32_t s_biquad_step(ctl_biquad_state_t *s, const ctl_biquad_coef_t *c,
                             int32_t x)
{
    /* Worst case |acc| ~ (|b| sum + |a1| + |a2|) * 2^31 * 2^30 < 2^63 since
     * |a1| < 2, |a2| < 1 and sum(b) < 1 for a low-pass section. */
    int64_t acc = (int64_t)c->b0 * x + (int64_t)c->b1 * s->x1 +
                  (int64_t)c->b2 * s->x2 - (int64_t)c->a1 * s->y1 -
                  (int64_t)c->a2 * s->y2;
    /* Error feedback: the residuals e1, e2 are the parts of y1, y2 below
     * one LSB (in Q52); feeding them through the same a-coefficients makes
     * the recursion act on the unrounded outputs. */
    /* |a| e < 2^31 * 2^29 = 2^60 and |acc| < 2^62 + 2^61 even for
     * saturated Q22 histories: inside q_rshift64_fast's precondition. */
    acc -= q_rshift64_fast((int64_t)c->a1 * s->e1, CTL_BIQUAD_Q);
    acc -= q_rshift64_fast((int64_t)c->a2 * s->e2, CTL_BIQUAD_Q);

    const int64_t y = q_rshift64_fast(acc, CTL_BIQUAD_Q);
    const int32_t y32 = q_sat32(y);
    const int64_t e = (y32 == y) ? acc - y * (int64_t)Q_ONE(CTL_BIQUAD_Q) : 0;

    s->x2 = s->x1;
    s->x1 = x;
    s->y2 = s->y1;
    s->y1 = y32;
    s->e2 = s->e1;
    s->e1 = e;
    return y32;
}

int32_t ctl_filter_step(ctl_filter_state_t *s, const ctl_filter_coef_t *c,
                        int32_t x_q22)
{
    int32_t v = x_q22;
    for (unsigned i = 0U; i < CTL_FILTER_SECTIONS; ++i) {
        v = s_biquad_step(&s->sec[i], &c->sec[i], v);
    }
    return v;
}
