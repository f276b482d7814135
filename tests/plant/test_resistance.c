/* Resistance against heating power, slow sweep up and down at about 1 N
 * pretension (a 1 N dead load on the doubled wire), as fig. 6.12 of the
 * thesis: ~94 ohm cold, ~81.4 ohm fully transformed (+-3 ohm, issue),
 * a hysteresis loop on the way back, and a cooling branch that rises
 * above the cold value near 0.8 W (the R-phase, 6.3.2). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "th_util.h"

#define NB 41 /* 0.1 W bins, 0 .. 4 W */

static void test_fig6_12_sweep(void **state)
{
    (void)state;
    th_coef_t c;
    th_wire_t w;
    th_setup(&c, &w);
    const double sigma = 1.0 / (2.0 * c.area); /* 1 N on two strands */
    const double pmax = 4.0, ramp_s = 200.0;   /* 0.02 W/s: quasi-static next to tau ~ 1 s */
    const long n = (long)(ramp_s * TH_RATE);
    double r_up[NB], r_dn[NB];
    /* The first tick applies the load (a real step in length and R). */
    th_wire_step_stress(&c, &w, 0.0, sigma);
    double r_cold = 0, r_min = 1e9, max_jump = 0, prev = w.r_ohm;
    double cross_w = -1.0, r_dn_max = 0.0;
    for (long k = 0; k < 2 * n; ++k) {
        const int up = k < n;
        const double p = up ? pmax * (double)k / n : pmax * (double)(2 * n - k) / n;
        /* Power as delivered (V I), the wire's own R: the sweep's x-axis. */
        th_wire_step_stress(&c, &w, sqrt(p / w.r_ohm), sigma);
        const double r = w.r_ohm;
        max_jump = fmax(max_jump, fabs(r - prev));
        prev = r;
        r_min = fmin(r_min, r);
        const int bin = (int)lround(p * 10.0);
        if (k % 500 == 0 && bin >= 0 && bin < NB) {
            (up ? r_up : r_dn)[bin] = r;
        }
        if (up && p >= 0.1 && r_cold == 0) {
            r_cold = r; /* fig. 6.12 starts at 0.1 W: below it R is unreliable */
        }
        if (!up) {
            if (r > r_cold && cross_w < 0 && p < 2.0) {
                cross_w = p;
            }
            r_dn_max = fmax(r_dn_max, r);
        }
    }
    printf("P (W)   R up   R down (ohm)\n");
    for (int b = 0; b < NB; b += 2) {
        printf("%4.1f  %6.2f  %6.2f\n", b / 10.0, r_up[b], r_dn[b]);
    }
    printf("cold %.2f ohm, lowest %.2f ohm, cooling branch above cold from %.2f W "
           "(peak %.2f ohm), largest step %.4f ohm/tick\n",
           r_cold, r_min, cross_w, r_dn_max, max_jump);
    /* fig. 6.12 (issue: +-3 ohm). */
    assert_true(fabs(r_cold - 94.0) <= 3.0);
    assert_true(fabs(r_min - 81.4) <= 3.0);
    /* Hysteresis: at the same power the cooling wire is still partly
     * austenite, so R is lower on the way back through the transformation
     * (by more than 10 % of the 12.6 ohm swing somewhere). */
    double gap = 0.0;
    for (int b = 10; b <= 25; ++b) {
        gap = fmax(gap, r_up[b] - r_dn[b]);
    }
    printf("largest heating-cooling gap %.2f ohm\n", gap);
    assert_true(gap > 1.26);
    /* R-phase cross-over of the cold value near 0.8 W (6.3.2); we allow
     * +-0.2 W, two of the 0.1 W steps the bed's R reading was unreliable
     * below. */
    assert_true(cross_w >= 0.6 && cross_w <= 1.0);
    assert_true(r_dn_max > r_cold + 0.5);
    /* No jumps: R moves continuously (less than 0.05 ohm per tick). */
    assert_true(max_jump < 0.05);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fig6_12_sweep),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
