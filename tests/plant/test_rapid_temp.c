/* Rapid heating and wire temperature on the fig. 6.16 steps (thermal
 * plant): the thesis's rule (eq. 6.3, Plo 2.92 W below Rt = 85 ohm, Phi
 * 14.4 W above Rramp = 90 ohm) against a plain 14.4 W cap with no
 * resistance rule (rapid.plo = rapid.phi = 14.4).
 *
 * Finding (docs/results.md, "thermal plant"): on the locked bed the two
 * are the same. A locked wire cannot shorten, so its martensite fraction
 * is pinned by its length and force, xi = (eps0 - sigma/E)/epsl >= 0.7,
 * and R = 81.4 + 12.6 xi stays above Rramp: eq. 6.3 always allows Phi.
 * The temperature is tied to the force through the stress shift
 * (T ~ Af + sigma/Cs on the heating branch), so with the wire forces the
 * controller allows (~4.4 N) the wire peaks near 108 C either way, below
 * the damage threshold we derive (docs/plant.md: 150 C). The test asserts
 * the cause (R never below Rramp, so the rule never limits), the equality
 * of the two peaks, and that both stay below the threshold. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "cl_run.h"

#define T_DAMAGE_C 150.0 /* docs/plant.md, "damage threshold" */
#define RRAMP_OHM 90.0   /* rapid.rramp default (eq. 6.3) */

static void s_run(const char *const *sets, double *tpeak, double *fpeak)
{
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig6.16", sets), 0);
    *tpeak = fmax(met_max(c.temp_l, 0, c.n), met_max(c.temp_r, 0, c.n));
    *fpeak = fmax(met_max(c.f_l, 0, c.n), met_max(c.f_r, 0, c.n));
    cl_free(&c);
}

/* The plant's true resistance, lowest over a run (what eq. 6.3 acts on). */
typedef struct {
    double rmin;
} s_rctx_t;

static void s_rsink(void *ctx, const sim_tick_t *tk)
{
    s_rctx_t *r = ctx;
    r->rmin = fmin(r->rmin, fmin(tk->plant->r_ohm[0], tk->plant->r_ohm[1]));
}

static double s_rmin(const char *extra1, const char *extra2)
{
    static sim_setup_t su;
    char err[256];
    assert_int_equal(sim_setup_init(&su, "fig6.16", err, sizeof err), 0);
    su.plant_kind = SIM_PLANT_THERMAL;
    if (extra1 != NULL) {
        assert_int_equal(sim_setup_set(&su, "rapid.plo", extra1, err, sizeof err), 0);
        assert_int_equal(sim_setup_set(&su, "rapid.phi", extra2, err, sizeof err), 0);
    }
    s_rctx_t r = {1e9};
    assert_true(sim_run(&su, s_rsink, &r, err, sizeof err) > 0);
    return r.rmin;
}

static void test_fig6_16_temperature(void **state)
{
    (void)state;
    const char *rule[] = {"plant=thermal", NULL};
    const char *cap[] = {"plant=thermal", "rapid.plo=14.4", "rapid.phi=14.4", NULL};
    double t_rule, t_cap, f_rule, f_cap;
    s_run(rule, &t_rule, &f_rule);
    s_run(cap, &t_cap, &f_cap);
    const double r_rule = s_rmin(NULL, NULL), r_cap = s_rmin("14.4", "14.4");
    printf("fig6.16 thermal, rapid heating rule: peak %.1f C, lowest R %.2f ohm, peak force %.3f N\n",
           t_rule, r_rule, f_rule);
    printf("fig6.16 thermal, plain 14.4 W cap:   peak %.1f C, lowest R %.2f ohm, peak force %.3f N\n",
           t_cap, r_cap, f_cap);
    printf("damage threshold %.0f C: the thesis's claim that the cap overheats does not "
           "reproduce on the locked bed (see the file comment)\n", T_DAMAGE_C);
    /* The cause: the rule never sees R below Rramp on a locked wire. */
    assert_true(r_rule >= RRAMP_OHM && r_cap >= RRAMP_OHM);
    /* Hence the same run, and the same peak temperature (within 2 K). */
    assert_true(fabs(t_rule - t_cap) < 2.0);
    /* Both below the damage threshold, above Af (78 C): rapid heating
     * does take the active wire through the whole transformation range. */
    assert_true(t_rule < T_DAMAGE_C && t_cap < T_DAMAGE_C);
    assert_true(t_rule > 78.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fig6_16_temperature),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
