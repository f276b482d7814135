/* Closed loop, antagonistic pair, pulley locked (thesis chapter 6;
 * docs/results.md "Antagonistic pair"), thesis plant, noise off. Every bound
 * cites the thesis figure. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "cl_run.h"

typedef struct {
    int n;
    double worst_rise;
    double best_rise;
} rise_t;

static void s_rise(const cl_trace_t *c, size_t i0, size_t i1, double from,
                   double to, void *user)
{
    rise_t *r = user;
    const met_step_t m = met_step(c->fm_diff, i0, i1, from, to, 0.98, 0.5, c->rate);
    if (r->n == 0 || m.rise_s > r->worst_rise || m.rise_s < 0) {
        r->worst_rise = m.rise_s < 0 ? 1e9 : m.rise_s;
    }
    if (r->n == 0 || m.rise_s < r->best_rise) {
        r->best_rise = m.rise_s;
    }
    r->n++;
}

static void test_fig6_16_rapid_heating(void **state)
{
    (void)state;
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig6.16", NULL), 0);
    rise_t r = {0, 0, 0};
    assert_true(cl_each_step(&c, 1.0, s_rise, &r) >= 2);
    const size_t i0 = cl_idx(&c, 0.5);
    const double peak = fmax(met_max(c.f_l, i0, c.n), met_max(c.f_r, i0, c.n));
    const double low = fmin(met_min(c.f_l, i0, c.n), met_min(c.f_r, i0, c.n));
    printf("fig6.16: rise %.3f..%.3f s, peak wire force %.3f N, lowest %.3f N\n",
           r.best_rise, r.worst_rise, peak, low);
    /* +-2.5 N steps with Phi 14.4 W: the thesis measured 0.1 s (fig. 6.16).
     * On the thesis plant the fastest possible rise, heating at 14.4 W
     * from 0.2 N while the other wire cools from 2.7 N with T = 0.7579 s,
     * is 0.152 s; the bound allows the PID's approach to that floor
     * 0.03 s (a fifth of it) more. */
    assert_true(r.worst_rise <= 0.18);
    /* Passive wire held at Fmin = 0.2 N by anti-slack (fig. 6.16(c)); the
     * proportional anti-slack settles at or above Fmin because S(0) = a. */
    assert_true(low >= 0.2 - 0.005);
    /* Peak individual forces 'approximately 4.8 N' (fig. 6.16 exp.), 'almost
     * 5 N' (fig. 6.14 sim.): within +-0.5 N of 4.8 N. */
    assert_true(peak > 4.3 && peak < 5.3);
    cl_free(&c);
}

static void test_fig6_10_no_rapid_heating(void **state)
{
    (void)state;
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig6.10", NULL), 0);
    rise_t r = {0, 0, 0};
    assert_true(cl_each_step(&c, 1.0, s_rise, &r) >= 2);
    printf("fig6.10: rise %.3f..%.3f s (thesis 0.8 s)\n", r.best_rise, r.worst_rise);
    /* fig. 6.10: rise about 0.8 s at the 0.18 A limit; issue: +-20 %. */
    assert_true(r.best_rise >= 0.64 && r.worst_rise <= 0.96);
    cl_free(&c);
}

typedef struct {
    int held, settled, ao_excused, failed;
} settle_t;

static void s_settle(const cl_trace_t *c, size_t i0, size_t i1, double from,
                     double to, void *user)
{
    (void)from;
    settle_t *s = user;
    /* The setpoint is held when the last 50 ms of the hold are within
     * 1 mN; anti-overload holding a wire at Fmax excuses it (issue). */
    const size_t w = (size_t)(0.05 * c->rate);
    const size_t a = i1 > i0 + w ? i1 - w : i0;
    double err = 0.0;
    int ao = 0;
    for (size_t i = a; i < i1; ++i) {
        err = fmax(err, fabs(to - c->fm_diff[i]));
        ao |= c->p_ao[i] < 0.0;
    }
    s->held++;
    if (err < 1e-3) {
        s->settled++;
    } else if (ao) {
        s->ao_excused++;
    } else {
        s->failed++;
        printf("fig6.22: hold at t=%.3f to %.2f N ends %.3f mN off, no anti-overload\n",
               (double)i0 / c->rate, to, 1e3 * err);
    }
}

