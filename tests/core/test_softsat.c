/* Unit tests for the soft saturation S(p), thesis eq. 6.2, a = 0.3 W:
 *   S(p) = 0 (p <= -4a); (p + 4a)^2 / (16a) (-4a < p <= 4a); p (p > 4a).
 * Powers in Q22 W.
 *
 * Error bound of one evaluation against the exact eq. 6.2 at the ideal a
 * (SS_TOL, in Q22 LSB), from the operations in ctl_softsat.h:
 *   4a rounded to Q22: shifts t = p + 4a by <= 0.5 LSB, S' <= 1 -> 0.5
 *   t^2 rounded to Q22: 0.5 LSB(W^2) * 1/(16a) = 0.5 / 4.8       -> 0.105
 *   1/(16a) rounded to Q30: 0.5 * 2^-30 * t^2max, t^2max = (8a)^2 = 5.76 W^2
 *     -> 2.7e-9 W                                                   -> 0.012
 *   final rounding to Q22                                          -> 0.5
 *   total 1.117 LSB.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "ctl_softsat.h"
#include "q.h"

#define A_W 0.3
#define SS_TOL 1.12 /* Q22 LSB, derived above */

static double s_exact_lsb(double a, int32_t p_q22)
{
    const double p = fq(p_q22, 22U);
    double s;
    if (p <= -4.0 * a) {
        s = 0.0;
    } else if (p <= 4.0 * a) {
        s = (p + 4.0 * a) * (p + 4.0 * a) / (16.0 * a);
    } else {
        s = p;
    }
    return s / LSB_Q22;
}

static ctl_softsat_coef_t s_coef(double a)
{
    ctl_softsat_coef_t c;
    assert_int_equal(ctl_softsat_design(&c, a), 0);
    return c;
}

static void test_values_at_breakpoints(void **state)
{
    (void)state;
    const ctl_softsat_coef_t c = s_coef(A_W);
    const int32_t b = c.four_a_q22;
    /* 4a in Q22 is the rounded 1.2 W (0.5 LSB). */
    ASSERT_NEAR(b, 4.0 * A_W / LSB_Q22, 0.5);

    /* Lower breakpoint -4a and below: exactly zero. */
    assert_int_equal(ctl_softsat(&c, -b), 0);
    assert_int_equal(ctl_softsat(&c, -b - 1), 0);
    assert_int_equal(ctl_softsat(&c, INT32_MIN), 0);
    assert_int_equal(ctl_softsat(&c, tq(-5.0, 22)), 0);
    /* Just above -4a: (1 LSB)^2/(16a) ~ 0, i.e. within SS_TOL of 0. */
    ASSERT_NEAR(ctl_softsat(&c, -b + 1), s_exact_lsb(A_W, -b + 1), SS_TOL);
    ASSERT_NEAR(ctl_softsat(&c, -b + 1000), s_exact_lsb(A_W, -b + 1000), SS_TOL);

    /* Centre: S(0) = (4a)^2/(16a) = a. */
    ASSERT_NEAR(ctl_softsat(&c, 0), A_W / LSB_Q22, SS_TOL);
    /* Symmetric quarter points: S(+-2a) = (6a)^2/16a = 2.25a, (2a)^2/16a = 0.25a. */
    ASSERT_NEAR(ctl_softsat(&c, tq(2.0 * A_W, 22)), 2.25 * A_W / LSB_Q22, SS_TOL + 0.5);
    ASSERT_NEAR(ctl_softsat(&c, tq(-2.0 * A_W, 22)), 0.25 * A_W / LSB_Q22, SS_TOL + 0.5);

    /* Upper breakpoint 4a: S(4a) = 4a; above it S is the identity. */
    ASSERT_NEAR(ctl_softsat(&c, b), 4.0 * A_W / LSB_Q22, SS_TOL);
    assert_int_equal(ctl_softsat(&c, b + 1), b + 1);
    assert_int_equal(ctl_softsat(&c, tq(14.4, 22)), tq(14.4, 22));
    assert_int_equal(ctl_softsat(&c, INT32_MAX), INT32_MAX);
    ASSERT_NEAR(ctl_softsat(&c, b - 1), s_exact_lsb(A_W, b - 1), SS_TOL);
}

/* Finite-difference slopes around a breakpoint x0 with step h (Q22 LSB).
 * A one-sided difference of the quadratic over a step h has the bias
 * h/(16a) against the derivative at the breakpoint; the value error
 * SS_TOL at each of two points gives 2 SS_TOL / h; the Q30 rounding of
 * 1/(16a) scales the quadratic's slope by at most 0.5*2^-30*16a = 2.3e-9. */
