/* Closed loop on the thermal plant (--plant thermal), noise off: the
 * thesis's measured results that hold on it (setpoint accuracy, no limit
 * cycles, F_min held to the anti-slack's proportional droop), and every
 * scenario runs. Numbers go to docs/results.md, "ours, thermal plant". */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "cl_run.h"

#define LSB_N (18.0 / 65536.0) /* one load-cell code (docs/plant.md) */
#define KS 20.0                /* antislack.ks, W/N */

/* The supervisor's no-response check (sup.p_resp = 1 W for 1 s) is
 * derived from G(s), which pulls at any power. A real wire heated at 1 W
 * in still air settles near 60 C, below As: a good cold wire barely
 * pulls, and the check trips the single-wire runs (fault 10) during their
 * settle. At Plo = 2.92 W the steady state is ~112 C, past Af + sigma/Cs
 * at the bed's forces, so a wire that does not pull there is broken: the
 * thermal runs use that level (a finding for the supervisor, see
 * docs/results.md). */
static const char *const s_thermal[] = {"plant=thermal", "sup.p_resp=2.92", NULL};

typedef struct {
    int n, bad;
    double worst_err, worst_pp, worst_rise, best_rise;
    const double *y;
} steps_t;

static void s_step(const cl_trace_t *c, size_t i0, size_t i1, double from,
                   double to, void *user)
{
    steps_t *s = user;
    const double hold = (double)(i1 - i0) / c->rate;
    const met_step_t m = met_step(s->y, i0, i1, from, to, 0.98, hold * 0.25, c->rate);
    s->worst_err = fmax(s->worst_err, m.steady_err);
    s->worst_pp = fmax(s->worst_pp, m.steady_pp);
    if (s->n == 0 || m.rise_s > s->worst_rise) {
        s->worst_rise = m.rise_s;
    }
    if (s->n == 0 || m.rise_s < s->best_rise) {
        s->best_rise = m.rise_s;
    }
    s->n++;
}

/* fig. 5.4 single wire: steady error < 1 mN, no limit cycle (at most 2
 * ADC codes of quantisation dither), as measured on the bed (5.2.1). */
static void test_fig5_4(void **state)
{
    (void)state;
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig5.4", s_thermal), 0);
    steps_t s = {0};
    s.y = c.fm_l;
    cl_each_step(&c, 0.5, s_step, &s);
    printf("fig5.4 thermal: %d holds, rise %.3f..%.3f s (exp. 0.12/0.2/0.29 s), worst steady err %.3f mN, pp %.3f mN\n",
           s.n, s.best_rise, s.worst_rise, 1e3 * s.worst_err, 1e3 * s.worst_pp);
    assert_int_equal(s.n, 6);
    assert_true(s.worst_err < 1e-3);
    assert_true(s.worst_pp <= 2.0 * LSB_N + 1e-9);
    cl_free(&c);
}

/* fig. 6.16 pair with rapid heating: setpoint error < 1 mN, no limit
 * cycle, passive wire held near Fmin. The anti-slack is proportional:
 * holding a wire at F needs P_as = S(Ks (Fmin - F)), so the passive wire
 * settles Fmin - P_as/Ks below Fmin (the bed needed ~0.1 A = 0.9 W for
 * it, 6.3.1: 45 mN). Bound: lowest >= Fmin - P_as,max / Ks - 5 mN. */
static void test_fig6_16(void **state)
{
    (void)state;
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig6.16", s_thermal), 0);
    steps_t s = {0};
    s.y = c.fm_diff;
    cl_each_step(&c, 1.0, s_step, &s);
    const size_t i0 = cl_idx(&c, 0.5);
    const double low = fmin(met_min(c.f_l, i0, c.n), met_min(c.f_r, i0, c.n));
    const double peak = fmax(met_max(c.f_l, i0, c.n), met_max(c.f_r, i0, c.n));
    /* The passive wire's steady power: the lower of the two wires' power
     * at the end of each hold. */
    double p_pass = 0.0;
    for (double t = 3.4; t < 12.0; t += 3.0) {
        const size_t k = cl_idx(&c, t);
        p_pass = fmax(p_pass, fmin(c.p_l[k], c.p_r[k]));
    }
    printf("fig6.16 thermal: rise %.3f..%.3f s (exp. 0.1 s), steady err %.3f mN, pp %.3f mN, "
           "lowest wire %.3f N (passive power %.2f W), peak %.3f N (exp. ~4.8 N)\n",
           s.best_rise, s.worst_rise, 1e3 * s.worst_err, 1e3 * s.worst_pp, low, p_pass, peak);
    assert_true(s.n >= 3);
    assert_true(s.worst_err < 1e-3);
    assert_true(s.worst_pp <= 4.0 * LSB_N + 1e-9); /* two channels' dither */
    assert_true(low >= 0.2 - p_pass / KS - 0.005);
    cl_free(&c);
}

/* fig. 6.22 complete controller: every hold settles < 1 mN or ends with
 * anti-overload holding a wire at Fmax; peak <= Fmax + 0.3 N (test_diff). */
