/* Rapid heating and wire temperature on the fig. 6.16 steps (thermal
 * plant): the thesis's rule (eq. 6.3, Plo 2.92 W below Rt = 85 ohm, Phi
 * 14.4 W above Rramp = 90 ohm) against a plain 14.4 W cap with no
 * resistance rule (rapid.plo = rapid.phi = 14.4).
 *
 * 1. fig6.16 itself (locked, intact bed): the two are the same run. A
 *    locked wire cannot shorten, so its martensite fraction is pinned by
 *    its length and force, xi = (eps0 - sigma/E)/epsl >= 0.7, and R =
 *    81.4 + 12.6 xi stays above Rramp: eq. 6.3 always allows Phi. Its
 *    temperature is tied to its force by the stress shift (T ~ Af +
 *    sigma/Cs on the heating branch), so the force loop bounds it: ~111 C
 *    at the ~4.7 N peaks either way. Asserted: R never below Rramp, equal
 *    peaks, both below the damage threshold.
 * 2. tests/plant/fig6.16slack.scn (the same steps, the left anchor
 *    slipped in by the whole 16 mm stroke at 0.3 s): the case eq. 6.3
 *    exists for, a wire past Af
 *    whose heat no longer buys force. The loop asks for Phi; R passes
 *    Rramp 63 ms after the slip and eq. 6.3's ramp brings the ceiling to
 *    Plo as R reaches Rt (0.21 s), while the plain cap keeps 14.4 W until
 *    the supervisor's own over-temperature check trips. Asserted: the rule
 *    keeps both wires below the damage threshold, the cap takes the slack
 *    wire above it, and the rule really engaged (true R below Rt).
 *
 * Damage threshold (docs/plant.md, "damage threshold"): 150 C. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "cl_run.h"

#define T_DAMAGE_C 150.0 /* docs/plant.md, "damage threshold" */
#define RRAMP_OHM 90.0   /* rapid.rramp default (eq. 6.3) */
#define RT_OHM 85.0      /* rapid.rt default (eq. 6.3) */

static void s_run(const char *scn, const char *const *sets, double *tpeak,
                  double *fpeak)
{
    cl_trace_t c;
    assert_int_equal(cl_run(&c, scn, sets), 0);
    *tpeak = fmax(met_max(c.temp_l, 0, c.n), met_max(c.temp_r, 0, c.n));
    *fpeak = fmax(met_max(c.f_l, 0, c.n), met_max(c.f_r, 0, c.n));
    cl_free(&c);
}

/* The plant's true resistance, lowest over a run (what eq. 6.3 acts on). */
typedef struct {
    double rmin;
} rctx_t;

static void s_rsink(void *ctx, const sim_tick_t *tk)
{
    rctx_t *r = ctx;
    r->rmin = fmin(r->rmin, fmin(tk->plant->r_ohm[0], tk->plant->r_ohm[1]));
}

static double s_rmin(const char *scn, const char *extra1, const char *extra2)
{
    static sim_setup_t su;
    char err[256];
    assert_int_equal(sim_setup_init(&su, scn, err, sizeof err), 0);
    su.plant_kind = SIM_PLANT_THERMAL;
    if (extra1 != NULL) {
        assert_int_equal(sim_setup_set(&su, "rapid.plo", extra1, err, sizeof err), 0);
        assert_int_equal(sim_setup_set(&su, "rapid.phi", extra2, err, sizeof err), 0);
    }
    rctx_t r = {1e9};
    assert_true(sim_run(&su, s_rsink, &r, err, sizeof err) > 0);
    return r.rmin;
}

static void test_fig6_16_temperature(void **state)
{
    (void)state;
    const char *rule[] = {"plant=thermal", NULL};
    const char *cap[] = {"plant=thermal", "rapid.plo=14.4", "rapid.phi=14.4", NULL};
    double t_rule, t_cap, f_rule, f_cap;
    s_run("fig6.16", rule, &t_rule, &f_rule);
    s_run("fig6.16", cap, &t_cap, &f_cap);
    const double r_rule = s_rmin("fig6.16", NULL, NULL);
    const double r_cap = s_rmin("fig6.16", "14.4", "14.4");
    printf("fig6.16 thermal, rapid heating rule: peak %.1f C, lowest R %.2f ohm, peak force %.3f N\n",
           t_rule, r_rule, f_rule);
    printf("fig6.16 thermal, plain 14.4 W cap:   peak %.1f C, lowest R %.2f ohm, peak force %.3f N\n",
           t_cap, r_cap, f_cap);
    printf("damage threshold %.0f C: on the locked, intact bed the force loop bounds "
           "the temperature either way (see the file comment)\n", T_DAMAGE_C);
    /* The cause: the rule never sees R below Rramp on a locked wire. */
    assert_true(r_rule >= RRAMP_OHM && r_cap >= RRAMP_OHM);
    /* Hence the same run, and the same peak temperature (within 2 K). */
    assert_true(fabs(t_rule - t_cap) < 2.0);
    /* Both below the damage threshold, above Af (78 C): rapid heating
     * does take the active wire through the whole transformation range. */
    assert_true(t_rule < T_DAMAGE_C && t_cap < T_DAMAGE_C);
    assert_true(t_rule > 78.0);
}

/* tests/plant/fig6.16slack.scn, found next to this file. */
static const char *s_slack_path(void)
{
    static char path[1024];
    const char *f = __FILE__;
    const char *slash = strrchr(f, '/');
    const int dir = slash != NULL ? (int)(slash - f) : 1;
    const int n = snprintf(path, sizeof path, "%.*s/fig6.16slack.scn", dir,
                           slash != NULL ? f : ".");
    assert_true(n > 0 && (size_t)n < sizeof path);
    return path;
}

/* The slipped wire: the rule against the plain cap. */
static void test_fig6_16_slack(void **state)
{
    (void)state;
    const char *scn = s_slack_path();
    const char *rule[] = {"plant=thermal", NULL};
    const char *cap[] = {"plant=thermal", "rapid.plo=14.4", "rapid.phi=14.4", NULL};
    cl_trace_t c;
    assert_int_equal(cl_run(&c, scn, rule), 0);
    const double tl_rule = met_max(c.temp_l, 0, c.n), tr_rule = met_max(c.temp_r, 0, c.n);
    cl_free(&c);
    assert_int_equal(cl_run(&c, scn, cap), 0);
    const double tl_cap = met_max(c.temp_l, 0, c.n), tr_cap = met_max(c.temp_r, 0, c.n);
    cl_free(&c);
    const double r_rule = s_rmin(scn, NULL, NULL);
    printf("fig6.16slack thermal, rapid heating rule: peak left %.1f C, right %.1f C, "
           "lowest R %.2f ohm\n", tl_rule, tr_rule, r_rule);
    printf("fig6.16slack thermal, plain 14.4 W cap:   peak left %.1f C, right %.1f C\n",
           tl_cap, tr_cap);
    /* The rule engaged: the slack wire transformed fully (R well below
     * Rt = 85 ohm, towards the 81.4 ohm of fig. 6.12). */
    assert_true(r_rule < RT_OHM);
    /* The thesis's claim, on the case it is about. */
    assert_true(tl_rule < T_DAMAGE_C && tr_rule < T_DAMAGE_C);
    assert_true(tl_cap > T_DAMAGE_C);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fig6_16_temperature),
        cmocka_unit_test(test_fig6_16_slack),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
