/* Unit tests for the force filter: 4th-order Butterworth low-pass, thesis
 * eq. B.4, wc = 600 rad/s at 5 kHz, two Q30 biquads with error feedback,
 * signals in Q22.
 *
 * Settling bounds ("after N ticks the output is exactly x") are derived
 * from the pole radii. For section i (poles r_i e^{+-j theta_i}) the
 * impulse response obeys |h_i[n]| <= C_i r_i^n (C_i = sup |h_i[n]| / r_i^n,
 * measured over many periods of the oscillation and raised by 1% for the
 * sampling of the sup). Section 1 (r1 ~ 0.89) feeds section 2 (r2 ~ 0.96).
 * If the deviation of section 1's unrounded output from the final value c
 * is <= e1 r1^n, its rounded output equals c exactly once e1 r1^n < 0.5
 * (tick N1); before that section 2 sees deviations <= e1 r1^k + 0.5. Then
 * section 2's deviation is bounded by
 *   B(n) = e2 r2^n + C2 r2^n [e1 / (1 - r1/r2) + 0.5 r2 (r2^-N1 - 1)/(1 - r2)]
 * (e2: section 2's own tail), and the output is exactly c once B(n) < 0.5.
 * The error feedback keeps each section's unrounded state within a few
 * 2^-31 LSB of the ideal recursion (ctl_filter.h); MARGIN = 0.01 LSB
 * covers that. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "ctl_filter.h"
#include "q.h"

#define WC 600.0
#define FS 5000.0
#define PI 3.14159265358979323846
#define MARGIN 0.01 /* LSB, error-feedback residual, see above */

typedef struct {
    double r[2];   /* pole radius per section */
    double C[2];   /* envelope constant per section */
    double G[2];   /* sum |h_i| (l1 norm) per section */
} env_t;

static ctl_filter_coef_t s_design(void)
{
    ctl_filter_coef_t c;
    assert_int_equal(ctl_filter_design(&c, WC, FS), 0);
    return c;
}

static double s_q30(int32_t v)
{
    return (double)v / 1073741824.0;
}

/* Envelope constants of the quantised sections (double recursion). */
static env_t s_envelope(const ctl_filter_coef_t *c)
{
    env_t e;
    for (unsigned i = 0U; i < 2U; ++i) {
        const ctl_biquad_coef_t *b = &c->sec[i];
        const double a1 = s_q30(b->a1), a2 = s_q30(b->a2);
        assert_true(a1 * a1 < 4.0 * a2); /* complex pair */
        e.r[i] = sqrt(a2);
        double x1 = 0, x2 = 0, y1 = 0, y2 = 0, sup = 0, l1 = 0;
        for (int n = 0; n < 3000; ++n) {
            const double x = (n == 0) ? 1.0 : 0.0;
            const double y = s_q30(b->b0) * x + s_q30(b->b1) * x1 + s_q30(b->b0) * x2 -
                             a1 * y1 - a2 * y2;
            x2 = x1;
            x1 = x;
            y2 = y1;
            y1 = y;
            sup = fmax(sup, fabs(y) / pow(e.r[i], n));
            l1 += fabs(y);
        }
        e.C[i] = 1.01 * sup;
        e.G[i] = l1;
    }
    assert_true(e.r[0] < e.r[1]);
    return e;
}

/* Smallest N with B(n) < 0.5 - MARGIN (formula in the file comment). */
static int s_settle(const env_t *e, double e1, double e2)
{
    const double r1 = e->r[0], r2 = e->r[1], C2 = e->C[1];
    int n1 = 0;
    while (e1 * pow(r1, n1) >= 0.5 - MARGIN) {
        ++n1;
    }
    for (int n = 0; n < 100000; ++n) {
        const double b = e2 * pow(r2, n) +
                         C2 * pow(r2, n) *
                             (e1 / (1.0 - r1 / r2) +
                              0.5 * r2 * (pow(r2, -n1) - 1.0) / (1.0 - r2));
        if (b < 0.5 - MARGIN) {
            return n;
        }
    }
    fail_msg("no settling bound");
    return -1;
}

