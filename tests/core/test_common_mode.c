/* Unit tests for the common-mode terms:
 *   anti-slack (fig. 6.7)     P_as = S(Ks (Fmin - min(FL, FR))), Fmin 0.2 N,
 *                             Ks 20 W/N, S = eq. 6.2 with a = 0.3 W;
 *   anti-overload (fig. 6.19) P_ao = min(0, Ko (Fmax - max(FL, FR))),
 *                             Fmax 3.3 N, Ko 80 W/N.
 * Forces Q22 N, powers Q22 W, gains Q16.
 *
 * Tolerances against the exact formulas with the ideal parameters:
 *   Ks, Ko are whole numbers: exact in Q16.
 *   Fmin/Fmax and the test force each rounded to Q22: 0.5 + 0.5 LSB of
 *   force, times the gain (20 or 80) -> 20 / 80 LSB of power; product
 *   rounding 0.5 LSB.
 *   Anti-slack then goes through S: its slope is <= 1 and its own error is
 *   SS_TOL = 1.12 LSB (derived in test_softsat.c).
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "ctl_common_mode.h"

#define A_W 0.3
#define FMIN 0.2
#define KS 20.0
#define FMAX 3.3
#define KO 80.0
#define AS_TOL (KS * 1.0 + 0.5 + 1.12) /* Q22 LSB, see above */
#define AO_TOL (KO * 1.0 + 0.5)        /* Q22 LSB, see above */

static double s_soft(double p)
{
    if (p <= -4.0 * A_W) {
        return 0.0;
    }
    if (p <= 4.0 * A_W) {
        return (p + 4.0 * A_W) * (p + 4.0 * A_W) / (16.0 * A_W);
    }
    return p;
}

static void s_setup(ctl_antislack_coef_t *as, ctl_antioverload_coef_t *ao,
                    ctl_softsat_coef_t *ss)
{
    assert_int_equal(ctl_softsat_design(ss, A_W), 0);
    as->fmin_q22 = tq(FMIN, 22);
    as->ks_q16 = tq(KS, 16);
    ao->fmax_q22 = tq(FMAX, 22);
    ao->ko_q16 = tq(KO, 16);
}

static double s_as_exact_lsb(double fl, double fr)
{
    return s_soft(KS * (FMIN - fmin(fl, fr))) / LSB_Q22;
}

