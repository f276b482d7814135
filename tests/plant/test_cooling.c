/* Large-signal cooling: with the power removed after a 2 N hold (pulley
 * locked), the force falls faster than G(s) = 1.7/(0.7579 s + 1) predicts,
 * as the thesis observed on the bed (5.2.2, 6.6, 8.2.1). G predicts
 * F(t) = 2 exp(-t / 0.7579): 50 % at 0.525 s, 10 % at 1.745 s. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "th_util.h"

static void test_power_off_after_2n(void **state)
{
    (void)state;
    th_coef_t c;
    th_wire_t w;
    th_setup(&c, &w);
    (void)th_hold_locked(&c, &w, 2.0, 30.0);
    const double f0 = th_wire_force(&c, &w);
    double t50 = -1, t10 = -1;
    for (long k = 0; k < (long)(5 * TH_RATE); ++k) {
        th_wire_step_strain(&c, &w, 0.0, c.eps0);
        const double f = th_wire_force(&c, &w), t = (double)(k + 1) / TH_RATE;
        if (t50 < 0 && f <= 0.5 * f0) {
            t50 = t;
        }
        if (t10 < 0 && f <= 0.1 * f0) {
            t10 = t;
        }
    }
    const double g50 = 0.7579 * log(2.0), g10 = 0.7579 * log(10.0);
    printf("power off at %.3f N: 50 %% in %.3f s (G: %.3f s), 10 %% in %.3f s (G: %.3f s)\n",
           f0, t50, g50, t10, g10);
    assert_true(t50 > 0 && t50 < g50);
    assert_true(t10 > 0 && t10 < g10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_power_off_after_2n),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