static void test_coefficients_unity_dc(void **state)
{
    (void)state;
    const ctl_filter_coef_t c = s_design();
    for (unsigned i = 0U; i < 2U; ++i) {
        const ctl_biquad_coef_t *b = &c.sec[i];
        assert_true((int64_t)b->b0 + b->b1 + b->b0 ==
                    ((int64_t)1 << 30) + b->a1 + b->a2);
    }
    const env_t e = s_envelope(&c);
    /* Header: |z| ~ 0.89 .. 0.95 at 5 kHz. */
    ASSERT_NEAR(e.r[0], 0.895, 0.01);
    ASSERT_NEAR(e.r[1], 0.955, 0.01);
}

/* Constant input from a zero state: exactly the input after N ticks (step
 * case: section 1 deviation <= |c| C1 r1^(n+1)/(1-r1), section 2's own
 * tail <= |c| C2 r2^(n+1)/(1-r2)). */
static void test_dc_gain_exact(void **state)
{
    (void)state;
    const ctl_filter_coef_t c = s_design();
    const env_t e = s_envelope(&c);
    const int32_t xs[] = {tq(1.0, 22), tq(-1.0, 22), tq(0.2, 22), tq(9.0, 22),
                          tq(-9.0, 22), tq(100.0, 22), tq(-300.0, 22), 1, -1, 12345};
    for (size_t k = 0; k < sizeof xs / sizeof xs[0]; ++k) {
        const double a = fabs((double)xs[k]);
        const int n_settle = s_settle(&e, a * e.C[0] * e.r[0] / (1.0 - e.r[0]),
                                      a * e.C[1] * e.r[1] / (1.0 - e.r[1]));
        assert_true(n_settle < 1500); /* 0.3 s, a sanity cap */
        ctl_filter_state_t s;
        ctl_filter_reset(&s, 0);
        for (int n = 0; n < n_settle + 20000; ++n) {
            const int32_t y = ctl_filter_step(&s, &c, xs[k]);
            if (n >= n_settle && y != xs[k]) {
                print_error("x = %d: y[%d] = %d (N = %d)\n", xs[k], n, y, n_settle);
                fail();
            }
        }
    }
}

static void test_reset_steady_state(void **state)
{
    (void)state;
    const ctl_filter_coef_t c = s_design();
    const int32_t xs[] = {0, tq(0.2, 22), tq(-3.3, 22), tq(9.0, 22), INT32_MAX / 2};
    for (size_t k = 0; k < sizeof xs / sizeof xs[0]; ++k) {
        ctl_filter_state_t s;
        ctl_filter_reset(&s, xs[k]);
        for (int n = 0; n < 1000; ++n) {
            assert_int_equal(ctl_filter_step(&s, &c, xs[k]), xs[k]);
        }
    }
}

/* Impulse of amplitude A then zeros: exactly zero after N ticks (impulse
 * case: e1 = A C1, e2 = 0), and no limit cycle afterwards. */
static void test_impulse_decays_to_exact_zero(void **state)
{
    (void)state;
    const ctl_filter_coef_t c = s_design();
    const env_t e = s_envelope(&c);
    const int32_t as[] = {tq(1.0, 22), tq(-1.0, 22), tq(9.0, 22), tq(-100.0, 22), 3, -7777};
    for (size_t k = 0; k < sizeof as / sizeof as[0]; ++k) {
        const int n_zero = s_settle(&e, fabs((double)as[k]) * e.C[0], 0.0);
        assert_true(n_zero < 1500);
        ctl_filter_state_t s;
        ctl_filter_reset(&s, 0);
        int nonzero = 0;
        for (int n = 0; n < n_zero + 50000; ++n) {
            const int32_t y = ctl_filter_step(&s, &c, n == 0 ? as[k] : 0);
            nonzero |= (y != 0);
            if (n >= n_zero && y != 0) {
                print_error("A = %d: y[%d] = %d (N = %d)\n", as[k], n, y, n_zero);
                fail();
            }
        }
        if (as[k] > 1000 || as[k] < -1000) {
            assert_true(nonzero); /* the impulse did get through */
        }
    }
}

