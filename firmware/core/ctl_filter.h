/* Force filter: 4th-order Butterworth low-pass (thesis eq. B.4, wc = 600
 * rad/s) as two cascaded biquads in direct form I with second-order error
 * feedback.
 *
 * Why this structure: at 5 kHz the poles sit at |z| ~ 0.89..0.95. A plain
 * Q22 recursion loses the low bits of y every tick and those losses are
 * amplified by the pole gain; carrying the rounding residual of each output
 * (error feedback through -a1, -a2) makes the recursion behave as if y had
 * 52 fractional bits, so the output error stays within ~1 LSB (0.24 uN)
 * and a zero input decays to exactly zero (no limit cycle).
 *
 * Coefficients are Q30 and quantised so that b0 + b1 + b2 == 1 + a1 + a2
 * exactly: the DC gain of each section is exactly 1 and a constant input
 * yields exactly that constant at the output.
 */
#ifndef CTL_FILTER_H
#define CTL_FILTER_H

#include <stdint.h>

#define CTL_BIQUAD_Q 30U
#define CTL_FILTER_SECTIONS 2U

/* The step's arithmetic relies on |a1| <= 2 and |a2| <= 1 (Q30: at most
 * 2^31 and 2^30), true of every stable section and so of every design
 * below. A low-pass's numerator is symmetric, (1 + z^-1)^2 scaled: its
 * last coefficient b2 is b0, so a section holds b0 and b1 only
 * (y = b0 x0 + b1 x1 + b0 x2 - a1 y1 - a2 y2; ctl_filter.c, s_biquad). */
typedef struct {
    int32_t b0, b1;     /* Q30; b2 = b0 */
    int32_t a1, a2;     /* Q30, sign as in y = b.x - a1 y1 - a2 y2 */
} ctl_biquad_coef_t;

typedef struct {
    ctl_biquad_coef_t sec[CTL_FILTER_SECTIONS];
} ctl_filter_coef_t;

/* Direct form I cascade with shared histories: section i's output history
 * is section i + 1's input history (the same numbers, stored once), so a
 * tick loads and stores each delayed value once. */
typedef struct {
    int32_t x[2];                         /* input x[n-1], x[n-2], Q22 */
    int32_t y[CTL_FILTER_SECTIONS][2];    /* section outputs y[n-1], y[n-2], Q22 */
    /* Rounding residual of each stored output in accumulator units (Q52 for
     * Q22 signals): acc - y * 2^30 of a round-half-up shift lies in
     * [-2^29, 2^29); stored times 4 (fits int32), the scale at which the
 * feedback product's high word is the rounded term (ctl_filter.c). 0 while
 * the output saturates. */
    int32_t e[CTL_FILTER_SECTIONS][2];
} ctl_filter_state_t;

/* Design the coefficients (configuration time, not in the tick): bilinear
 * transform with pre-warping so the -3 dB point is exactly wc. Returns 0,
 * or -1 if wc is not below the Nyquist frequency. */
int ctl_filter_design(ctl_filter_coef_t *c, double wc_rad_s, double rate_hz);

/* Put the filter in the steady state of a constant input x (Q22), so a
 * start-up does not produce a 0 -> x transient. */
void ctl_filter_reset(ctl_filter_state_t *s, int32_t x_q22);

/* One sample: x in Q22 (any unit), returns the filtered value in Q22. */
int32_t ctl_filter_step(ctl_filter_state_t *s, const ctl_filter_coef_t *c,
                        int32_t x_q22);

/* Both channels of the tick at once, bit-identical to ctl_filter_step on
 * each (s[ch] with x_q22[ch] -> y_q22[ch]; x and y may be the same array). */
void ctl_filter_step2(ctl_filter_state_t s[2], const ctl_filter_coef_t *c,
                      const int32_t x_q22[2], int32_t y_q22[2]);

/* Design helper exposed for tests and for other filters of the same shape. */
int ctl_biquad_design_lowpass(ctl_biquad_coef_t *c, double wc_rad_s,
                              double rate_hz, double q_factor);

#endif
