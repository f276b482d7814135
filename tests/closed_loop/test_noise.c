/* Closed loop with load-cell noise on (thesis 5.1.3: about 0.01 N peak to
 * peak, i.e. a standard deviation of ~1.7 mN), results post-conditioned as
 * the thesis did (zero-phase 4th-order Butterworth, 200 rad/s), against the
 * thesis's accuracy claims. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "cl_run.h"

/* Four seeds per check, so no result rests on one lucky noise sequence. */
#define N_SEEDS 4
static const char *const s_noise[N_SEEDS][3] = {
    {"sensor.noise=0.0017", "seed=1", NULL}, {"sensor.noise=0.0017", "seed=2", NULL},
    {"sensor.noise=0.0017", "seed=3", NULL}, {"sensor.noise=0.0017", "seed=4", NULL}};

typedef struct {
    const double *y;
    double worst;
    int n;
} hold_err_t;

static void s_hold_err(const cl_trace_t *c, size_t i0, size_t i1, double from,
                       double to, void *user)
{
    (void)from;
    hold_err_t *h = user;
    if (to < 0.1 && to > -0.1) {
        return; /* the 0.01 N rests of fig. 5.4 are not setpoints it claims */
    }
    /* The zero-phase filter is non-causal: the next step leaks back into
     * the end of the hold. Its slowest pole decays at 200 cos(67.5 deg) =
     * 76.5 1/s, so a 5 N step falls below 1 mN (2e-4) within ln(5000)/76.5
     * = 0.11 s; the last 0.15 s of each hold are left out. */
    const size_t guard = (size_t)(0.15 * c->rate);
    const size_t s0 = i1 - (i1 - i0) / 4;
    const size_t s1 = i1 > s0 + guard ? i1 - guard : s0;
    double e = 0.0;
    for (size_t i = s0; i < s1; ++i) {
        e = fmax(e, fabs(to - h->y[i]));
    }
    printf("  hold %.2f N at t=%.2f s: post-filtered steady error %.3f mN\n", to,
           (double)i0 / c->rate, 1e3 * e);
    h->worst = fmax(h->worst, e);
    h->n++;
}

static void test_fig5_4_noisy(void **state)
{
    (void)state;
    for (int k = 0; k < N_SEEDS; ++k) {
        cl_trace_t c;
        assert_int_equal(cl_run(&c, "fig5.4", s_noise[k]), 0);
        assert_int_equal(met_zero_phase(c.fm_l, c.n, 200.0, c.rate), 0);
        hold_err_t h = {c.fm_l, 0.0, 0};
        cl_each_step(&c, 1.0, s_hold_err, &h);
        assert_int_equal(h.n, 3);
        /* 5.1.3 / 5.2.1: post-conditioned steady-state error < 0.001 N. */
        assert_true(h.worst < 1e-3);
        cl_free(&c);
    }
}

static void test_fig6_16_noisy(void **state)
{
    (void)state;
    for (int k = 0; k < N_SEEDS; ++k) {
        cl_trace_t c;
        assert_int_equal(cl_run(&c, "fig6.16", s_noise[k]), 0);
        assert_int_equal(met_zero_phase(c.fm_diff, c.n, 200.0, c.rate), 0);
        hold_err_t h = {c.fm_diff, 0.0, 0};
        cl_each_step(&c, 1.0, s_hold_err, &h);
        assert_true(h.n >= 2);
        /* fig. 6.16: 'the steady-state error is still less than 0.001 N'. */
        assert_true(h.worst < 1e-3);
        cl_free(&c);
    }
}

/* fig. 5.7 with noise. The thesis's '< 0.001 N' at 1 Hz does not hold with
 * white noise of 1.7 mN std: the noise-free error is 0.73 mN and the noise
 * that survives the 200 rad/s post-filter adds a few tenths of a mN
 * (docs/results.md). What is asserted is the derived bound: the noisy
 * error stays within the noise-free error plus 4 standard deviations of
 * the post-filtered noise residual (the residual's std is measured here as
 * the rms of the difference between the noisy and noise-free error). */