/* A burst of noise (|x| <= M) then zeros. Relative to the end of the
 * burst: section 1 deviation <= M C1 r1^(n+1)/(1-r1); section 2 input
 * during the burst <= M G1 + 0.5, its own tail <= that * C2 r2^(n+1)/(1-r2). */
static void test_noise_burst_decays_to_exact_zero(void **state)
{
    (void)state;
    const ctl_filter_coef_t c = s_design();
    const env_t e = s_envelope(&c);
    const double m = tq(9.0, 22);
    const int n_zero = s_settle(&e, m * e.C[0] * e.r[0] / (1.0 - e.r[0]),
                                (m * e.G[0] + 0.5) * e.C[1] * e.r[1] / (1.0 - e.r[1]));
    assert_true(n_zero < 1500);
    uint64_t seed = 5U;
    ctl_filter_state_t s;
    ctl_filter_reset(&s, 0);
    for (int n = 0; n < 3000; ++n) {
        const int32_t x = (int32_t)(tu_rand(&seed) % (2U * (uint32_t)m + 1U)) - (int32_t)m;
        (void)ctl_filter_step(&s, &c, x);
    }
    for (int n = 0; n < n_zero + 50000; ++n) {
        const int32_t y = ctl_filter_step(&s, &c, 0);
        if (n >= n_zero && y != 0) {
            print_error("y[%d] = %d (N = %d)\n", n, y, n_zero);
            fail();
        }
    }
}

/* Exact 4th-order digital Butterworth with pre-warping:
 * |H(w)| = 1 / sqrt(1 + (tan(w T/2) / tan(wc T/2))^8). */
static double s_butter_mag(double w)
{
    const double r = tan(w / (2.0 * FS)) / tan(WC / (2.0 * FS));
    return 1.0 / sqrt(1.0 + pow(r, 8.0));
}

/* |A(e^jw)| and |B(e^jw)| of one section (ideal-ish, quantised values). */
static void s_section_mag(const ctl_biquad_coef_t *b, double w, double *am, double *bm)
{
    const double c1 = cos(w), s1 = sin(w), c2 = cos(2.0 * w), s2 = sin(2.0 * w);
    const double ar = 1.0 + s_q30(b->a1) * c1 + s_q30(b->a2) * c2;
    const double ai = -s_q30(b->a1) * s1 - s_q30(b->a2) * s2;
    const double br = s_q30(b->b0) + s_q30(b->b1) * c1 + s_q30(b->b0) * c2;
    const double bi = -s_q30(b->b1) * s1 - s_q30(b->b0) * s2;
    *am = sqrt(ar * ar + ai * ai);
    *bm = sqrt(br * br + bi * bi);
}

/* Measured gain of a sine of amplitude 4 N at w, by least squares on sin
 * and cos over 20000 samples after a 2000-tick transient (r2^2000 ~
 * 1e-40). Tolerance:
 *  - coefficients: a1, a2 rounded to Q30 (|dA| <= 2^-30), b's rebuilt from
 *    them (|dB| <= 4 * 2^-30); first order |dH/H| <= sum_i (|dA_i|/|A_i| +
 *    |dB_i|/|B_i|). The pre-warped design itself is exact at wc.
 *  - measurement: input and output rounding, <= 0.5 LSB each, the input's
 *    through the filter (l1 norm G1 G2): E = 0.5 (1 + G1 G2) LSB; bounded
 *    noise moves each LSQ coefficient by <= (2/M) sum |e||sin| ~ (4/pi) E,
 *    the amplitude by <= sqrt(2) (4/pi) E = 1.8 E. */
