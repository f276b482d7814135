/* Limit of stability of the single-wire force loop (thesis 5.1.3): raising
 * Kp with Ti and Td fixed, the thesis's model breaks into a limit cycle at
 * Kp = 150 (period 0.019 s) and the bed at Kp = 135 (0.023 s); 'the model
 * predicts the onset of limit cycles to within 10 % of the actual system'. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <unistd.h>

#include "cl_run.h"

/* Large-signal onset: a sustained oscillation at the 1 N hold of fig. 5.4
 * after the 0.01 -> 1 N step: at least 20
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
    printf("limit cycle onset after a 1 N step: Kp = %.1f W/N, period %.4f s "
           "(thesis model 150 / 0.019 s, bed 135 / 0.023 s)\n", onset, period);
    /* The thesis gains (Kp 70) are stable. */
    double p70;
    assert_false(s_oscillates(70.0, &p70));
    /* Within 10 % of the bed's Kp = 135 (the claim of 5.1.3). */
    assert_true(onset >= 0.9 * 135.0 && onset <= 1.1 * 135.0);
}

/* Retuning mid-run through the configuration double buffer: the loop
 * holds 1 N with the thesis's Kp = 70 until t = 2 s, then Kp jumps to kp.
 * Starting from a settled loop, only the quantisation dither perturbs it,
 * so this finds the linear limit of stability (small-signal), while the
 * fig. 5.4 step above excites a large, saturating oscillation. */
static long s_retune_reversals(double kp, long *before, double *period_s)
{
    char path[] = "/tmp/sma_retune_XXXXXX";
    const int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    assert_non_null(f);
    fprintf(f, "name = retune\nmode = single\nduration = 4\nsettle = 1\n"
               "set antislack.enable = 0\nset antioverload.mode = 0\n"
               "ref 0 hold 1.0\nchange 2.0 force.kp = %g\n", kp);
    fclose(f);
    cl_trace_t c;
    assert_int_equal(cl_run(&c, path, NULL), 0);
    remove(path);
    const double h = 4.0 * 18.0 / 65536.0; /* 4 load-cell codes */
    *before = met_reversals(c.fm_l, cl_idx(&c, 1.0), cl_idx(&c, 2.0), h);
    const long after = met_reversals(c.fm_l, cl_idx(&c, 3.0), cl_idx(&c, 4.0), h);
    *period_s = after > 0 ? 2.0 / (double)after : 0.0;
    cl_free(&c);
    return after;
}

static void test_live_retune_and_linear_onset(void **state)
{
    (void)state;
    double onset = -1.0, period = 0.0;
    for (double kp = 120.0; kp <= 220.0; kp += 2.5) {
        long before;
        double p;
        const long after = s_retune_reversals(kp, &before, &p);
        /* The change takes effect at t = 2 s, not before. */
        assert_int_equal(before, 0);
        if (after >= 20) {
            onset = kp;
            period = p;
            break;
        }
    }
    printf("linear limit of stability (retuned from a settled loop): Kp = %.1f W/N, "
           "period %.4f s (thesis model 150 / 0.019 s)\n", onset, period);
    /* The thesis's model: Kp = 150 (5.1.3); ours reproduces it within 10 %. */
    assert_true(onset >= 0.9 * 150.0 && onset <= 1.1 * 150.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_onset_of_limit_cycles),
                                       cmocka_unit_test(test_live_retune_and_linear_onset)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
