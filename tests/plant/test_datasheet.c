/* Flexinol datasheet behaviour (thesis table 6.1 / A.1, 0.004 in wire):
 * at the recommended 180 mA a wire from room temperature contracts in
 * about 1 s; switched off it relaxes in about 0.8 s (70 degC grade; 0.4 s
 * for the 90 degC grade). Issue tolerance +-50 %.
 *
 * Protocol, as Dynalloy's table reads (a cycle: "current for 1 second
 * contraction", then the "off time"): 180 mA from cold until 90 % of the
 * stroke, then off until 90 % of the stroke is back. The stroke is the
 * cold length minus the length 180 mA held long gives. Dynalloy calls the
 * times approximate ("room temperatures, air currents, and heat sinking
 * ... vary") and, for its springs, leaves the last 0.5 % of deformation
 * out, so 90 % is the usual reading. Load: the bed's 1 N pretension
 * (64 MPa per strand) and Dynalloy's 172 MPa pull rating (2.7 N doubled).
 *
 * Finding (docs/results.md, "Refit of the thermal parameters"): Dynalloy's 1 s is the *adiabatic* time of
 * its own heat capacity (837 J/(kg K)) and latent heat (24.2 kJ/kg), so
 * with those constants no still-air convection gives it (3.7 s at h =
 * 150). The plant's defaults take the specific heat between Dulong-Petit
 * and Dynalloy (620), half the latent heat and a convection coefficient
 * that rises with the wire's temperature; then both times hold. Asserted
 * here: what physics guarantees (energy conservation of the heat balance
 * at every scanned point, no contraction faster than adiabatic heating,
 * 180 mA completes the transformation at both loads, both motions inside
 * 5 tau) and both datasheet bounds at the bed's load. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "th_util.h"

#define I_DS_A 0.18  /* Dynalloy's 180 mA for 1 s contraction, 0.004 in */
#define FRAC 0.9     /* share of the stroke that counts as done */

typedef struct {
    double stroke, t_hot_c, t_on_s, t_off_s, t90_c;
    int energy_ok;
} cycle_t;

/* One datasheet cycle at force f_n (load-cell reading of the doubled
 * wire) on the wire model with coefficients c. */
static cycle_t s_cycle(const th_coef_t *c, double f_n)
{
    cycle_t r = {0.0, 0.0, -1.0, -1.0, 0.0, 1};
    th_wire_t w;
    th_wire_init(c, &w);
    const double rate = 1.0 / c->dt;
    const double sigma = f_n / (2.0 * c->area);
    for (long k = 0; k < (long)(2 * rate); ++k) {
        th_wire_step_stress(c, &w, 0.0, sigma);
    }
    const double eps_cold = w.eps;
    th_wire_t hot = w;
    for (long k = 0; k < (long)(30 * rate); ++k) {
        th_wire_step_stress(c, &hot, I_DS_A, sigma);
    }
    r.t_hot_c = hot.temp_c;
    const double eps_hot = hot.eps;
    r.stroke = eps_cold - eps_hot;
    /* Energy check: heat delivered >= sensible + latent heat taken up
     * (the losses are >= 0 while the wire is above ambient). */
    const double mc = c->dt / c->dt_over_mc;
    const double t0 = w.temp_c, xi0 = w.xi;
    double e_in = 0.0;
    for (long k = 0; k < (long)(10 * rate); ++k) {
        th_wire_step_stress(c, &w, I_DS_A, sigma);
        e_in += w.p_w * c->dt;
        const double stored = mc * ((w.temp_c - t0) + c->latent_k * (xi0 - w.xi));
        if (e_in < stored * (1.0 - 1e-6) - 1e-9) {
            r.energy_ok = 0;
        }
        if (w.eps <= eps_cold - FRAC * r.stroke) {
            r.t_on_s = (double)(k + 1) / rate;
            r.t90_c = w.temp_c;
            break;
        }
    }
    for (long k = 0; k < (long)(10 * rate); ++k) {
        th_wire_step_stress(c, &w, 0.0, sigma);
        if (w.eps >= eps_hot + FRAC * r.stroke) {
            r.t_off_s = (double)(k + 1) / rate;
            break;
        }
    }
    return r;
}