static void s_check_gain(double w)
{
    const ctl_filter_coef_t c = s_design();
    const env_t e = s_envelope(&c);
    const double amp = 4.0 / LSB_Q22;
    ctl_filter_state_t s;
    ctl_filter_reset(&s, 0);
    double ss = 0, sc = 0, cc = 0, ys = 0, yc = 0;
    for (int n = 0; n < 22000; ++n) {
        const double ph = w * n / FS;
        const int32_t y = ctl_filter_step(&s, &c, (int32_t)lround(amp * sin(ph)));
        if (n >= 2000) {
            const double sn = sin(ph), cn = cos(ph);
            ss += sn * sn;
            sc += sn * cn;
            cc += cn * cn;
            ys += y * sn;
            yc += y * cn;
        }
    }
    const double det = ss * cc - sc * sc;
    const double ks = (ys * cc - yc * sc) / det, kc = (yc * ss - ys * sc) / det;
    const double gain = sqrt(ks * ks + kc * kc) / amp;

    double rel = 0.0;
    for (unsigned i = 0U; i < 2U; ++i) {
        double am, bm;
        s_section_mag(&c.sec[i], w / FS, &am, &bm);
        rel += ldexp(1.0, -30) / am + 4.0 * ldexp(1.0, -30) / bm;
    }
    const double expect = s_butter_mag(w);
    const double meas = 1.8 * 0.5 * (1.0 + e.G[0] * e.G[1]) / amp;
    ASSERT_NEAR(gain, expect, expect * rel + meas);
}

static void test_minus_3db_at_wc(void **state)
{
    (void)state;
    assert_true(fabs(s_butter_mag(WC) - sqrt(0.5)) < 1e-15);
    s_check_gain(WC); /* -3.0103 dB */
    /* Passband, the corner's neighbourhood and the stopband follow the
     * same exact curve. */
    s_check_gain(60.0);
    s_check_gain(300.0);
    s_check_gain(1200.0);
    s_check_gain(6000.0);
}

static void test_design_rejects_nyquist(void **state)
{
    (void)state;
    ctl_filter_coef_t c;
    assert_int_equal(ctl_filter_design(&c, PI * FS, FS), -1);
    assert_int_equal(ctl_filter_design(&c, PI * FS * 1.001, FS), -1);
    assert_int_equal(ctl_filter_design(&c, 1e9, FS), -1);
    assert_int_equal(ctl_filter_design(&c, PI * FS * 0.999, FS), 0);
    assert_int_equal(ctl_filter_design(&c, 0.0, FS), -1);
    assert_int_equal(ctl_filter_design(&c, -600.0, FS), -1);
    assert_int_equal(ctl_filter_design(&c, WC, 0.0), -1);
    assert_int_equal(ctl_filter_design(&c, NAN, FS), -1);
    assert_int_equal(ctl_filter_design(&c, WC, NAN), -1);
    ctl_biquad_coef_t b;
    assert_int_equal(ctl_biquad_design_lowpass(&b, WC, FS, 0.0), -1);
    assert_int_equal(ctl_biquad_design_lowpass(&b, WC, FS, -1.0), -1);
    assert_int_equal(ctl_biquad_design_lowpass(&b, PI * FS, FS, 0.7), -1);
}

/* A uniform int32 scaled down by 2^sh (division: no shift of a negative). */
static int32_t s_rand_i32(uint64_t *seed, unsigned sh)
{
    const int64_t v = (int64_t)(tu_rand(seed) >> 32) - 2147483648LL;
    return (int32_t)(v / ((int64_t)1 << sh));
}

/* The filter's recursion written out in 64-bit integers (ctl_filter.h,
 * ctl_filter.c's s_biquad comment), the form the core used before its tick
 * path was arranged for the Cortex-M4 (docs/firmware.md, ISR cost):
 * the core must equal it bit for bit, outputs and state. Defined (no int64
 * overflow) for every state and input when the section's b are >= 0 and
 * a1 <= 0 (below the quarter sampling rate): |acc| < 3 * 2^61 + 2^31. */