static void test_fig6_22_complete(void **state)
{
    (void)state;
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig6.22", NULL), 0);
    settle_t s = {0, 0, 0, 0};
    cl_each_step(&c, 0.5, s_settle, &s);
    const double peak = fmax(met_max(c.f_l, 0, c.n), met_max(c.f_r, 0, c.n));
    printf("fig6.22: %d holds, %d settled < 1 mN, %d held at Fmax by anti-overload, "
           "%d failed; peak wire force %.3f N\n",
           s.held, s.settled, s.ao_excused, s.failed, peak);
    assert_true(s.held >= 6);
    assert_true(s.settled >= 2);
    assert_int_equal(s.failed, 0);
    /* Fmax = 3.3 N in fig. 6.22; no wire beyond it by more than 0.3 N. */
    assert_true(peak <= 3.3 + 0.3);
    cl_free(&c);
}

/* Anti-overload placements (thesis 6.3.3 and 8.2.2) on fig. 6.22: the
 * thesis's (outside the saturation loop) lets the passive wire fall below
 * Fmin; ours (inside) keeps the anti-slack working. Chatter: reversals of
 * a heating current larger than 5 mA (25 DAC codes) while overloaded.
 * Both run on the bed model, with the bed's two-way slack (plant.twoway =
 * 0.3 N, as fig6.5/fig6.6 set it; docs/plant.md "Slack"): the comparison is
 * a bed one. The switchings were seen on the bed (fig. 6.21(d)), not in the
 * G(s) simulation (fig. 6.20), and 8.2.2 proposes the placement against
 * them; the passive wire the thesis's placement cuts below Fmin goes slack
 * there (6.3.1), which is where that placement's extra reversals come from
 * (docs/results.md, "Anti-overload chatter"). */
static void s_ao_measure(int mode, double *low, double *peak, long *chatter)
{
    char set[32];
    snprintf(set, sizeof set, "antioverload.mode=%d", mode);
    const char *sets[] = {set, "plant.twoway=0.3", NULL};
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig6.22", sets), 0);
    const size_t i0 = cl_idx(&c, 1.0);
    *low = fmin(met_min(c.f_l, i0, c.n), met_min(c.f_r, i0, c.n));
    *peak = fmax(met_max(c.f_l, 0, c.n), met_max(c.f_r, 0, c.n));
    long ch = 0;
    size_t i = 0;
    while (i < c.n) {
        while (i < c.n && !(c.p_ao[i] < 0.0)) {
            ++i;
        }
        size_t j = i;
        while (j < c.n && c.p_ao[j] < 0.0) {
            ++j;
        }
        ch += met_reversals(c.i_l, i, j, 5e-3) + met_reversals(c.i_r, i, j, 5e-3);
        i = j;
    }
    *chatter = ch;
    cl_free(&c);
}

static void test_antioverload_placements(void **state)
{
    (void)state;
    double low1, peak1, low2, peak2;
    long ch1, ch2;
    s_ao_measure(1, &low1, &peak1, &ch1);
    s_ao_measure(2, &low2, &peak2, &ch2);
    printf("fig6.22 anti-overload thesis placement: lowest wire %.3f N, peak %.3f N, chatter %ld\n",
           low1, peak1, ch1);
    printf("fig6.22 anti-overload inside saturation: lowest wire %.3f N, peak %.3f N, chatter %ld\n",
           low2, peak2, ch2);
    /* 6.4: with the thesis's placement the passive wire drops below the
     * 0.2 N it held before; inside the saturation loop it stays at Fmin. */
    assert_true(low1 < 0.2 - 0.05);
    assert_true(low2 >= 0.2 - 0.005);
    /* Neither placement overshoots Fmax = 3.3 N by more than 0.3 N, and
     * ours does not chatter more than the thesis's (on the bed model; on
     * G(s) alone at 5 kHz it does: docs/results.md). */
    assert_true(peak2 <= 3.6 && peak1 <= 3.6);
    assert_true(ch2 <= ch1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fig6_16_rapid_heating),
        cmocka_unit_test(test_fig6_10_no_rapid_heating),
        cmocka_unit_test(test_fig6_22_complete),
        cmocka_unit_test(test_antioverload_placements),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