static void s_check_slopes(const ctl_softsat_coef_t *c, int32_t x0, int32_t h,
                           double left_exact, double right_exact)
{
    const double left = (double)(ctl_softsat(c, x0) - ctl_softsat(c, x0 - h)) / h;
    const double right = (double)(ctl_softsat(c, x0 + h) - ctl_softsat(c, x0)) / h;
    const double tol = 2.0 * SS_TOL / h + 2.3e-9;
    ASSERT_NEAR(left, left_exact, tol);
    ASSERT_NEAR(right, right_exact, tol);
    /* Slope continuity: the jump is only the FD bias, h/(16a). */
    const double bias = (h * LSB_Q22) / (16.0 * A_W);
    ASSERT_NEAR(right - left, 0.0, bias + 2.0 * tol);
}

static void test_continuity_value_and_slope(void **state)
{
    (void)state;
    const ctl_softsat_coef_t c = s_coef(A_W);
    const int32_t b = c.four_a_q22;
    const int32_t steps[] = {1 << 16, 1 << 14, 1 << 12};
    for (size_t i = 0; i < sizeof steps / sizeof steps[0]; ++i) {
        const int32_t h = steps[i];
        const double bias = (h * LSB_Q22) / (16.0 * A_W);
        /* At +4a: left slope (quadratic) 1 - h/(16a), right slope 1. */
        s_check_slopes(&c, b, h, 1.0 - bias, 1.0);
        /* At -4a: left slope 0, right slope (quadratic) h/(16a). */
        s_check_slopes(&c, -b, h, 0.0, bias);
    }
    /* Value continuity: the jump across each breakpoint over one LSB is at
     * most one LSB of slope plus the rounding of the two values. */
    ASSERT_NEAR(ctl_softsat(&c, b + 1) - ctl_softsat(&c, b), 1.0, 2.0 * SS_TOL);
    ASSERT_NEAR(ctl_softsat(&c, -b + 1) - ctl_softsat(&c, -b), 0.0, 2.0 * SS_TOL);
}

static void test_monotone_fine_sweep(void **state)
{
    (void)state;
    const ctl_softsat_coef_t c = s_coef(A_W);
    const int32_t b = c.four_a_q22;
    int32_t prev = ctl_softsat(&c, -b - 5000);
    /* Every Q22 LSB from -4a - 5000 to 4a + 5000 (~10^7 points). */
    for (int32_t p = -b - 4999; p <= b + 5000; ++p) {
        const int32_t s = ctl_softsat(&c, p);
        if (s < prev) {
            print_error("S not monotone at p = %d: S(p-1) = %d > S(p) = %d\n",
                        p, prev, s);
            fail();
        }
        prev = s;
    }
}

static void test_accuracy_sweep(void **state)
{
    (void)state;
    const ctl_softsat_coef_t c = s_coef(A_W);
    const int32_t b = c.four_a_q22;
    for (int32_t p = -b - 1000; p <= b + 1000; p += 7) {
        ASSERT_NEAR(ctl_softsat(&c, p), s_exact_lsb(A_W, p), SS_TOL);
    }
}

/* S(p) - S(-p) = p on the quadratic (the soft split preserves the
 * differential power: P_L - P_R = P_diff); two evaluations -> 2 SS_TOL. */
static void test_split_preserves_difference(void **state)
{
    (void)state;
    const ctl_softsat_coef_t c = s_coef(A_W);
    const int32_t b = c.four_a_q22;
    for (int32_t p = -2 * b; p <= 2 * b; p += 101) {
        ASSERT_NEAR(ctl_softsat(&c, p) - ctl_softsat(&c, -p), p, 2.0 * SS_TOL);
    }
}

/* S(p) >= max(p, 0) (eq. 6.2: S(p) - p = (p - 4a)^2/(16a) >= 0 on the
 * quadratic). Checked exactly in integers, every LSB over [-4a, 4a]. */
static void test_lower_bound_max_p_0(void **state)
{
    (void)state;
    const ctl_softsat_coef_t c = s_coef(A_W);
    const int32_t b = c.four_a_q22;
    int32_t worst_p = 0;
    int32_t worst = 0;
    for (int32_t p = -b - 1000; p <= b + 1000; ++p) {
        const int32_t d = ctl_softsat(&c, p) - q_max(p, 0);
        if (d < worst) {
            worst = d;
            worst_p = p;
        }
    }
    if (worst < 0) {
        print_error("S(p) < max(p,0) by %d LSB at p = %d (4a = %d)\n", -worst,
                    worst_p, b);
    }
    assert_true(worst >= 0);
}