static void test_antislack_points(void **state)
{
    (void)state;
    ctl_antislack_coef_t as;
    ctl_antioverload_coef_t ao;
    ctl_softsat_coef_t ss;
    s_setup(&as, &ao, &ss);
    /* Both wires well above Fmin: Ks (Fmin - F) <= -4a, i.e. F >= Fmin +
     * 4a/Ks = 0.26 N -> exactly zero. */
    assert_int_equal(ctl_antislack(&as, &ss, tq(1.0, 22), tq(1.0, 22)), 0);
    assert_int_equal(ctl_antislack(&as, &ss, tq(3.0, 22), tq(0.5, 22)), 0);
    assert_int_equal(ctl_antislack(&as, &ss, tq(0.27, 22), tq(0.27, 22)), 0);
    /* Exactly at Fmin: S(0) = a = 0.3 W (only S's own error: Fmin_q22 is
     * the very value compared against, deficit 0 exactly). */
    ASSERT_NEAR(ctl_antislack(&as, &ss, as.fmin_q22, as.fmin_q22), A_W / LSB_Q22, 1.12);
    ASSERT_NEAR(ctl_antislack(&as, &ss, tq(2.0, 22), as.fmin_q22), A_W / LSB_Q22, 1.12);
    /* The slacker wire decides: min(FL, FR). */
    ASSERT_NEAR(ctl_antislack(&as, &ss, tq(0.1, 22), tq(2.0, 22)), s_as_exact_lsb(0.1, 2.0), AS_TOL);
    ASSERT_NEAR(ctl_antislack(&as, &ss, tq(2.0, 22), tq(0.1, 22)), s_as_exact_lsb(2.0, 0.1), AS_TOL);
    /* 0.1 N below Fmin: 20 * 0.1 = 2 W > 4a -> linear part, 2 W. */
    ASSERT_NEAR(ctl_antislack(&as, &ss, tq(0.1, 22), tq(0.1, 22)), 2.0 / LSB_Q22, AS_TOL);
    /* Slack wire (zero force): 4 W. */
    ASSERT_NEAR(ctl_antislack(&as, &ss, 0, tq(1.0, 22)), 4.0 / LSB_Q22, AS_TOL);
    /* On the spline: F = 0.21 (deficit -0.2 W), 0.19 (+0.2 W), 0.25. */
    const double fs[] = {0.19, 0.21, 0.25, 0.15, 0.145};
    for (size_t i = 0; i < sizeof fs / sizeof fs[0]; ++i) {
        ASSERT_NEAR(ctl_antislack(&as, &ss, tq(fs[i], 22), tq(3.0, 22)),
                    s_as_exact_lsb(fs[i], 3.0), AS_TOL);
    }
    /* Never negative, monotone non-increasing in the smaller force. */
    int32_t prev = INT32_MAX;
    for (int32_t f = tq(-1.0, 22); f <= tq(1.0, 22); f += 4099) {
        const int32_t p = ctl_antislack(&as, &ss, f, tq(5.0, 22));
        assert_true(p >= 0);
        assert_true(p <= prev);
        prev = p;
    }
    /* Extreme inputs saturate instead of wrapping. */
    assert_true(ctl_antislack(&as, &ss, INT32_MIN, INT32_MIN) > tq(100.0, 22));
    assert_int_equal(ctl_antislack(&as, &ss, INT32_MAX, INT32_MAX), 0);
}

static void test_antioverload(void **state)
{
    (void)state;
    ctl_antislack_coef_t as;
    ctl_antioverload_coef_t ao;
    ctl_softsat_coef_t ss;
    s_setup(&as, &ao, &ss);
    /* Below Fmax: exactly zero. */
    assert_int_equal(ctl_antioverload(&ao, tq(1.0, 22), tq(0.2, 22)), 0);
    assert_int_equal(ctl_antioverload(&ao, tq(3.29, 22), tq(3.29, 22)), 0);
    assert_int_equal(ctl_antioverload(&ao, tq(-9.0, 22), tq(0.0, 22)), 0);
    assert_int_equal(ctl_antioverload(&ao, ao.fmax_q22, 0), 0); /* at Fmax */
    /* Above: -Ko (F - Fmax), from the larger force. 3.5 N -> -16 W. */
    ASSERT_NEAR(ctl_antioverload(&ao, tq(3.5, 22), tq(1.0, 22)), -16.0 / LSB_Q22, AO_TOL);
    ASSERT_NEAR(ctl_antioverload(&ao, tq(1.0, 22), tq(3.5, 22)), -16.0 / LSB_Q22, AO_TOL);
    ASSERT_NEAR(ctl_antioverload(&ao, tq(4.0, 22), tq(3.5, 22)), -56.0 / LSB_Q22, AO_TOL);
    /* Linear above Fmax: against the quantised Fmax only the product
     * rounds (Ko exact in Q16): 0.5 LSB. */
    for (int32_t d = 1; d < tq(2.0, 22); d = d * 3 + 7) {
        const int32_t f = ao.fmax_q22 + d;
        ASSERT_NEAR(ctl_antioverload(&ao, f, 0), -KO * d, 0.5);
        ASSERT_NEAR(ctl_antioverload(&ao, 0, f), -KO * d, 0.5);
    }
    /* One LSB above Fmax is already (slightly) negative: no dead band. */
    assert_true(ctl_antioverload(&ao, ao.fmax_q22 + 1, 0) < 0);
    /* Saturates for absurd forces instead of wrapping positive. */
    assert_int_equal(ctl_antioverload(&ao, INT32_MAX, 0), INT32_MIN);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_antislack_points),
        cmocka_unit_test(test_antioverload),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
