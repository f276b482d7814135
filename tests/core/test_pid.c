/* Unit tests for the PID (thesis eq. 5.1, D(s) = Kp (1 + 1/(Ti s) + Td s)),
 * Kp = 70 W/N, Ti = 0.0115 s, Td = 0.003 s at 5 kHz, and its anti-windup
 * under fixed and moving limits (thesis 6.2.2). Error in Q22 N, output in
 * Q22 W. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "ctl_pid.h"

#define KP 70.0
#define TI 0.0115
#define TD 0.003
#define RATE 5000.0
#define TS (1.0 / RATE)

static ctl_pid_coef_t s_design(double kp, double ti, double td, double tf)
{
    ctl_pid_coef_t c;
    assert_int_equal(ctl_pid_design(&c, kp, ti, td, tf, RATE), 0);
    return c;
}

static void test_proportional_only(void **state)
{
    (void)state;
    const ctl_pid_coef_t c = s_design(KP, 0.0, 0.0, 0.0);
    assert_int_equal(c.ki_q28, 0);
    assert_int_equal(c.kd_q16, 0);
    ctl_pid_state_t s;
    ctl_pid_out_t o;
    ctl_pid_reset(&s);
    const double es[] = {0.0, 0.01, -0.01, 0.05, -0.07, 1e-6, 0.3};
    const int32_t lo = tq(-100.0, 22), hi = tq(100.0, 22);
    for (int rep = 0; rep < 3; ++rep) {
        for (size_t k = 0; k < sizeof es / sizeof es[0]; ++k) {
            const int32_t e = tq(es[k], 22);
            ctl_pid_step(&s, &c, e, lo, hi, &o);
            /* Kp = 70 is exact in Q16; only the product rounds: 0.5 LSB. */
            ASSERT_NEAR(o.p_q22, KP * e, 0.5);
            assert_int_equal(o.i_q22, 0);
            assert_int_equal(o.d_q22, 0);
            assert_int_equal(o.u_q22, o.p_q22);
            assert_int_equal(o.saturated, 0);
        }
    }
    /* Output limits: 2 N * 70 = 140 W > 100 W. */
    ctl_pid_step(&s, &c, tq(2.0, 22), lo, hi, &o);
    assert_int_equal(o.u_q22, hi);
    assert_int_equal(o.saturated, 1);
    ctl_pid_step(&s, &c, tq(-2.0, 22), lo, hi, &o);
    assert_int_equal(o.u_q22, lo);
    assert_int_equal(o.saturated, 2);
    /* A gain that is not exact in Q16 (0.3): + 0.5 * 2^-16 * |e| LSB. */
    const ctl_pid_coef_t c2 = s_design(0.3, 0.0, 0.0, 0.0);
    ctl_pid_reset(&s);
    const int32_t e = tq(2.5, 22);
    ctl_pid_step(&s, &c2, e, lo, hi, &o);
    ASSERT_NEAR(o.u_q22, 0.3 * e, 0.5 + 0.5 * LSB_Q16 * e);
}

/* I[n] = n Kp Ts/Ti e for a constant e (backward Euler: the first tick
 * already integrates). Tolerance: integrator read-out rounding 0.5 LSB
 * plus the Q28 rounding of ki, 0.5 * 2^-28 per tick per LSB of e. */
static void test_integral_rate(void **state)
{
    (void)state;
    const ctl_pid_coef_t c = s_design(KP, TI, 0.0, 0.0);
    ASSERT_NEAR(c.ki_q28, KP * TS / TI * 268435456.0, 0.5);
    const double es[] = {0.01, -0.004, 0.1};
    for (size_t k = 0; k < 3; ++k) {
        ctl_pid_state_t s;
        ctl_pid_out_t o;
        ctl_pid_reset(&s);
        const int32_t e = tq(es[k], 22);
        const double rate = KP * TS / TI; /* 1.217 W/N per tick */
        for (int n = 1; n <= 1000; ++n) {
            ctl_pid_step(&s, &c, e, tq(-500.0, 22), tq(500.0, 22), &o);
            const double tol = 0.5 + n * fabs((double)e) * 0.5 / 268435456.0;
            ASSERT_NEAR(o.i_q22, n * rate * e, tol);
            assert_int_equal(o.u_q22, o.p_q22 + o.i_q22);
        }
        /* After 1000 ticks = 0.2 s: Kp e t / Ti. */
        ASSERT_NEAR(fq(o.i_q22, 22U), KP * es[k] * 0.2 / TI, 1e-3 * fabs(es[k]) * KP * 0.2 / TI);
    }
}