static void test_fig5_7_noisy(void **state)
{
    (void)state;
    static const char *const sines[] = {"fig5.7", "fig5.7c"};
    for (int s = 0; s < 2; ++s) {
        cl_trace_t c0;
        assert_int_equal(cl_run(&c0, sines[s], NULL), 0);
        const size_t i0 = cl_idx(&c0, 2.0);
        const double e0 = met_max_abs_diff(c0.ref, c0.fm_l, i0, c0.n);
        for (int k = 0; k < N_SEEDS; ++k) {
            cl_trace_t c;
            assert_int_equal(cl_run(&c, sines[s], s_noise[k]), 0);
            assert_int_equal(met_zero_phase(c.fm_l, c.n, 200.0, c.rate), 0);
            double ss = 0.0;
            for (size_t i = i0; i < c.n; ++i) {
                const double d = c.fm_l[i] - c0.fm_l[i];
                ss += d * d;
            }
            const double sigma = sqrt(ss / (double)(c.n - i0));
            const double e = met_max_abs_diff(c.ref, c.fm_l, i0, c.n);
            printf("%s seed %d: post-filtered error %.3f mN (noise-free %.3f, "
                   "residual noise std %.3f mN)\n",
                   sines[s], k + 1, 1e3 * e, 1e3 * e0, 1e3 * sigma);
            assert_true(e <= e0 + 4.0 * sigma);
            cl_free(&c);
        }
        cl_free(&c0);
    }
}

/* The thesis's sine claims with the noise its bed had. Its post-filtered
 * 2 Hz error on the bed (1.0-1.2 mN, 5.2.3) is no larger than its model's
 * noise-free 1.2 mN, so the bed's 0.01 N peak-to-peak noise left almost
 * nothing inside the post-filter's 32 Hz band; white noise of that size
 * would leave 0.19 mN std there (test above). sensor.noise_hf = 1 models
 * such noise: the same 1.7 mN std, with its power at high frequency. */
static const char *const s_noise_hf[N_SEEDS][4] = {
    {"sensor.noise=0.0017", "sensor.noise_hf=1", "seed=1", NULL},
    {"sensor.noise=0.0017", "sensor.noise_hf=1", "seed=2", NULL},
    {"sensor.noise=0.0017", "sensor.noise_hf=1", "seed=3", NULL},
    {"sensor.noise=0.0017", "sensor.noise_hf=1", "seed=4", NULL}};

static void test_fig5_7_claims_hf_noise(void **state)
{
    (void)state;
    /* fig. 5.7: < 0.001 N at 1 Hz; at 2 Hz the model's ~0.0012 N, the
     * bound 1.5 mN: that reading of fig. 5.7(d), (f) plus a quarter. */
    static const char *const sines[] = {"fig5.7", "fig5.7b", "fig5.7c", "fig5.7d"};
    static const double bound[] = {1.0e-3, 1.0e-3, 1.5e-3, 1.5e-3};
    for (int s = 0; s < 4; ++s) {
        for (int k = 0; k < N_SEEDS; ++k) {
            cl_trace_t c;
            assert_int_equal(cl_run(&c, sines[s], s_noise_hf[k]), 0);
            assert_int_equal(met_zero_phase(c.fm_l, c.n, 200.0, c.rate), 0);
            const double e = met_max_abs_diff(c.ref, c.fm_l, cl_idx(&c, 2.0), c.n);
            printf("%s hf noise seed %d: post-filtered error %.3f mN (claim %.1f mN)\n",
                   sines[s], k + 1, 1e3 * e, 1e3 * bound[s]);
            assert_true(e < bound[s]);
            cl_free(&c);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fig5_4_noisy),
        cmocka_unit_test(test_fig5_7_noisy),
        cmocka_unit_test(test_fig6_16_noisy),
        cmocka_unit_test(test_fig5_7_claims_hf_noise),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