static int32_t s_ref_biquad(const ctl_biquad_coef_t *c, int32_t x0, const int32_t xh[2],
                            const int32_t yh[2], const int32_t e4h[2], int32_t *e4_out)
{
    /* fb = floor((a1 e1 + a2 e2 + 2^31) / 2^32), via the 2^63 bias so that
     * only an unsigned value is shifted. */
    const uint64_t u = (uint64_t)((int64_t)c->a1 * e4h[0] + (int64_t)c->a2 * e4h[1]) +
                       0x8000000080000000ULL;
    const int64_t fb = (int64_t)(u >> 32) - 0x80000000LL;
    const int64_t acc = (int64_t)c->b0 * x0 + (int64_t)c->b1 * xh[0] +
                        (int64_t)c->b0 * xh[1] - (int64_t)c->a1 * yh[0] -
                        (int64_t)c->a2 * yh[1] - fb;
    const int64_t y = q_rshift64_half_up_fast(acc, 30U);
    const int32_t y32 = q_sat32(y);
    *e4_out = (y32 == y) ? (int32_t)(acc - y * ((int64_t)1 << 30)) * 4 : 0;
    return y32;
}

static int32_t s_ref_step(ctl_filter_state_t *s, const ctl_filter_coef_t *c, int32_t x)
{
    int32_t eu, ev;
    const int32_t u = s_ref_biquad(&c->sec[0], x, s->x, s->y[0], s->e[0], &eu);
    const int32_t v = s_ref_biquad(&c->sec[1], u, s->y[0], s->y[1], s->e[1], &ev);
    s->x[1] = s->x[0];
    s->x[0] = x;
    s->y[1][1] = s->y[1][0];
    s->y[1][0] = v;
    s->y[0][1] = s->y[0][0];
    s->y[0][0] = u;
    s->e[0][1] = s->e[0][0];
    s->e[0][0] = eu;
    s->e[1][1] = s->e[1][0];
    s->e[1][0] = ev;
    return v;
}

/* The tick's two-channel step is the single-channel step on each channel,
 * and both are the reference recursion, bit for bit (ctl_filter.h): random
 * inputs over the whole Q22 range (saturation included), steps and holds,
 * from different start states. */
static void test_step2_equals_step(void **state)
{
    (void)state;
    const ctl_filter_coef_t c = s_design();
    uint64_t seed = 7U;
    for (int run = 0; run < 20; ++run) {
        ctl_filter_state_t a[2], b[2], r[2];
        for (unsigned ch = 0U; ch < 2U; ++ch) {
            ctl_filter_reset(&a[ch], s_rand_i32(&seed, (unsigned)(run % 12)));
            b[ch] = a[ch];
            r[ch] = a[ch];
        }
        int32_t x[2] = {0, 0};
        for (int n = 0; n < 5000; ++n) {
            for (unsigned ch = 0U; ch < 2U; ++ch) {
                if ((tu_rand(&seed) % 8U) == 0U || n == 0) {
                    /* a new level, at any scale up to the full int32 range */
                    x[ch] = s_rand_i32(&seed, (unsigned)(tu_rand(&seed) % 24U));
                }
            }
            int32_t y2[2];
            ctl_filter_step2(a, &c, x, y2);
            for (unsigned ch = 0U; ch < 2U; ++ch) {
                const int32_t y1 = ctl_filter_step(&b[ch], &c, x[ch]);
                assert_int_equal(y2[ch], y1);
                assert_int_equal(y1, s_ref_step(&r[ch], &c, x[ch]));
            }
            assert_memory_equal(a, b, sizeof a);
            assert_memory_equal(a, r, sizeof a);
        }
    }
}

/* A value for the state test: any int32, often one of the edges. */
static int32_t s_rand_edge(uint64_t *seed)
{
    static const int32_t edge[] = {INT32_MIN, INT32_MIN + 1, -1, 0, 1, INT32_MAX - 1, INT32_MAX};
    const uint64_t k = tu_rand(seed) % 16U;
    if (k < sizeof edge / sizeof edge[0]) {
        return edge[k];
    }
    return s_rand_i32(seed, (unsigned)(tu_rand(seed) % 32U));
}