/* Ramp e[n] = n * 839 LSB (0.2 mN per tick = 1.0 N/s). Without filter
 * D = Kp Td/Ts de = Kp Td slope; kd = 1050 is exact in Q16, so the only
 * error is the rounding of the product: 0.5 LSB (+ 0.5 * 2^-16 * 839 =
 * 0.0064 if kd were not exact). */
static void test_derivative_of_ramp(void **state)
{
    (void)state;
    const int32_t de = 839;
    const double slope_lsb_per_s = de * RATE;
    const double expect = KP * TD * slope_lsb_per_s; /* 880950 LSB = 0.21 W */
    {
        const ctl_pid_coef_t c = s_design(KP, 0.0, TD, 0.0);
        ctl_pid_state_t s;
        ctl_pid_out_t o;
        ctl_pid_reset(&s);
        for (int n = 0; n < 500; ++n) {
            ctl_pid_step(&s, &c, n * de, tq(-500.0, 22), tq(500.0, 22), &o);
            if (n == 0) {
                assert_int_equal(o.d_q22, 0); /* no derivative kick at start */
            } else {
                ASSERT_NEAR(o.d_q22, expect, 0.5 + 0.5 * LSB_Q16 * de);
            }
        }
    }
    {
        /* Band-limited derivative, Tf = 1 ms: ad = Tf/(Tf+Ts) = 0.8333.
         * After 300 ticks the transient ad^300 ~ 1e-24 has gone. Steady-state
         * error: the decay-term rounding, 0.5 LSB per tick, accumulates to at
         * most 0.5/(1-ad) = 3 LSB; kd (Q16) and ad (Q30) rounding add
         * (0.5*2^-16*839 + 0.5*2^-30*880950)/(1-ad) < 0.05 LSB. */
        const double tf = 0.001;
        const ctl_pid_coef_t c = s_design(KP, 0.0, TD, tf);
        const double ad = tf / (tf + TS);
        ctl_pid_state_t s;
        ctl_pid_out_t o;
        ctl_pid_reset(&s);
        for (int n = 0; n < 600; ++n) {
            ctl_pid_step(&s, &c, n * de, tq(-500.0, 22), tq(500.0, 22), &o);
            if (n >= 300) {
                ASSERT_NEAR(o.d_q22, expect, 0.5 / (1.0 - ad) + 0.05);
            }
        }
    }
}

static void test_ti_td_zero_disable(void **state)
{
    (void)state;
    ctl_pid_state_t s;
    ctl_pid_out_t o;
    /* ti = 0: no integral action at all, however long the error lasts. */
    const ctl_pid_coef_t ci = s_design(KP, 0.0, TD, 0.0);
    assert_int_equal(ci.ki_q28, 0);
    ctl_pid_reset(&s);
    for (int n = 0; n < 5000; ++n) {
        ctl_pid_step(&s, &ci, tq(0.02, 22), 0, tq(5.0, 22), &o);
        assert_int_equal(o.i_q22, 0);
    }
    assert_int_equal(o.u_q22, o.p_q22);
    /* td = 0: no derivative action on a steep ramp. */
    const ctl_pid_coef_t cd = s_design(KP, TI, 0.0, 0.0);
    assert_int_equal(cd.kd_q16, 0);
    assert_int_equal(cd.ad_q30, 0);
    ctl_pid_reset(&s);
    for (int n = 0; n < 2000; ++n) {
        ctl_pid_step(&s, &cd, n * 4000, tq(-500.0, 22), tq(500.0, 22), &o);
        assert_int_equal(o.d_q22, 0);
    }
    /* The full controller does have both (sanity: the above can fail). */
    const ctl_pid_coef_t cf = s_design(KP, TI, TD, 0.0);
    assert_true(cf.ki_q28 > 0 && cf.kd_q16 > 0);
}

/* Pinned at a limit for a long time, then the error changes sign.
 * Derivation of the recovery bound (PI, e = +-E, p = Kp E < hi): the
 * conditional integration stops the integrator once p + I would exceed
 * hi, so I <= hi - p + ki E (at most one increment past). After the sign
 * change u = -p + I (+ a negative derivative kick with D) <= hi - 2p + ki E
 * < hi because 2 Kp > Kp Ts/Ti. So the output leaves the limit on the very
 * first tick after the change: bound = 1 tick. A wound-up integrator
 * would hold 2 s * Kp E / Ti = 608 W and stay pinned for ~1000 ticks. */