static void test_fig6_22(void **state)
{
    (void)state;
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig6.22", s_thermal), 0);
    const double fmax_n = 3.3;
    int held = 0, settled = 0, ao = 0, failed = 0;
    size_t i = 1;
    while (i < c.n) {
        size_t j = i;
        while (j + 1 < c.n && c.ref[j + 1] == c.ref[i]) {
            ++j;
        }
        if ((double)(j + 1 - i) / c.rate >= 0.5 && fabs(c.ref[i] - c.ref[i - 1]) > 1e-6) {
            const size_t w = (size_t)(0.05 * c.rate), a = j + 1 - w;
            double err = 0.0;
            int aoa = 0;
            for (size_t k = a; k <= j; ++k) {
                err = fmax(err, fabs(c.ref[i] - c.fm_diff[k]));
                aoa |= c.p_ao[k] < 0.0;
            }
            held++;
            if (err < 1e-3) {
                settled++;
            } else if (aoa) {
                ao++;
            } else {
                failed++;
            }
        }
        i = j + 1;
    }
    const double peak = fmax(met_max(c.f_l, 0, c.n), met_max(c.f_r, 0, c.n));
    printf("fig6.22 thermal: %d holds, %d settled < 1 mN, %d at Fmax by anti-overload, %d failed; peak %.3f N\n",
           held, settled, ao, failed, peak);
    assert_true(held >= 6);
    assert_int_equal(failed, 0);
    assert_true(peak <= fmax_n + 0.3);
    cl_free(&c);
}

/* fig. 6.18, 2 Hz 5 N p-p sine with rapid heating (6.3.2): the bed
 * tracked it (error amplitude 0.02 N) with mean wire forces of ~4.5 N,
 * "only with wire forces over 3 N", and did not trip the 9 N overload.
 * Asserted: no fault over the run, and in the second half (10 periods
 * after the 3 s settle, half of them) mean wire forces over 3 N; the
 * error amplitude is printed against the bed's 0.02 N (docs/results.md). */
static void test_fig6_18(void **state)
{
    (void)state;
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig6.18", s_thermal), 0);
    const size_t h = c.n / 2;
    unsigned fault = 0;
    double err = 0.0, mean_l = 0.0, mean_r = 0.0;
    for (size_t i = 0; i < c.n; ++i) {
        fault = c.fault[i] > fault ? c.fault[i] : fault;
    }
    for (size_t i = h; i < c.n; ++i) {
        err = fmax(err, fabs(c.ref[i] - c.fm_diff[i]));
        mean_l += c.f_l[i];
        mean_r += c.f_r[i];
    }
    mean_l /= (double)(c.n - h);
    mean_r /= (double)(c.n - h);
    const double peak = fmax(met_max(c.f_l, 0, c.n), met_max(c.f_r, 0, c.n));
    printf("fig6.18 thermal: error amplitude (2nd half) %.1f mN (exp. 20 mN), mean wire "
           "%.2f / %.2f N (exp. ~4.5 N), peak %.2f N, fault %u\n",
           1e3 * err, mean_l, mean_r, peak, fault);
    assert_int_equal(fault, 0);
    assert_true(mean_l > 3.0 && mean_r > 3.0);
    cl_free(&c);
}

/* fig. 7.4 position steps: steady error <= 1 encoder count (7.3.1). */
static void test_fig7_4(void **state)
{
    (void)state;
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig7.4", s_thermal), 0);
    steps_t s = {0};
    s.y = c.theta;
    cl_each_step(&c, 1.0, s_step, &s);
    printf("fig7.4 thermal: rise %.3f..%.3f s (exp. 0.2 s), steady err %.4f deg, pp %.4f deg\n",
           s.best_rise, s.worst_rise, s.worst_err, s.worst_pp);
    assert_true(s.n >= 3);
    assert_true(s.worst_err <= 360.0 / 8192.0 + 1e-9);
    cl_free(&c);
}

/* The thesis's comparisons that the thermal plant is built for: mean
 * wire forces of fig. 6.17 (exp. ~1 N, model 2.5 N) and the peak forces
 * of fig. 6.16; printed for docs/results.md, and every scenario runs. */
static void test_all_scenarios_run(void **state)
{
    (void)state;
    static const char *const names[] = {
        "fig5.4", "fig5.5", "fig5.6", "fig5.7", "fig5.7b", "fig5.7c", "fig5.7d", "fig5.8",
        "fig5.9", "fig6.5", "fig6.6", "fig6.10", "fig6.14", "fig6.16", "fig6.17", "fig6.17b",
        "fig6.18", "fig6.20", "fig6.21", "fig6.22", "fig6.24", "fig6.25", "fig6.25b", "fig6.26",
        "fig6.26b", "fig7.4", "fig7.5", "fig7.7", "fig7.7b", "fig7.8", "fig7.9", "fig7.9b",
        "fig7.9c", "fig7.11", "fig7.12", "fig7.12b", "fig7.12c"};
    for (size_t k = 0; k < sizeof names / sizeof names[0]; ++k) {
        cl_trace_t c;
        assert_int_equal(cl_run(&c, names[k], s_thermal), 0);
        const size_t h = c.n / 2;
        double mean_l = 0, mean_r = 0;
        unsigned fault = 0;
        for (size_t i = h; i < c.n; ++i) {
            mean_l += c.f_l[i];
            mean_r += c.f_r[i];
            fault = c.fault[i] > fault ? c.fault[i] : fault;
        }
        mean_l /= (double)(c.n - h);
        mean_r /= (double)(c.n - h);
        printf("%-9s thermal: peak wire %.3f N, mean wire (2nd half) %.3f / %.3f N, "
               "peak temp %.1f C, fault %u\n",
               names[k], fmax(met_max(c.f_l, 0, c.n), met_max(c.f_r, 0, c.n)), mean_l, mean_r,
               fmax(met_max(c.temp_l, 0, c.n), met_max(c.temp_r, 0, c.n)), fault);
        assert_true(c.n > 0);
        assert_int_equal(fault, 0); /* docs/results.md: every scenario runs fault-free */
        cl_free(&c);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fig5_4),
        cmocka_unit_test(test_fig6_16),
        cmocka_unit_test(test_fig6_22),
        cmocka_unit_test(test_fig6_18),
        cmocka_unit_test(test_fig7_4),
        cmocka_unit_test(test_all_scenarios_run),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