/* One step from arbitrary states, not only reachable ones: histories and
 * residuals anywhere in int32 (a residual times 4 stored by the filter is
 * a multiple of 4 in [-2^31, 2^31); any int32 is a superset), for designs
 * across the range ctl_config admits below the quarter sampling rate (the
 * reference's defined range, above). Every other case puts section 1 at its
 * saturation threshold: y1 solved so that acc + 2^29 lies within |a1| of
 * +-2^61 (the output's 2^31 boundary), then x0 swept so that acc + 2^29
 * covers +-1.2 output LSB (2^30) around it: y = INT32_MAX - 1, INT32_MAX,
 * INT32_MAX + 1 (saturated) and the negative counterparts all occur. */
static void test_step_equals_reference_any_state(void **state)
{
    (void)state;
    static const double designs[][2] = {
        {WC, FS}, {10.0, 20000.0}, {10.0, 1000.0}, {5000.0, 5000.0}, {5000.0, 3300.0}, {1500.0, 1000.0},
    };
    uint64_t seed = 11U;
    long at_max = 0;
    long below_max = 0;
    for (size_t d = 0; d < sizeof designs / sizeof designs[0]; ++d) {
        ctl_filter_coef_t c;
        assert_int_equal(ctl_filter_design(&c, designs[d][0], designs[d][1]), 0);
        for (unsigned i = 0U; i < 2U; ++i) {
            assert_true(c.sec[i].a1 < 0 && c.sec[i].b0 > 0 && c.sec[i].b1 > 0);
        }
        const ctl_biquad_coef_t *k = &c.sec[0];
        for (int n = 0; n < 40000; ++n) {
            ctl_filter_state_t s;
            s.x[0] = s_rand_edge(&seed);
            s.x[1] = s_rand_edge(&seed);
            for (unsigned i = 0U; i < 2U; ++i) {
                for (unsigned j = 0U; j < 2U; ++j) {
                    s.y[i][j] = s_rand_edge(&seed);
                    s.e[i][j] = s_rand_edge(&seed);
                }
            }
            int32_t xs[27];
            int nx = 0;
            if (n % 2 == 0) {
                xs[nx++] = s_rand_edge(&seed);
            } else {
                /* s_ref_biquad's acc without the a1 y1 and b0 x0 terms */
                const uint64_t u = (uint64_t)((int64_t)k->a1 * s.e[0][0] +
                                              (int64_t)k->a2 * s.e[0][1]) +
                                   0x8000000080000000ULL;
                const int64_t rest = (int64_t)k->b1 * s.x[0] + (int64_t)k->b0 * s.x[1] -
                                     (int64_t)k->a2 * s.y[0][1] -
                                     ((int64_t)(u >> 32) - 0x80000000LL);
                const int64_t target =
                    ((n % 4 == 1) ? 1 : -1) * ((int64_t)1 << 61) - ((int64_t)1 << 29);
                const int64_t y1 = (rest - target) / k->a1;
                if (y1 < INT32_MIN || y1 > INT32_MAX) {
                    continue;
                }
                s.y[0][0] = (int32_t)y1;
                const int64_t x_c = (target - (rest - (int64_t)k->a1 * y1)) / k->b0;
                for (int j = -12; j <= 12; ++j) {
                    xs[nx++] = (int32_t)(x_c + (int64_t)lround(0.1 * j * 1073741824.0 / k->b0));
                }
                xs[nx++] = (int32_t)(x_c + 1);
            }
            for (int j = 0; j < nx; ++j) {
                ctl_filter_state_t a = s;
                ctl_filter_state_t r = s;
                const int32_t y = ctl_filter_step(&a, &c, xs[j]);
                assert_int_equal(y, s_ref_step(&r, &c, xs[j]));
                assert_memory_equal(&a, &r, sizeof a);
                at_max += (a.y[0][0] == INT32_MAX || a.y[0][0] == INT32_MIN) ? 1 : 0;
                below_max += (a.y[0][0] == INT32_MAX - 1 || a.y[0][0] == INT32_MIN + 1) ? 1 : 0;
            }
        }
    }
    /* the sweep did reach both sides of the threshold */
    assert_true(at_max > 10000 && below_max > 1000);
}