static void s_pinned_then_flip(double td, double e_n, int32_t lo, int32_t hi,
                               int at_hi)
{
    const ctl_pid_coef_t c = s_design(KP, TI, td, 0.0);
    ctl_pid_state_t s;
    ctl_pid_out_t o;
    ctl_pid_reset(&s);
    const int32_t e = tq(at_hi ? e_n : -e_n, 22);
    const int32_t lim = at_hi ? hi : lo;
    for (int n = 0; n < 10000; ++n) { /* 2 s */
        ctl_pid_step(&s, &c, e, lo, hi, &o);
        assert_true(o.i_q22 <= hi && o.i_q22 >= lo);
        assert_true(o.u_q22 <= hi && o.u_q22 >= lo);
    }
    /* At the limit, give or take the one integrator increment ki E that
     * conditional integration may leave undone (reaching the limit exactly
     * is checked, and currently fails, in test_reaches_limit_*). */
    ASSERT_NEAR(o.u_q22, lim, fabs(KP * TS / TI * e) + 1.0);
    /* The integrator sits at most one increment past hi - p (when p alone
     * is below hi; otherwise it never moved from where it was). */
    if (at_hi && o.p_q22 < hi) {
        assert_true(o.i_q22 <= hi - o.p_q22 + (int32_t)(KP * TS / TI * e) + 1);
    }
    ctl_pid_step(&s, &c, -e, lo, hi, &o);
    if (at_hi) {
        assert_true(o.u_q22 < hi);
    } else {
        assert_true(o.u_q22 > lo);
    }
}

static void test_antiwindup_pinned_recovery(void **state)
{
    (void)state;
    const int32_t lo = 0, hi = tq(5.0, 22); /* single wire, fig. 5.2 */
    s_pinned_then_flip(0.0, 0.05, lo, hi, 1);   /* PI, p = 3.5 W < 5 W */
    s_pinned_then_flip(TD, 0.05, lo, hi, 1);    /* PID */
    s_pinned_then_flip(0.0, 1.0, lo, hi, 1);    /* p alone above hi */
    s_pinned_then_flip(0.0, 0.05, lo, hi, 0);   /* pinned at 0 W */
    /* Differential controller, signed limits. */
    s_pinned_then_flip(TD, 0.05, tq(-14.4, 22), tq(2.92, 22), 1);
    s_pinned_then_flip(TD, 0.05, tq(-2.92, 22), tq(14.4, 22), 0);
}

/* Regression test for a bug found and fixed (was: ctl_pid.c ctl_pid_step, conditional integration
 * "if (!((di > 0 && u_try > hi_q22) || (di < 0 && u_try < lo_q22)))"):
 * the increment is skipped when the output *after* it would pass the
 * limit, not when the output is already at the limit, so with a persistent
 * error the output stalls up to one increment (Kp Ts/Ti e) short of the
 * limit, forever, with the error still there and 'saturated' = 0.
 * Input that failed before the fix: Kp 70, Ti 0.0115, Td 0, 5 kHz, limits [0, 5 W], e = 0.05 N
 * constant: after 2 s u = 4.9609 W (p 3.5 + i 1.4609) instead of 5 W.
 * Expected: the output reaches the limit (exactly, it is a clamp). */
static void s_reaches_limit(double e_n, int32_t lo, int32_t hi)
{
    const ctl_pid_coef_t c = s_design(KP, TI, 0.0, 0.0);
    ctl_pid_state_t s;
    ctl_pid_out_t o;
    ctl_pid_reset(&s);
    for (int n = 0; n < 10000; ++n) {
        ctl_pid_step(&s, &c, tq(e_n, 22), lo, hi, &o);
    }
    if (e_n > 0) {
        assert_int_equal(o.u_q22, hi);
    } else {
        assert_int_equal(o.u_q22, lo);
    }
}

static void test_reaches_limit_under_persistent_error(void **state)
{
    (void)state;
    s_reaches_limit(0.05, 0, tq(5.0, 22));
    s_reaches_limit(-0.05, tq(-5.0, 22), tq(5.0, 22));
}

/* Moving limits: hi drops 14.4 W -> 2.92 W -> 14.4 W every other tick
 * (rapid heating switching), then a sweeping limit with random errors
 * that change sign. The integral term and the output must always be
 * inside the current [lo, hi]. */
