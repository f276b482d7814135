/* Limit of stability of the single-wire force loop (thesis 5.1.3): raising
 * Kp with Ti and Td fixed, the thesis's model breaks into a limit cycle at
 * Kp = 150 (period 0.019 s) and the bed at Kp = 135 (0.023 s); 'the model
 * predicts the onset of limit cycles to within 10 % of the actual system'. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "cl_run.h"

/* A sustained oscillation at the 1 N hold of fig. 5.4: at least 20
 * reversals larger than 4 load-cell codes (1.1 mN, above the quantisation
 * dither) within the last second. */
static int s_oscillates(double kp, double *period_s)
{
    char set[40];
    snprintf(set, sizeof set, "force.kp=%g", kp);
    const char *sets[] = {set, NULL};
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig5.4", sets), 0);
    const size_t i0 = cl_idx(&c, 2.0), i1 = cl_idx(&c, 3.0);
    const long rev = met_reversals(c.fm_l, i0, i1, 4.0 * 18.0 / 65536.0);
    *period_s = rev > 0 ? 2.0 * (double)(i1 - i0) / c.rate / (double)rev : 0.0;
    cl_free(&c);
    return rev >= 20;
}

static void test_onset_of_limit_cycles(void **state)
{
    (void)state;
    double onset = -1.0, period = 0.0;
    for (double kp = 100.0; kp <= 200.0; kp += 2.5) {
        double p;
        const int osc = s_oscillates(kp, &p);
        if (osc) {
            onset = kp;
            period = p;
            break;
        }
    }
    printf("limit cycle onset: Kp = %.1f W/N, period %.4f s "
           "(thesis model 150 / 0.019 s, bed 135 / 0.023 s)\n", onset, period);
    /* The thesis gains (Kp 70) are stable. */
    double p70;
    assert_false(s_oscillates(70.0, &p70));
    /* Within 10 % of the bed's Kp = 135 (the claim of 5.1.3). */
    assert_true(onset >= 0.9 * 135.0 && onset <= 1.1 * 135.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_onset_of_limit_cycles)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