/* The error-feedback term with the y rounding bias, g = fb - 2^29, as the
 * core forms it (the high word of S + 0xE000000080000000 modulo 2^64)
 * against a second form (S + 3 * 2^61, high word minus 2^31, plus bit 31
 * of the low word) and against the definition fb =
 * floor((S + 2^31) / 2^32) (s_ref_biquad): S = a1 e1 + a2 e2 over the
 * whole admitted range, a1 in [-2^31, 2^31), a2 in [-2^30, 2^30] (ctl_filter.h)
 * and any int32 residual, the extremes of each included, so S reaches
 * 2^62 + 2^61 (g = 2^30, the upper bound in ctl_filter.c) and
 * -2^62 - 2^61 + 2^31 (g = -2^31 + 1, inside the lower bound -2^31). */
static void test_feedback_bias_forms_agree(void **state)
{
    (void)state;
    static const int32_t a1e[] = {INT32_MIN, INT32_MIN + 1, -1, 0, 1, INT32_MAX};
    static const int32_t a2e[] = {-1073741824, -1073741823, -1, 0, 1, 1073741823, 1073741824};
    uint64_t seed = 13U;
    long at_min = 0;
    long at_max = 0;
    for (long n = 0; n < 2000000L; ++n) {
        const int32_t a1 = (n % 3 == 0) ? a1e[tu_rand(&seed) % 6U] : s_rand_i32(&seed, 0U);
        const int32_t a2 = (n % 3 == 0) ? a2e[tu_rand(&seed) % 7U] : s_rand_i32(&seed, 1U);
        const int32_t e1 = s_rand_edge(&seed);
        const int32_t e2 = s_rand_edge(&seed);
        const int64_t sum = (int64_t)a1 * e1 + (int64_t)a2 * e2;
        const uint64_t u = (uint64_t)sum + 0x8000000080000000ULL;
        const int64_t fb = (int64_t)(u >> 32) - 0x80000000LL;
        const uint64_t s6 = 0x6000000000000000ULL + (uint64_t)sum;
        const int64_t g6 = ((int64_t)(s6 >> 32) - 0x80000000LL) + (int64_t)((uint32_t)s6 >> 31);
        const uint32_t h7 = (uint32_t)((0xE000000080000000ULL + (uint64_t)sum) >> 32);
        const int64_t g7 = (h7 >= 0x80000000U) ? (int64_t)h7 - 0x100000000LL : (int64_t)h7;
        assert_true(g6 == fb - 0x20000000LL);
        assert_true(g7 == fb - 0x20000000LL);
        at_min += (g7 == INT32_MIN + 1) ? 1 : 0;
        at_max += (g7 == 0x40000000LL) ? 1 : 0;
    }
    /* both ends occurred: a1 = -2^31, a2 = -2^30, e1 = e2 = INT32_MIN give
     * g = 2^30; a1 = -2^31, e1 = INT32_MAX, a2 = 2^30, e2 = INT32_MIN give
     * g = -2^31 + 1 */
    assert_true(at_min > 0 && at_max > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_coefficients_unity_dc),
        cmocka_unit_test(test_dc_gain_exact),
        cmocka_unit_test(test_reset_steady_state),
        cmocka_unit_test(test_impulse_decays_to_exact_zero),
        cmocka_unit_test(test_noise_burst_decays_to_exact_zero),
        cmocka_unit_test(test_minus_3db_at_wc),
        cmocka_unit_test(test_design_rejects_nyquist),
        cmocka_unit_test(test_step2_equals_step),
        cmocka_unit_test(test_step_equals_reference_any_state),
        cmocka_unit_test(test_feedback_bias_forms_agree),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