static void test_moving_limits(void **state)
{
    (void)state;
    const ctl_pid_coef_t c = s_design(KP, TI, TD, 0.0);
    ctl_pid_state_t s;
    ctl_pid_out_t o;
    ctl_pid_reset(&s);
    const int32_t plo = tq(2.92, 22), phi = tq(14.4, 22);
    for (int n = 0; n < 20000; ++n) {
        const int32_t hi = ((n / 2) % 2 == 0) ? phi : plo;
        const int32_t lo = -(((n / 3) % 2 == 0) ? phi : plo);
        const int32_t e = (n < 10000) ? tq(0.5, 22) : tq(-0.5, 22);
        ctl_pid_step(&s, &c, e, lo, hi, &o);
        if (o.i_q22 > hi || o.i_q22 < lo || o.u_q22 > hi || o.u_q22 < lo) {
            print_error("tick %d: lo %d hi %d i %d u %d\n", n, lo, hi, o.i_q22, o.u_q22);
            fail();
        }
    }
    /* After the long push the output follows the low ceiling, and leaves
     * it on the first tick the error turns (bound derived above). */
    ctl_pid_reset(&s);
    for (int n = 0; n < 5000; ++n) {
        ctl_pid_step(&s, &c, tq(0.02, 22), tq(-14.4, 22), (n < 2500) ? phi : plo, &o);
    }
    assert_int_equal(o.u_q22, plo);
    assert_true(o.i_q22 <= plo);
    ctl_pid_step(&s, &c, tq(-0.02, 22), tq(-14.4, 22), plo, &o);
    assert_true(o.u_q22 < plo);

    /* Sweeping limit with random, sign-changing errors. */
    uint64_t seed = 99U;
    ctl_pid_reset(&s);
    for (int n = 0; n < 50000; ++n) {
        const double ph = sin(2.0 * 3.14159265358979 * n / 700.0);
        const int32_t hi = tq(2.92 + (14.4 - 2.92) * 0.5 * (1.0 + ph), 22);
        const int32_t lo = -tq(2.92 + (14.4 - 2.92) * 0.5 * (1.0 - ph), 22);
        const int32_t e = (int32_t)(tu_rand(&seed) % 1677722U) - 838861; /* +-0.2 N */
        ctl_pid_step(&s, &c, (n % 5000 < 2500) ? e + tq(0.1, 22) : e - tq(0.1, 22), lo, hi, &o);
        if (o.i_q22 > hi || o.i_q22 < lo || o.u_q22 > hi || o.u_q22 < lo) {
            print_error("tick %d: lo %d hi %d i %d u %d\n", n, lo, hi, o.i_q22, o.u_q22);
            fail();
        }
    }
    /* Degenerate limits lo == hi: the output is that value. */
    ctl_pid_step(&s, &c, tq(0.3, 22), tq(1.0, 22), tq(1.0, 22), &o);
    assert_int_equal(o.u_q22, tq(1.0, 22));
    assert_int_equal(o.i_q22, tq(1.0, 22));
}

static void test_preload_bumpless(void **state)
{
    (void)state;
    const ctl_pid_coef_t c = s_design(0.5, 0.1, 0.06, 0.005); /* position loop */
    ctl_pid_state_t s;
    ctl_pid_out_t o;
    ctl_pid_reset(&s);
    ctl_pid_preload(&s, tq(1.4, 22));
    ctl_pid_step(&s, &c, 0, tq(-3.0, 22), tq(3.0, 22), &o);
    assert_int_equal(o.u_q22, tq(1.4, 22));
}

