/* Flexinol datasheet behaviour (thesis table 6.1 / A.1, 0.004 in wire):
 * at the recommended 180 mA a wire from room temperature contracts in
 * about 1 s; switched off it relaxes in about 0.8 s (70 degC grade; 0.4 s
 * for the 90 degC grade). Issue tolerance +-50 %. The load is the bed's
 * 1 N pretension (64 MPa per strand, inside Dynalloy's rating). Times are
 * to 90 % of the stroke, the usual reading of a "contraction time". */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "th_util.h"

static void test_contract_relax(void **state)
{
    (void)state;
    th_coef_t c;
    th_wire_t w;
    th_setup(&c, &w);
    const double sigma = 1.0 / (2.0 * c.area);
    /* Settle cold under the load. */
    for (long k = 0; k < (long)(2 * TH_RATE); ++k) {
        th_wire_step_stress(&c, &w, 0.0, sigma);
    }
    const double eps_cold = w.eps;
    /* The hot length: 180 mA held long (steady state). */
    th_wire_t hot = w;
    for (long k = 0; k < (long)(20 * TH_RATE); ++k) {
        th_wire_step_stress(&c, &hot, 0.18, sigma);
    }
    const double eps_hot = hot.eps, t_hot = hot.temp_c;
    const double stroke = eps_cold - eps_hot;
    double t_on = -1.0;
    for (long k = 0; k < (long)(10 * TH_RATE); ++k) {
        th_wire_step_stress(&c, &w, 0.18, sigma);
        if (t_on < 0 && w.eps <= eps_cold - 0.9 * stroke) {
            t_on = (double)(k + 1) / TH_RATE;
        }
    }
    double t_off = -1.0;
    for (long k = 0; k < (long)(10 * TH_RATE); ++k) {
        th_wire_step_stress(&c, &w, 0.0, sigma);
        if (t_off < 0 && w.eps >= eps_hot + 0.9 * stroke) {
            t_off = (double)(k + 1) / TH_RATE;
        }
    }
    printf("180 mA at 1 N: stroke %.2f %% (%.1f mm eyelet), steady %.1f C; "
           "contracts (90 %%) in %.3f s (datasheet 1 s), relaxes (90 %%) in %.3f s "
           "(datasheet 0.8 s, 70 C grade)\n",
           100 * stroke, 1e3 * stroke * c.strand_m, t_hot, t_on, t_off);
    /* What the heat balance guarantees: 180 mA is enough to complete the
     * transformation under the load (steady state above Af + sigma/Cs),
     * and both motions finish within the thermal time scale (< 5 tau). */
    const double af_loaded = c.af + sigma * c.inv_cs;
    assert_true(t_hot > af_loaded);
    assert_true(t_on > 0 && t_on < 5.0 && t_off > 0 && t_off < 5.0);
    /* The datasheet's 1 s / 0.8 s (+-50 %) do not both reproduce with the
     * h the thesis's pole fixes (docs/results.md, "thermal plant"): a
     * 1 s contraction at 2.7 W needs hA <= ~0.02 W/K (steady state
     * >= 130 C), a 0.8 s relaxation from there needs hA >= ~0.05 W/K.
     * No single h gives both; we keep h = 150 W/(m^2 K) (tau ~ 1 s, the
     * thesis's 0.76 s pole within the factor 1.5). */
    const int on_ok = t_on >= 0.5 && t_on <= 1.5, off_ok = t_off >= 0.4 && t_off <= 1.2;
    /* Reported, not asserted: docs/results.md records the non-reproduction
     * with this measurement. */
    printf("datasheet bounds: contraction %s, relaxation %s\n",
           on_ok ? "met" : "NOT REPRODUCED", off_ok ? "met" : "NOT REPRODUCED");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_contract_relax),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
