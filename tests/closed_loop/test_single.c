/* Closed loop, single wire (thesis chapter 5; docs/results.md "Single wire"),
 * thesis plant, noise off. Every bound cites the thesis figure it reproduces. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "cl_run.h"

/* One 16-bit load-cell code over +-9 N (docs/plant.md): 18 N / 65536. */
#define LSB_N (18.0 / 65536.0)

typedef struct {
    int k;
    double rise[3];
    double overshoot[3];
    double err[3];
    double pp[3];
} steps_t;

static void s_collect(const cl_trace_t *c, size_t i0, size_t i1, double from,
                      double to, void *user)
{
    steps_t *st = user;
    if (to < from || st->k >= 3) {
        return; /* only the upward steps 0.01 -> 1, 2, 3 N */
    }
    const double hold = (double)(i1 - i0) / c->rate;
    const met_step_t m = met_step(c->fm_l, i0, i1, from, to, 0.98, hold * 0.25, c->rate);
    st->rise[st->k] = m.rise_s;
    st->overshoot[st->k] = m.overshoot;
    st->err[st->k] = m.steady_err;
    st->pp[st->k] = m.steady_pp;
    st->k++;
}

static void test_fig5_4_steps(void **state)
{
    (void)state;
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig5.4", NULL), 0);
    steps_t st;
    memset(&st, 0, sizeof st);
    cl_each_step(&c, 0.5, s_collect, &st);
    assert_int_equal(st.k, 3);
    /* fig. 5.4(a), simulated rise (0 -> 98 %): 0.1, 0.2, 0.33 s; the
     * foundation issue allows +-20 %. */
    const double thesis_rise[3] = {0.10, 0.20, 0.33};
    for (int i = 0; i < 3; ++i) {
        printf("step %d N: rise %.3f s (thesis %.2f), overshoot %.2f %%, "
               "steady err %.3f mN, pp %.3f mN\n",
               i + 1, st.rise[i], thesis_rise[i], 100 * st.overshoot[i],
               1e3 * st.err[i], 1e3 * st.pp[i]);
        assert_true(st.rise[i] >= 0.8 * thesis_rise[i]);
        assert_true(st.rise[i] <= 1.2 * thesis_rise[i]);
        /* 5.2.1: maximum overshoot < 5 %. */
        assert_true(st.overshoot[i] < 0.05);
        /* 5.2.1: steady-state error < 0.001 N. */
        assert_true(st.err[i] < 1e-3);
        /* No limit cycle (5.2.1): with noise off the only motion left is
         * the 12-bit DAC / 16-bit ADC quantisation dither, at most 2 ADC
         * codes peak to peak. */
        assert_true(st.pp[i] <= 2.0 * LSB_N + 1e-9);
    }
    cl_free(&c);
}

/* fig. 5.7: sine tracking error, command minus the measured (filtered)
 * force, after the start-up transient (t >= 2 s). */
static double s_sine_err(const char *scn)
{
    cl_trace_t c;
    assert_int_equal(cl_run(&c, scn, NULL), 0);
    const double e = met_max_abs_diff(c.ref, c.fm_l, cl_idx(&c, 2.0), c.n);
    printf("%s: max |ref - measured| after 2 s = %.3f mN\n", scn, 1e3 * e);
    cl_free(&c);
    return e;
}

static void test_fig5_7_sines(void **state)
{
    (void)state;
    /* 1 Hz, c + 0.2 sin: error <= 0.001 N (fig. 5.7(c), (e)). */
    assert_true(s_sine_err("fig5.7") <= 1.0e-3);
    assert_true(s_sine_err("fig5.7b") <= 1.0e-3);
    /* 2 Hz, c + 0.1 sin: the model predicts ~0.0012 N (fig. 5.7(d), (f));
     * the bound is that reading of the figure plus a quarter, 1.5 mN. */
    assert_true(s_sine_err("fig5.7c") <= 1.5e-3);
    assert_true(s_sine_err("fig5.7d") <= 1.5e-3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fig5_4_steps),
        cmocka_unit_test(test_fig5_7_sines),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
