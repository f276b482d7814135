/* The heat balance's loss term (plant_thermal.c, step 2), checked at steady
 * state against the closed form written out here from the parameters:
 * P = h A (1 + s (dT - dT_ref)) dT + e sb A (T^4 - Ta^4), with s =
 * thermal.h_slope (0.004 /K by default; docs/plant.md) and, with thermal.forced,
 * the forced-air h and no slope (forced convection does not depend on the
 * wire-to-room difference the way free convection does).
 *
 * A wire held at constant current and force settles where the Joule power
 * equals the loss; there the residual of the closed form must vanish to
 * the settling error (the heat balance's tau ~ 1 s, 20 s held: e^-20 of
 * the initial offset, far below the 1e-4 relative bound). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "th_util.h"

#define SB 5.670374419e-8 /* Stefan-Boltzmann, W/(m^2 K^4) */

static int s_key(const char *key)
{
    for (int j = 0; j < (int)PL_P_COUNT; ++j) {
        if (strcmp(plant_param_defs[j].key, key) == 0) {
            return j;
        }
    }
    fail_msg("no key %s", key);
    return -1;
}

/* Steady state at i_a and 1 N; returns the relative residual of the
 * closed-form balance, and the temperature. */
static double s_residual(const plant_params_t *p, double i_a, double *temp_c)
{
    th_coef_t c;
    th_wire_t w;
    th_coef_init(&c, p, TH_RATE);
    th_wire_init(&c, &w);
    const double sigma = 1.0 / (2.0 * c.area);
    for (long k = 0; k < (long)(20 * TH_RATE); ++k) {
        th_wire_step_stress(&c, &w, i_a, sigma);
    }
    const double d = p->v[s_key("thermal.d")], len = p->v[s_key("thermal.len")];
    const double surface = M_PI * d * len;
    const int forced = p->v[s_key("thermal.forced")] > 0.5f;
    const double h = forced ? p->v[s_key("thermal.h_forced")] : p->v[s_key("thermal.h")];
    const double slope = forced ? 0.0 : p->v[s_key("thermal.h_slope")];
    const double ta = p->v[s_key("plant.ambient")];
    const double dt = w.temp_c - ta;
    const double tk = w.temp_c + 273.15, tak = ta + 273.15;
    const double loss = h * surface * (1.0 + slope * (dt - p->v[s_key("thermal.h_dtref")])) * dt +
                        p->v[s_key("thermal.emis")] * SB * surface *
                            (tk * tk * tk * tk - tak * tak * tak * tak);
    *temp_c = w.temp_c;
    return (w.p_w - loss) / w.p_w;
}

static void test_free_and_forced(void **state)
{
    (void)state;
    /* none, the lone-wire correlation's, the default's */
    const double slopes[] = {0.0, 0.0024, 0.004};
    for (int forced = 0; forced < 2; ++forced) {
        for (size_t k = 0; k < sizeof slopes / sizeof slopes[0]; ++k) {
            plant_params_t p;
            plant_params_defaults(&p);
            p.v[s_key("thermal.h_slope")] = (float)slopes[k];
            p.v[s_key("thermal.forced")] = (float)forced;
            double t_c;
            const double res = s_residual(&p, 0.18, &t_c);
            printf("forced %d, h_slope %.4f /K: 180 mA steady %.2f C, balance residual %.2e\n",
                   forced, slopes[k], t_c, res);
            assert_true(fabs(res) < 1e-4);
        }
    }
    /* The slope acts: at 60 mA (dT ~ 10-15 K, far below dT_ref = 70 K) h
     * is ~14 % lower with 0.0024 /K, so the wire runs hotter. */
    plant_params_t p0, p1;
    plant_params_defaults(&p0);
    p0.v[s_key("thermal.h_slope")] = 0.0f; /* the default has a slope of its own */
    p1 = p0;
    p1.v[s_key("thermal.h_slope")] = 0.0024f;
    double t0, t1;
    (void)s_residual(&p0, 0.06, &t0);
    (void)s_residual(&p1, 0.06, &t1);
    printf("60 mA: steady %.2f C (h_slope 0) vs %.2f C (h_slope 0.0024)\n", t0, t1);
    assert_true(t1 > t0 + 0.5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_free_and_forced),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
