/* Cost and parameter checks of the thermal plant.
 *  - cost: the closed loop on the thermal plant costs at most twice the
 *    thesis plant's (issue), fig. 6.22's 16 s sequence, CPU time;
 *  - bad parameters are refused like every other key (sim_setup_set /
 *    sim_setup_validate: one line naming the key and its valid range). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "sim.h"

#define S_SIM_S 128.0 /* simulated s a run: ~0.1 s of CPU, well above clock()'s grain */

static double s_cpu(sim_plant_kind_t kind)
{
    static sim_setup_t su;
    char err[256];
    assert_int_equal(sim_setup_init(&su, "fig6.22", err, sizeof err), 0);
    su.plant_kind = kind;
    su.duration = S_SIM_S;
    const clock_t c0 = clock();
    assert_true(sim_run(&su, NULL, NULL, err, sizeof err) > 0);
    return (double)(clock() - c0) / CLOCKS_PER_SEC;
}

static int s_cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The two plants run in alternation and the ratio is taken pair by pair,
 * so that a load that comes and goes on the machine (a compiler on the
 * other core) slows both runs of a pair alike; the median of five pairs
 * drops a pair that a burst hit on one side only. A CI run once measured
 * 2.24 with the thesis plant's best run and the thermal plant's best run
 * minutes apart, both under different load. */
#define S_PAIRS 5

static void test_cost(void **state)
{
    (void)state;
    double ratio[S_PAIRS];
    for (int i = 0; i < S_PAIRS; ++i) {
        const double th = s_cpu(SIM_PLANT_THESIS), tm = s_cpu(SIM_PLANT_THERMAL);
        ratio[i] = tm / th;
        printf("fig6.22, %.0f s simulated after the settle, pair %d: thesis plant %.3f s CPU, "
               "thermal %.3f s (ratio %.2f)\n", S_SIM_S, i, th, tm, ratio[i]);
    }
    qsort(ratio, S_PAIRS, sizeof ratio[0], s_cmp);
    printf("median ratio %.2f (issue: at most 2)\n", ratio[S_PAIRS / 2]);
    assert_true(ratio[S_PAIRS / 2] <= 2.0);
}

static void s_bad(const char *key, const char *value, const char *expect_key)
{
    static sim_setup_t su;
    char err[512];
    assert_int_equal(sim_setup_init(&su, "fig6.16", err, sizeof err), 0);
    su.plant_kind = SIM_PLANT_THERMAL;
    int rc = sim_setup_set(&su, key, value, err, sizeof err);
    if (rc == 0) {
        rc = sim_setup_validate(&su, err, sizeof err);
    }
    printf("%s=%s -> %s\n", key, value, err);
    assert_int_equal(rc, -1);
    assert_non_null(strstr(err, expect_key));
    assert_non_null(strstr(err, "valid range"));
    assert_null(strchr(err, '\n'));
}

static void test_bad_params(void **state)
{
    (void)state;
    s_bad("plant.mass", "-1", "plant.mass");
    s_bad("thermal.mf", "60", "thermal.mf");   /* Mf > Ms = 52 */
    s_bad("thermal.as", "90", "thermal.as");   /* As > Af = 78 */
    s_bad("thermal.cp", "nan", "thermal.cp");
    s_bad("thermal.h", "-5", "thermal.h");
    s_bad("thermal.rf", "40", "thermal.rf");   /* Rf > Rs = 39 */
    s_bad("thermal.density", "inf", "thermal.density");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_params),
        cmocka_unit_test(test_cost),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