/* The interior's upper clamp is 4a itself (p <= 4a there): bit for bit
 * the form with max(p, 4a) it replaced, for a at the ends and middle of
 * its range (0.032, 0.3, 2.5 W): every p within 4096 LSB of -4a and of
 * 4a, both int32 ends, then 1 000 000 random p over (-4a - 2^20, 4a +
 * 2^20) and 1 000 000 over the whole int32 range. */
static int32_t s_softsat_max_form(const ctl_softsat_coef_t *c, int32_t p_q22)
{
    if (p_q22 <= -c->four_a_q22) {
        return 0;
    }
    if (p_q22 > c->four_a_q22) {
        return p_q22;
    }
    const int32_t t = p_q22 + c->four_a_q22;
    const int32_t t2 = q_mul_pos(t, t, 22U);
    const int32_t sv = q_mul_pos(t2, c->inv_16a_q30, 30U);
    return q_clamp(sv, 0, q_max(p_q22, c->four_a_q22));
}

static void test_equals_max_form(void **state)
{
    (void)state;
    const double as[] = {0.032, 0.3, 2.5};
    uint64_t seed = 0x853C49E6748FEA9BULL;
    for (size_t k = 0; k < sizeof as / sizeof as[0]; ++k) {
        const ctl_softsat_coef_t c = s_coef(as[k]);
        const int32_t fa = c.four_a_q22;
        for (int32_t d = -4096; d <= 4096; ++d) {
            assert_int_equal(ctl_softsat(&c, -fa + d), s_softsat_max_form(&c, -fa + d));
            assert_int_equal(ctl_softsat(&c, fa + d), s_softsat_max_form(&c, fa + d));
        }
        assert_int_equal(ctl_softsat(&c, INT32_MIN), s_softsat_max_form(&c, INT32_MIN));
        assert_int_equal(ctl_softsat(&c, INT32_MAX), s_softsat_max_form(&c, INT32_MAX));
        const uint64_t span = 2U * (uint64_t)fa + (2U << 20) + 1U;
        for (unsigned i = 0U; i < 1000000U; ++i) {
            const int32_t p = -fa - (1 << 20) + (int32_t)(tu_rand(&seed) % span);
            assert_int_equal(ctl_softsat(&c, p), s_softsat_max_form(&c, p));
            const int32_t w = (int32_t)(uint32_t)tu_rand(&seed);
            assert_int_equal(ctl_softsat(&c, w), s_softsat_max_form(&c, w));
        }
    }
}

static void test_design_range(void **state)
{
    (void)state;
    ctl_softsat_coef_t c;
    memset(&c, 0, sizeof c);
    assert_int_equal(ctl_softsat_design(&c, 0.0319), -1);
    assert_int_equal(ctl_softsat_design(&c, 2.5001), -1);
    assert_int_equal(ctl_softsat_design(&c, 0.0), -1);
    assert_int_equal(ctl_softsat_design(&c, -0.3), -1);
    assert_int_equal(ctl_softsat_design(&c, NAN), -1);
    assert_int_equal(ctl_softsat_design(&c, INFINITY), -1);
    assert_int_equal(ctl_softsat_design(&c, -INFINITY), -1);
    /* Both ends of the range work, no overflow in t^2 (a = 2.5: 8a = 20 W,
     * t^2 = 400 W^2 < 512 W^2 in Q22). Tolerance as SS_TOL but with
     * a-dependent terms: 0.5/(16a) and 0.5 * 2^-30 * (8a)^2. */
    const double as[] = {0.032, 2.5};
    for (size_t i = 0; i < 2; ++i) {
        const double a = as[i];
        assert_int_equal(ctl_softsat_design(&c, a), 0);
        const double tol = 0.5 + 0.5 / (16.0 * a) + 0.5 * ldexp(1.0, -30) * 64.0 * a * a / LSB_Q22 + 0.5;
        const int32_t b = c.four_a_q22;
        ASSERT_NEAR(ctl_softsat(&c, 0), a / LSB_Q22, tol);
        ASSERT_NEAR(ctl_softsat(&c, b), s_exact_lsb(a, b), tol);
        ASSERT_NEAR(ctl_softsat(&c, b - 1), s_exact_lsb(a, b - 1), tol);
        ASSERT_NEAR(ctl_softsat(&c, -b / 2), s_exact_lsb(a, -b / 2), tol);
        assert_true(ctl_softsat(&c, b) >= 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_values_at_breakpoints),
        cmocka_unit_test(test_continuity_value_and_slope),
        cmocka_unit_test(test_monotone_fine_sweep),
        cmocka_unit_test(test_accuracy_sweep),
        cmocka_unit_test(test_split_preserves_difference),
        cmocka_unit_test(test_lower_bound_max_p_0),
        cmocka_unit_test(test_equals_max_form),
        cmocka_unit_test(test_design_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