static void test_design_rejects_overflow(void **state)
{
    (void)state;
    ctl_pid_coef_t c;
    /* Thesis force and position controllers fit. */
    assert_int_equal(ctl_pid_design(&c, KP, TI, TD, 0.0, RATE), 0);
    assert_int_equal(ctl_pid_design(&c, 0.5, 0.1, 0.06, 0.005, RATE), 0);
    /* kp Q16: < 32768. */
    assert_int_equal(ctl_pid_design(&c, 32767.0, 0.0, 0.0, 0.0, RATE), 0);
    assert_int_equal(ctl_pid_design(&c, 32768.0, 0.0, 0.0, 0.0, RATE), CTL_PID_E_KP);
    /* ki = Kp Ts / Ti in Q28: < 8. 7.9 fits, 8.1 does not, Ti = 1 us
     * (ki = 14000) does not. */
    assert_int_equal(ctl_pid_design(&c, KP, KP * TS / 7.9, 0.0, 0.0, RATE), 0);
    assert_int_equal(ctl_pid_design(&c, KP, KP * TS / 8.1, 0.0, 0.0, RATE), CTL_PID_E_KI);
    assert_int_equal(ctl_pid_design(&c, KP, 1e-6, 0.0, 0.0, RATE), CTL_PID_E_KI);
    /* kd = Kp Td/(Tf+Ts) in Q16 and < 2^14 (kd * de < 2^63): 15000 fits,
     * 20000 fits Q16 but not the product bound, 2e7 fits neither. */
    assert_int_equal(ctl_pid_design(&c, 100.0, 0.0, 0.03, 0.0, RATE), 0);
    assert_int_equal(ctl_pid_design(&c, 100.0, 0.0, 0.04, 0.0, RATE), CTL_PID_E_KD);
    assert_int_equal(ctl_pid_design(&c, 1000.0, 0.0, 1.0, 0.0, 20000.0), CTL_PID_E_KD);
    /* Non-physical arguments. */
    assert_int_equal(ctl_pid_design(&c, -1.0, TI, TD, 0.0, RATE), CTL_PID_E_ARG);
    assert_int_equal(ctl_pid_design(&c, KP, -TI, TD, 0.0, RATE), CTL_PID_E_ARG);
    assert_int_equal(ctl_pid_design(&c, KP, TI, -TD, 0.0, RATE), CTL_PID_E_ARG);
    assert_int_equal(ctl_pid_design(&c, KP, TI, TD, -0.001, RATE), CTL_PID_E_ARG);
    assert_int_equal(ctl_pid_design(&c, NAN, TI, TD, 0.0, RATE), CTL_PID_E_ARG);
    assert_int_equal(ctl_pid_design(&c, KP, TI, TD, 0.0, 0.0), CTL_PID_E_ARG);
    assert_int_equal(ctl_pid_design(&c, INFINITY, TI, TD, 0.0, RATE), CTL_PID_E_ARG);
}

/* The PID step as the core computed it before its tick path was arranged
 * for the Cortex-M4 (commit 0eb5b8c's ctl_pid_step_2dof), written out in
 * plain int64 arithmetic without q.h's helpers: the core must equal it bit
 * for bit, outputs and state, for every input the step admits (lo <= hi,
 * ctl_pid_state_valid, coefficients from ctl_pid_design). Every sum below
 * is in range for those inputs (the bounds in ctl_pid.h). */
static int32_t s_ref_sat32(int64_t x)
{
    return (x > INT32_MAX) ? INT32_MAX : ((x < INT32_MIN) ? INT32_MIN : (int32_t)x);
}

/* floor((x + 2^(sh-1)) / 2^sh), by exact division of x minus its residue. */
static int64_t s_ref_round_half_up(int64_t x, unsigned sh)
{
    const int64_t one = (int64_t)1 << sh;
    const int64_t xh = x + one / 2;
    const int64_t r = ((xh % one) + one) % one;
    return (xh - r) / one;
}

static void s_ref_step_2dof(ctl_pid_state_t *s, const ctl_pid_coef_t *c, int32_t e, int32_t ed,
                            int32_t lo, int32_t hi, ctl_pid_out_t *out)
{
    const int32_t p = s_ref_sat32(s_ref_round_half_up((int64_t)c->kp_q16 * e, 16U));
    if (s->primed == 0U) {
        s->e_prev_q22 = ed;
        s->primed = 1U;
    }
    const int32_t de = s_ref_sat32((int64_t)ed - s->e_prev_q22);
    s->e_prev_q22 = ed;
    const int32_t d = s_ref_sat32(s_ref_round_half_up((int64_t)s->d_q22 * c->ad_q30, 30U) +
                                  s_ref_round_half_up((int64_t)de * c->kd_q16, 16U));
    s->d_q22 = d;
    const int64_t one = (int64_t)1 << 28;
    const int64_t di = (int64_t)c->ki_q28 * e;
    const int64_t i_held = s->i_acc;
    const int64_t i_try = i_held + di;
    const int64_t pd = (int64_t)p + d;
    int64_t i_acc = i_try;
    if (di > 0) {
        const int64_t room = ((int64_t)hi - pd) * one;
        const int64_t m = (room > i_held) ? room : i_held;
        i_acc = (i_try < m) ? i_try : m;
    } else if (di < 0) {
        const int64_t room = ((int64_t)lo - pd) * one;
        const int64_t m = (room < i_held) ? room : i_held;
        i_acc = (i_try > m) ? i_try : m;
    }
    if (i_acc < (int64_t)lo * one) {
        i_acc = (int64_t)lo * one;
    } else if (i_acc > (int64_t)hi * one) {
        i_acc = (int64_t)hi * one;
    }
    s->i_acc = i_acc;
    const int32_t i = (int32_t)s_ref_round_half_up(i_acc, 28U);
    const int64_t u = pd + i;
    int32_t u_out;
    uint8_t sat = 0U;
    if (u >= hi) {
        u_out = hi;
        sat = (u > hi) ? 1U : 0U;
    } else if (u <= lo) {
        u_out = lo;
        sat = (u < lo) ? 2U : 0U;
    } else {
        u_out = (int32_t)u;
    }
    out->p_q22 = p;
    out->i_q22 = i;
    out->d_q22 = d;
    out->u_q22 = u_out;
    out->saturated = sat;
}

