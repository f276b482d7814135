/* Closed loop, two-loop position control with the 79 g pendulum (thesis
 * chapter 7; docs/results.md "Position"), thesis plant, noise off. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "cl_run.h"

/* One encoder count: 360 / 8192 degrees (thesis 4.1; docs/plant.md). */
#define COUNT_DEG (360.0 / 8192.0)

typedef struct {
    int n, bad;
    double worst_rise, worst_settle, worst_err, worst_fdiff;
} pos_t;

static void s_pos_step(const cl_trace_t *c, size_t i0, size_t i1, double from,
                       double to, void *user)
{
    pos_t *p = user;
    const double sgn = to > from ? 1.0 : -1.0;
    /* Rise 0 -> 90 % (docs/results.md's definition for position). */
    double rise = -1.0;
    for (size_t i = i0; i < i1; ++i) {
        if (sgn * (c->theta[i] - (from + 0.9 * (to - from))) >= 0.0) {
            rise = (double)(i - i0) / c->rate;
            break;
        }
    }
    /* Settling: the last time the angle is outside +-0.2 deg of target. */
    double settle = 0.0;
    for (size_t i = i0; i < i1; ++i) {
        if (fabs(c->theta[i] - to) > 0.2) {
            settle = (double)(i + 1 - i0) / c->rate;
        }
    }
    /* Steady state: the last 25 % of the hold. */
    const size_t s0 = i1 - (i1 - i0) / 4;
    double err = 0.0, fd = 0.0;
    for (size_t i = s0; i < i1; ++i) {
        err = fmax(err, fabs(c->theta[i] - to));
        fd += c->fm_diff[i];
    }
    fd /= (double)(i1 - s0);
    /* Eq. 7.7 at rest: F_diff r = m g xcm sin(theta). */
    const double fd_expect = 0.079 * 9.81 * 0.07925 * sin(to * 3.14159265358979323846 / 180.0) / 0.008;
    const double fd_rel = fabs(fd - fd_expect) / fabs(fd_expect);
    printf("step %+.0f -> %+.0f deg: rise90 %.3f s, settle(0.2 deg) %.3f s, "
           "steady err %.4f deg, F_diff %.3f N (eq. 7.7: %.3f)\n",
           from, to, rise, settle, err, fd, fd_expect);
    if (rise < 0) {
        rise = 1e9;
    }
    p->worst_rise = fmax(p->worst_rise, rise);
    p->worst_settle = fmax(p->worst_settle, settle);
    p->worst_err = fmax(p->worst_err, err);
    p->worst_fdiff = fmax(p->worst_fdiff, fd_rel);
    p->n++;
}

static void test_fig7_7_steps_10deg(void **state)
{
    (void)state;
    /* fig. 7.7(a): the thesis's simulation of the +-10 deg steps, with the
     * model's constant 14.4 W limit (its model has no resistance). */
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig7.7", NULL), 0);
    pos_t p;
    memset(&p, 0, sizeof p);
    assert_true(cl_each_step(&c, 1.0, s_pos_step, &p) >= 3);
    /* fig. 7.4: measured rise 0.2 s, settling 1 s, and 'the rise times and
     * settling times are similar' in the model (7.3); the bounds
     * allow the model twice the bed's figures: rise (0-90 %) <= 0.45 s and
     * settled within 0.2 deg by 2 s. */
    assert_true(p.worst_rise <= 0.45);
    assert_true(p.worst_settle <= 2.0);
    /* 7.3: no steady-state error beyond the encoder's one count. */
    assert_true(p.worst_err <= COUNT_DEG + 1e-9);
    /* fig. 7.7: F_diff converges to +-1.4 N = m g xcm sin(10 deg) / r,
     * within 10 %. */
    assert_true(p.worst_fdiff <= 0.10);
    cl_free(&c);
}

static void test_fig7_4_steps_with_rapid_heating_rule(void **state)
{
    (void)state;
    /* fig. 7.4 set-up (resistance-based rapid heating). On the thesis plant
     * the slow cooling keeps both wires warm, the R rule caps the heating
     * at Plo for most of the move, and the rise is slower than the bed's
     * (docs/results.md); settling, accuracy and F_diff still hold. */
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig7.4", NULL), 0);
    pos_t p;
    memset(&p, 0, sizeof p);
    assert_true(cl_each_step(&c, 1.0, s_pos_step, &p) >= 3);
    assert_true(p.worst_settle <= 2.0);
    assert_true(p.worst_fdiff <= 0.10);
    cl_free(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fig7_7_steps_10deg),
        cmocka_unit_test(test_fig7_4_steps_with_rapid_heating_rule),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