static void test_contract_relax(void **state)
{
    (void)state;
    th_coef_t c;
    th_wire_t w;
    th_setup(&c, &w);
    const double mc = c.dt / c.dt_over_mc;
    const double tau = mc / c.ha;
    for (int load = 0; load < 2; ++load) {
        const double f_n = load == 0 ? 1.0 : 172e6 * 2.0 * c.area;
        const double sigma = f_n / (2.0 * c.area);
        const cycle_t r = s_cycle(&c, f_n);
        /* Adiabatic time to the state the model reaches at 90 %: the heat
         * the wire stores on the way, at the cold wire's 180 mA power
         * (the most it ever takes: R only falls on heating). */
        const double p_max = I_DS_A * I_DS_A * w.r_ohm;
        const double t_ad = mc * ((r.t90_c - c.ambient_c) + c.latent_k * FRAC) / p_max;
        printf("180 mA at %.2f N (%.0f MPa): stroke %.2f %%, steady %.1f C; contracts "
               "(90 %%) in %.3f s (datasheet 1 s; adiabatic %.3f s), relaxes (90 %%) in "
               "%.3f s (datasheet 0.8 s, 70 C grade)\n",
               f_n, 1e-6 * sigma, 100 * r.stroke, r.t_hot_c, r.t_on_s, t_ad, r.t_off_s);
        assert_true(r.energy_ok);
        /* No contraction faster than adiabatic heating; both motions end. */
        assert_true(r.t_on_s > t_ad && r.t_on_s < 5.0 * tau + 1.0);
        assert_true(r.t_off_s > 0.0 && r.t_off_s < 5.0 * tau);
        /* 180 mA "can be left on" and completes the transformation (steady
         * state above the stress-shifted Af) at the bed's load and at
         * Dynalloy's rated 172 MPa. */
        printf("steady %.1f C vs stress-shifted Af %.1f C\n", r.t_hot_c,
               c.af + sigma * c.inv_cs);
        assert_true(r.t_hot_c > c.af + sigma * c.inv_cs);
        if (load == 0) {
            /* The datasheet's contraction (+-50 % of 1 s) and relaxation
             * (+-50 % of 0.8 s), at the bed's load. */
            assert_true(r.t_on_s >= 0.5 && r.t_on_s <= 1.5);
            assert_true(r.t_off_s >= 0.4 && r.t_off_s <= 1.2);
            printf("datasheet bounds at 1 N: contraction and relaxation met\n");
        }
    }
}

static int s_key(const char *key)
{
    for (int j = 0; j < (int)PL_P_COUNT; ++j) {
        if (strcmp(plant_param_defs[j].key, key) == 0) {
            return j;
        }
    }
    return -1;
}

/* How the two datasheet times move around the defaults: h from 80 to 250
 * W/(m^2 K) (free convection of a 100 um wire: 120-140 by correlation,
 * docs/plant.md), all four transformation temperatures shifted together by
 * -25 ... +5 K (the LT/HT grades and the stress at which Dynalloy quotes
 * them), latent heat 12.1 or 24.2 kJ/kg (half or all of Dynalloy's value),
 * load 1 N or 2.7 N. Printed (docs/results.md quotes it); asserted: the
 * heat balance conserves energy at every point, and the defaults' point
 * (h, no shift, 12.1 kJ/kg, 1 N) meets both times. Run at 2 kHz (the heat
 * balance's tau ~ 1 s). */
static void test_scan(void **state)
{
    (void)state;
    const double hs[] = {80.0, 100.0, 115.0, 150.0, 200.0, 250.0};
    const double shift[] = {-25.0, -15.0, -5.0, 0.0, 5.0};
    const double lat[] = {12100.0, 24200.0};
    const double load[] = {1.0, 2.7};
    const char *tkeys[] = {"thermal.as", "thermal.af", "thermal.ms", "thermal.mf"};
    const int ih = s_key("thermal.h"), il = s_key("thermal.latent");
    assert_true(ih >= 0 && il >= 0);
    int both_any = 0, points = 0, energy_bad = 0, default_both = -1;
    plant_params_t pd;
    plant_params_defaults(&pd);
    printf("h W/m2K  dT K  L kJ/kg  F N  steady C  on s  off s\n");
    for (size_t a = 0; a < sizeof hs / sizeof hs[0]; ++a) {
        for (size_t b = 0; b < sizeof shift / sizeof shift[0]; ++b) {
            for (size_t l = 0; l < 2; ++l) {
                for (size_t q = 0; q < 2; ++q) {
                    plant_params_t p;
                    plant_params_defaults(&p);
                    p.v[ih] = (float)hs[a];
                    p.v[il] = (float)lat[l];
                    for (int t = 0; t < 4; ++t) {
                        const int k = s_key(tkeys[t]);
                        assert_true(k >= 0);
                        p.v[k] += (float)shift[b];
                    }
                    th_coef_t c;
                    th_coef_init(&c, &p, 2000.0);
                    const cycle_t r = s_cycle(&c, load[q]);
                    const int both = r.t_on_s >= 0.5 && r.t_on_s <= 1.5 &&
                                     r.t_off_s >= 0.4 && r.t_off_s <= 1.2;
                    both_any += both;
                    if ((float)hs[a] == pd.v[ih] && shift[b] == 0.0 &&
                        (float)lat[l] == pd.v[il] && load[q] == 1.0) {
                        default_both = both;
                    }
                    energy_bad += !r.energy_ok;
                    points++;
                    printf("%7.0f %5.0f %8.1f %4.1f %9.1f %6.3f %6.3f%s\n", hs[a], shift[b],
                           1e-3 * lat[l], load[q], r.t_hot_c, r.t_on_s, r.t_off_s,
                           both ? "  both met" : "");
                }
            }
        }
    }
    printf("%d points: %d meet both datasheet times\n", points, both_any);
    /* The heat balance conserves energy everywhere in the scanned space. */
    assert_int_equal(energy_bad, 0);
    /* The scan passed through the defaults, and they meet both times. */
    assert_int_equal(default_both, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_contract_relax),
        cmocka_unit_test(test_scan),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