/* A random int32: an edge value one time in 16/7, else uniform over a
 * random number of bits (so small and large magnitudes both occur). */
static int32_t s_rand_i32_edge(uint64_t *seed)
{
    static const int32_t edge[] = {INT32_MIN, INT32_MIN + 1, -1, 0, 1, INT32_MAX - 1, INT32_MAX};
    const uint64_t k = tu_rand(seed) % 16U;
    if (k < sizeof edge / sizeof edge[0]) {
        return edge[k];
    }
    const int64_t v = (int64_t)(tu_rand(seed) >> 32) - 2147483648LL;
    return (int32_t)(v / ((int64_t)1 << (tu_rand(seed) % 32U)));
}

/* A coefficient in [0, max]: 0, 1, max or max - 1 at times, else uniform
 * over a random number of bits. */
static int32_t s_rand_coef(uint64_t *seed, int32_t max)
{
    const uint64_t k = tu_rand(seed) % 12U;
    switch (k) {
    case 0U:
        return 0;
    case 1U:
        return 1;
    case 2U:
        return max;
    case 3U:
        return max - 1;
    default:
        break;
    }
    const int64_t v = (int64_t)(tu_rand(seed) % ((uint64_t)max + 1U));
    return (int32_t)(v / ((int64_t)1 << (tu_rand(seed) % 31U)));
}

/* Coefficients across the whole of what ctl_pid_design can produce:
 * kp, ki in [0, 2^31 - 1], kd in [0, 2^30 - 1], ad in [0, 2^30]. */
static ctl_pid_coef_t s_rand_coefs(uint64_t *seed)
{
    ctl_pid_coef_t c;
    c.kp_q16 = s_rand_coef(seed, INT32_MAX);
    c.ki_q28 = s_rand_coef(seed, INT32_MAX);
    c.kd_q16 = s_rand_coef(seed, (int32_t)(1L << 30) - 1);
    c.ad_q30 = s_rand_coef(seed, (int32_t)(1L << 30));
    return c;
}

/* Limits lo <= hi: two random values ordered, at times equal, at times
 * the thesis's signed ceilings. */
static void s_rand_limits(uint64_t *seed, int32_t *lo, int32_t *hi)
{
    int32_t a = s_rand_i32_edge(seed);
    int32_t b = s_rand_i32_edge(seed);
    const uint64_t k = tu_rand(seed) % 8U;
    if (k == 0U) {
        b = a;
    } else if (k == 1U) {
        a = tq(-14.4, 22);
        b = tq(2.92, 22);
    } else if (k == 2U && a != INT32_MIN) {
        b = (a < 0) ? -a : a; /* symmetric, as the position loop's */
        a = -b;
    }
    *lo = (a < b) ? a : b;
    *hi = (a < b) ? b : a;
}

static const int64_t s_i_max = INT64_C(576460752303423488); /* 2^59 */

/* An integrator anywhere ctl_pid_state_valid admits: its edges, a
 * multiple of 2^28 near one of the limits, or random. */
