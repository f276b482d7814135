/* At its defaults the thesis plant is the thesis's model (docs/plant.md):
 * on fig. 5.4 under the controller, the wire force is G(s) = 1.7/(0.7579 s
 * + 1) (eq. 4.15) of the power P = I^2 Rnom the amplifier delivered
 * (Rnom = 90 ohm, 4.2.2), with nothing added. The bed's two-way slack
 * (plant.twoway, docs/plant.md "Slack") is shown to be what the comparison
 * would catch. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "cl_run.h"

/* Largest |F - G(s) P| over the logged run. The model is stepped exactly
 * for a power held over each tick (zero-order hold, as the DAC holds it):
 * F[n+1] = a F[n] + (1 - a) K P[n], a = exp(-dt/T), from the run's own
 * force at t = 0. The force logged at tick n is the plant's after it was
 * stepped with that tick's current. */
static double s_max_dev(const char *const *sets, double *at_s)
{
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig5.4", sets), 0);
    const double k = 1.7, t = 0.7579, rnom = 90.0;
    const double a = exp(-1.0 / (c.rate * t));
    double fm = c.f_l[0], worst = 0.0;
    *at_s = 0.0;
    for (size_t n = 1; n < c.n; ++n) {
        const double p = c.i_l[n - 1] * c.i_l[n - 1] * rnom;
        fm = a * fm + (1.0 - a) * k * p;
        const double d = fabs(c.f_l[n] - fm);
        if (d > worst) {
            worst = d;
            *at_s = c.t[n];
        }
    }
    cl_free(&c);
    return worst;
}

static void test_fig5_4_is_gs(void **state)
{
    (void)state;
    double at, at_slack;
    const double dev = s_max_dev(NULL, &at);
    const char *slack[] = {"plant.twoway=0.3", NULL};
    const double dev_slack = s_max_dev(slack, &at_slack);
    printf("fig5.4, thesis plant at defaults: max |F - G(s) P| = %.3g N (t = %.3f s); "
           "with the bed's slack (plant.twoway = 0.3): %.1f mN (t = %.3f s)\n",
           dev, at, 1e3 * dev_slack, at_slack);
    /* Bound: the only difference between the two computations is the
     * current. The telemetry's is the core's code -> A conversion
     * (ctl_cal_code_current: code times A/code held in Q32, result in Q24),
     * off the amplifier's code * 0.8 A / 4095 by at most code 2^-33 +
     * 2^-24 A; the plant's G step is the same exact update in double. So
     * dP <= 2 I Rnom dI, largest at the 5 W ceiling (5.1.3), I = sqrt(5 W /
     * 90 ohm), and the lag passes at most its DC gain K dP to the force:
     * 1.4e-5 N, 5 % of one 0.27 mN load-cell code. */
    const double imax = sqrt(5.0 / 90.0);
    const double code = imax / (0.8 / 4095.0);
    const double di = code * ldexp(1.0, -33) + ldexp(1.0, -24);
    const double bound = 1.7 * 2.0 * imax * 90.0 * di;
    assert_true(dev <= bound);
    /* The comparison sees the slack: it would fail by orders of magnitude. */
    assert_true(dev_slack > 1000.0 * bound);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_fig5_4_is_gs)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