static int64_t s_rand_i_acc(uint64_t *seed, int32_t lo, int32_t hi)
{
    const int64_t one = CTL_PID_KI_ONE;
    const int64_t jitter = (int64_t)(tu_rand(seed) % 5U) - 2;
    int64_t v;
    switch (tu_rand(seed) % 8U) {
    case 0U:
        v = ((tu_rand(seed) & 1U) != 0U) ? s_i_max : -s_i_max;
        return v - ((v > 0) ? 1 : -1) * (int64_t)(tu_rand(seed) % 2U);
    case 1U:
        v = (int64_t)lo * one + jitter * (one / 2) + jitter;
        break;
    case 2U:
        v = (int64_t)hi * one + jitter * (one / 2) + jitter;
        break;
    case 3U:
        v = 0;
        break;
    default:
        v = (int64_t)(tu_rand(seed) % (2U * (uint64_t)s_i_max + 1U)) - s_i_max;
        v /= (int64_t)1 << (tu_rand(seed) % 40U);
        break;
    }
    return (v > s_i_max) ? s_i_max : ((v < -s_i_max) ? -s_i_max : v);
}

static void s_assert_same(const ctl_pid_state_t *a, const ctl_pid_out_t *oa,
                          const ctl_pid_state_t *r, const ctl_pid_out_t *or_)
{
    ASSERT_I64_EQ(a->i_acc, r->i_acc);
    assert_int_equal(a->d_q22, r->d_q22);
    assert_int_equal(a->e_prev_q22, r->e_prev_q22);
    assert_int_equal(a->primed, r->primed);
    assert_int_equal(oa->p_q22, or_->p_q22);
    assert_int_equal(oa->i_q22, or_->i_q22);
    assert_int_equal(oa->d_q22, or_->d_q22);
    assert_int_equal(oa->u_q22, or_->u_q22);
    assert_int_equal(oa->saturated, or_->saturated);
}

/* One step of the core and of the reference from the same state; both
 * states and outputs compared. Returns the reference's output. */
static ctl_pid_out_t s_check_step(ctl_pid_state_t *s, const ctl_pid_coef_t *c, int32_t e,
                                  int32_t ed, int32_t lo, int32_t hi)
{
    assert_true(ctl_pid_state_valid(s) != 0 && lo <= hi);
    ctl_pid_state_t a = *s;
    ctl_pid_state_t r = *s;
    ctl_pid_out_t oa;
    ctl_pid_out_t orf;
    ctl_pid_step_2dof(&a, c, e, ed, lo, hi, &oa);
    s_ref_step_2dof(&r, c, e, ed, lo, hi, &orf);
    if (a.i_acc != r.i_acc || oa.u_q22 != orf.u_q22 || oa.saturated != orf.saturated ||
        a.d_q22 != r.d_q22 || oa.i_q22 != orf.i_q22 || oa.p_q22 != orf.p_q22) {
        print_error("kp %d ki %d kd %d ad %d e %d ed %d lo %d hi %d i_acc %" PRId64
                    " d %d e_prev %d primed %u\n",
                    c->kp_q16, c->ki_q28, c->kd_q16, c->ad_q30, e, ed, lo, hi, s->i_acc,
                    s->d_q22, s->e_prev_q22, (unsigned)s->primed);
    }
    s_assert_same(&a, &oa, &r, &orf);
    *s = r;
    return orf;
}

/* The step equals the reference bit for bit: 2 M single steps from random
 * valid states with random coefficients, inputs and limits; half of them
 * with the integrator placed where the cases meet (the output pd + i at
 * hi or lo and one LSB either side, i + di at room and 1/2^28 LSB either
 * side, the held integral at room, e = 0 and di = 0), and 1 M steps of
 * runs of 100 from such states with limits that jump each tick. Counts
 * check that the boundaries were hit on both sides. */
/* Random coefficients, limits and the state's D, previous error and
 * priming (the integrator is set by the caller). */
static void s_rand_case(uint64_t *seed, ctl_pid_coef_t *c, int32_t *lo, int32_t *hi,
                        ctl_pid_state_t *s)
{
    *c = s_rand_coefs(seed);
    s_rand_limits(seed, lo, hi);
    s->d_q22 = s_rand_i32_edge(seed);
    s->e_prev_q22 = s_rand_i32_edge(seed);
    s->primed = (uint8_t)(tu_rand(seed) % 2U);
}

static void test_step_equals_reference_any_state(void **state)
{
    (void)state;
    uint64_t seed = 2024U;
    long n_sat[3] = {0, 0, 0};
    long n_at_limit = 0;
    long n_room_cut = 0;
    for (long n = 0; n < 2000000L; ++n) {
        ctl_pid_coef_t c;
        int32_t lo;
        int32_t hi;
        ctl_pid_state_t s;
        s_rand_case(&seed, &c, &lo, &hi, &s);
        int32_t e = s_rand_i32_edge(&seed);
        if (tu_rand(&seed) % 8U == 0U) {
            e = 0;
        }
        const int32_t ed = ((tu_rand(&seed) % 4U) == 0U) ? e : s_rand_i32_edge(&seed);
        s.i_acc = s_rand_i_acc(&seed, lo, hi);
        if ((n % 2) == 1) {
            /* p and d do not depend on the integrator: the reference's,
             * then an integrator at one of the boundaries. */
            ctl_pid_state_t t = s;
            ctl_pid_out_t o;
            s_ref_step_2dof(&t, &c, e, ed, lo, hi, &o);
            const int64_t pd = (int64_t)o.p_q22 + o.d_q22;
            const int64_t one = CTL_PID_KI_ONE;
            const int64_t di = (int64_t)c.ki_q28 * e;
            const int64_t lim = (e < 0) ? lo : hi;
            const int64_t room = (lim - pd) * one;
            const int64_t j = (int64_t)(tu_rand(&seed) % 3U) - 1;
            int64_t v;
            switch (tu_rand(&seed) % 4U) {
            case 0U: /* u = pd + i at the limit, +-1 */
                v = (lim - pd + j) * one + (int64_t)(tu_rand(&seed) % 3U) * (one / 2 - 1) - (one / 2 - 1);
                break;
            case 1U: /* i + di at room, +-1 */
                v = room - di + j;
                break;
            case 2U: /* the held integral at room, +-1 */
                v = room + j;
                break;
            default: /* u at the other limit */
                v = (((e < 0) ? hi : lo) - pd + j) * one;
                break;
            }
            if (v > s_i_max || v < -s_i_max) {
                continue;
            }
            s.i_acc = v;
        }
        const int64_t i_held = s.i_acc;
        const int64_t i_try = i_held + (int64_t)c.ki_q28 * e;
        const ctl_pid_out_t o = s_check_step(&s, &c, e, ed, lo, hi);
        n_sat[o.saturated] += 1;
        n_at_limit += (o.saturated == 0U && (o.u_q22 == hi || o.u_q22 == lo) && lo != hi) ? 1 : 0;
        /* the increment cut short by room, strictly inside it */
        n_room_cut += ((s.i_acc > i_held && s.i_acc < i_try) ||
                       (s.i_acc < i_held && s.i_acc > i_try)) ? 1 : 0;
    }
    for (long run = 0; run < 10000L; ++run) {
        ctl_pid_coef_t c;
        int32_t lo;
        int32_t hi;
        ctl_pid_state_t s;
        s_rand_case(&seed, &c, &lo, &hi, &s);
        s.i_acc = s_rand_i_acc(&seed, lo, hi);
        const int32_t e_base = s_rand_i32_edge(&seed);
        for (int k = 0; k < 100; ++k) {
            /* limits that jump (a new pair one tick in four) and errors
             * near a base value that change sign */
            if (tu_rand(&seed) % 4U == 0U) {
                s_rand_limits(&seed, &lo, &hi);
            }
            int32_t e = e_base / ((int32_t)1 << (tu_rand(&seed) % 4U));
            if (tu_rand(&seed) % 3U == 0U) {
                e = q_neg(e);
            }
            e = q_add(e, (int32_t)(tu_rand(&seed) % 2001U) - 1000);
            (void)s_check_step(&s, &c, e, ((k % 3) == 0) ? e : s_rand_i32_edge(&seed), lo, hi);
        }
    }
    /* both sides of every boundary were reached */
    assert_true(n_sat[0] > 100000 && n_sat[1] > 100000 && n_sat[2] > 100000);
    assert_true(n_at_limit > 10000 && n_room_cut > 10000);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_proportional_only),
        cmocka_unit_test(test_integral_rate),
        cmocka_unit_test(test_derivative_of_ramp),
        cmocka_unit_test(test_ti_td_zero_disable),
        cmocka_unit_test(test_antiwindup_pinned_recovery),
        cmocka_unit_test(test_reaches_limit_under_persistent_error),
        cmocka_unit_test(test_moving_limits),
        cmocka_unit_test(test_preload_bumpless),
        cmocka_unit_test(test_design_rejects_overflow),
        cmocka_unit_test(test_step_equals_reference_any_state),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
