/* Unit tests for the control tick (ctl_step.h): raw codes in, DAC codes
 * and amplifier enable out. Default parameter set unless stated: load
 * cells 18 N / 2^16 per code around 32768, voltage 100 V / 2^16, DAC 0.8 A
 * full scale, Rnom 90, Plo 2.92 W, Phi 14.4 W, Fmin 0.2 N, Ks 20 W/N,
 * a = 0.3 W, overload trip sup.fover = 9 N (thesis 4.1 v, B.2). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "ctl_cal.h"
#include "ctl_config.h"
#include "ctl_step.h"

#define A_W 0.3
#define SS_TOL_W (1.12 * LSB_Q22) /* S's error bound, see test_softsat.c */

static double s_lc_gain(const ctl_params_t *p, unsigned ch)
{
    return (double)p->v[ch == 0U ? CTL_P_CAL_LC_L_GAIN : CTL_P_CAL_LC_R_GAIN];
}

/* ADC code that reads as force f_n on channel ch (nearest code). */
static uint16_t s_lc_code(const ctl_params_t *p, unsigned ch, double f_n)
{
    const double off = (double)p->v[ch == 0U ? CTL_P_CAL_LC_L_OFF : CTL_P_CAL_LC_R_OFF];
    const double c = off + f_n / s_lc_gain(p, ch);
    return (uint16_t)lround(fmin(fmax(c, 0.0), 65535.0));
}

typedef struct {
    ctl_params_t p;
    ctl_cfg_t cfg;
    ctl_state_t s;
    ctl_cmd_t cmd;
    ctl_raw_t raw;
    ctl_out_t out;
    tlm_snapshot_t tlm;
} rig_t;

static void s_rig_init(rig_t *r, const char *key, float v)
{
    int bad = -1;
    memset(r, 0, sizeof *r);
    ctl_params_defaults(&r->p);
    if (key != NULL) {
        assert_int_equal(ctl_params_set(&r->p, key, v), PRM_OK);
    }
    assert_int_equal(ctl_config_compile(&r->p, &r->cfg, &bad), PRM_OK);
    ctl_init(&r->s);
    r->cmd.mode = CTL_MODE_OFF;
    r->raw.lc_code[0] = s_lc_code(&r->p, 0U, 1.0);
    r->raw.lc_code[1] = s_lc_code(&r->p, 1U, 1.0);
}

static void s_tick(rig_t *r)
{
    ctl_step(&r->s, &r->cfg, &r->cmd, &r->raw, &r->out, &r->tlm);
}

static void s_forces(rig_t *r, double fl, double fr)
{
    r->raw.lc_code[0] = s_lc_code(&r->p, 0U, fl);
    r->raw.lc_code[1] = s_lc_code(&r->p, 1U, fr);
}

static void test_mode_off_is_safe(void **state)
{
    (void)state;
    rig_t r;
    s_rig_init(&r, NULL, 0.0f);
    uint64_t seed = 3U;
    for (int n = 0; n < 500; ++n) {
        r.raw.lc_code[0] = (uint16_t)tu_rand(&seed);
        r.raw.lc_code[1] = (uint16_t)tu_rand(&seed);
        r.raw.v_code[0] = (uint16_t)tu_rand(&seed);
        r.raw.v_code[1] = (uint16_t)tu_rand(&seed);
        r.cmd.ref_q22 = (int32_t)tu_rand(&seed);
        s_tick(&r);
        assert_int_equal(r.out.dac_code[0], 0);
        assert_int_equal(r.out.dac_code[1], 0);
        assert_int_equal(r.out.amp_enable, 0);
        assert_int_equal(r.tlm.p_q22[0], 0);
        assert_int_equal(r.tlm.p_q22[1], 0);
    }
    /* Switching a running controller off zeroes the output that tick. */
    s_rig_init(&r, NULL, 0.0f);
    r.cmd.mode = CTL_MODE_DIFF;
    r.cmd.ref_q22 = tq(1.0, 22);
    s_tick(&r);
    assert_int_equal(r.out.amp_enable, 1);
    assert_true(r.out.dac_code[0] > 0);
    r.cmd.mode = CTL_MODE_OFF;
    s_tick(&r);
    assert_int_equal(r.out.amp_enable, 0);
    assert_int_equal(r.out.dac_code[0], 0);
    assert_int_equal(r.out.dac_code[1], 0);
}

/* Over-force trip mechanism. The load-cell gain is raised to 4e-4 N/code
 * (+-13 N full scale) so that codes above 9 N exist at all (see the regression test
 * test below for the default calibration). */
static void s_overforce_case(unsigned ch, double f_over)
{
    rig_t r;
    s_rig_init(&r, ch == 0U ? "cal.lc_l_gain" : "cal.lc_r_gain", 4e-4f);
    r.cmd.mode = CTL_MODE_SINGLE;
    r.cmd.ref_q22 = tq(1.0, 22);
    s_forces(&r, 0.5, 0.5);
    for (int n = 0; n < 20; ++n) {
        s_tick(&r);
    }
    assert_int_equal(r.out.amp_enable, 1);
    assert_true(r.out.dac_code[0] > 0);
    assert_int_equal(r.s.fault, CTL_FAULT_NONE);

    /* Just under the trip level: nothing happens. */
    r.raw.lc_code[ch] = s_lc_code(&r.p, ch, f_over > 0 ? 8.99 : -8.99);
    s_tick(&r);
    assert_int_equal(r.s.fault, CTL_FAULT_NONE);
    assert_int_equal(r.out.amp_enable, 1);
    r.raw.lc_code[ch] = s_lc_code(&r.p, ch, 0.5);
    s_tick(&r);

    /* One raw sample beyond 9 N: latched, output zero in the same tick
     * (the supervisor uses the unfiltered force). */
    r.raw.lc_code[ch] = s_lc_code(&r.p, ch, f_over);
    s_tick(&r);
    assert_int_equal(r.s.fault, CTL_FAULT_OVERFORCE);
    assert_int_equal(r.tlm.mode, CTL_MODE_OFF);
    assert_int_equal(r.out.amp_enable, 0);
    assert_int_equal(r.out.dac_code[0], 0);
    assert_int_equal(r.out.dac_code[1], 0);

    /* Force back to normal: stays off until the fault is cleared. */
    s_forces(&r, 0.5, 0.5);
    for (int n = 0; n < 2000; ++n) {
        s_tick(&r);
        assert_int_equal(r.s.fault, CTL_FAULT_OVERFORCE);
        assert_int_equal(r.out.amp_enable, 0);
        assert_int_equal(r.out.dac_code[0], 0);
        assert_int_equal(r.out.dac_code[1], 0);
    }
    ctl_clear_fault(&r.s);
    s_tick(&r);
    assert_int_equal(r.s.fault, CTL_FAULT_NONE);
    assert_int_equal(r.tlm.mode, CTL_MODE_SINGLE);
    assert_int_equal(r.out.amp_enable, 1);
    assert_true(r.out.dac_code[0] > 0);
}

static void test_overforce_latches(void **state)
{
    (void)state;
    s_overforce_case(0U, 9.5);
    s_overforce_case(1U, 9.5);
    s_overforce_case(0U, -9.5);
    s_overforce_case(1U, 12.0);
}

/* Regression test for a bug found and fixed (was: ctl_step.c supervisor "fraw > fover" with the default calibration
 * of ctl_params.h, cal.lc_*_gain = 18 N / 2^16 around 32768, and
 * sup.fover = 9 N, its maximum): the load-cell ADC spans exactly +-9 N, so
 * the largest readable force is 32767 * 2.74658e-4 = 8.9997 N and the
 * smallest -9.0000 N (|-8.99999| < 9). The software overload trip (thesis
 * 4.1 v: "exceeds 9 N") can never fire: a cell pulled to 12 N reads as a
 * clipped code 65535 and the heaters stay on. Input that failed before the fix: default
 * parameters, mode SINGLE, raw lc_code[0] = 65535 (ADC at full scale) ->
 * fault stays CTL_FAULT_NONE. Expected: a clipped (full-scale) reading is
 * treated as over-force. */
static void test_overforce_default_cal_full_scale(void **state)
{
    (void)state;
    const uint16_t codes[] = {65535U, 0U};
    for (size_t k = 0; k < 2; ++k) {
        rig_t r;
        s_rig_init(&r, NULL, 0.0f);
        r.cmd.mode = CTL_MODE_SINGLE;
        r.cmd.ref_q22 = tq(1.0, 22);
        s_tick(&r);
        r.raw.lc_code[0] = codes[k];
        s_tick(&r);
        if (r.s.fault != CTL_FAULT_OVERFORCE) {
            print_error("lc code %u reads %.6f N, trip at %.6f N: no fault\n",
                        codes[k], fq(r.tlm.fraw_q22[0], 22U), fq(r.cfg.fover_q22, 22U));
        }
        assert_int_equal(r.s.fault, CTL_FAULT_OVERFORCE);
        assert_int_equal(r.out.amp_enable, 0);
    }
}

/* Differential mode, equal forces at Fmin, reference 0 N, first tick:
 * error 0 -> PID output 0 -> S(0) = a on each wire, plus the anti-slack
 * power P_as = S(Ks (Fmin - F)) with F = Fmin -> a: P_L = P_R = 2a =
 * 0.6 W. F is the nearest ADC code to 0.2 N (2.7e-4 N step), so P_as is
 * checked against S(Ks (Fmin - F)) at the F the controller saw; tolerance
 * SS_TOL per S, + Fmin's Q22 rounding * Ks (10 LSB) + 0.5. */
static void test_diff_equal_forces_at_fmin(void **state)
{
    (void)state;
    rig_t r;
    s_rig_init(&r, NULL, 0.0f);
    r.cmd.mode = CTL_MODE_DIFF;
    r.cmd.ref_q22 = 0;
    s_forces(&r, 0.2, 0.2);
    s_tick(&r);
    const double f = fq(r.tlm.fm_q22[0], 22U);
    assert_int_equal(r.tlm.fm_q22[0], r.tlm.fm_q22[1]);
    ASSERT_NEAR(f, 0.2, 0.5 * s_lc_gain(&r.p, 0U) + LSB_Q22);
    const double d = 20.0 * (0.2 - f); /* inside the spline (|d| < 4a) */
    const double p_as = (d + 4.0 * A_W) * (d + 4.0 * A_W) / (16.0 * A_W);
    const double tol_as = SS_TOL_W + (10.0 + 0.5) * LSB_Q22;
    ASSERT_NEAR(fq(r.tlm.p_as_q22, 22U), p_as, tol_as);
    ASSERT_NEAR(fq(r.tlm.p_as_q22, 22U), A_W, tol_as + 20.0 * 0.5 * s_lc_gain(&r.p, 0U) * 0.51);
    assert_int_equal(r.tlm.p_diff_q22, 0);
    assert_int_equal(r.tlm.p_q22[0], r.tlm.p_q22[1]);
    ASSERT_NEAR(fq(r.tlm.p_q22[0], 22U), A_W + p_as, tol_as + SS_TOL_W);
    assert_int_equal(r.out.dac_code[0], r.out.dac_code[1]);
    assert_int_equal(r.out.amp_enable, 1);
    assert_true((r.tlm.limits & CTL_LIM_ANTISLACK) != 0U);
    /* First tick: no current flowed yet, R untrusted -> Plo on both. */
    assert_int_equal(r.tlm.r_q16[0], -1);
    assert_int_equal(r.tlm.pmax_q22[0], r.cfg.rapid.plo_q22);
    assert_int_equal(r.tlm.pmax_q22[1], r.cfg.rapid.plo_q22);
    assert_true((r.tlm.limits & (CTL_LIM_RAPID_L | CTL_LIM_RAPID_R)) ==
                (CTL_LIM_RAPID_L | CTL_LIM_RAPID_R));
    /* Held there, equal forces keep the two powers equal. */
    for (int n = 0; n < 1000; ++n) {
        s_tick(&r);
        assert_int_equal(r.tlm.p_q22[0], r.tlm.p_q22[1]);
        assert_int_equal(r.out.dac_code[0], r.out.dac_code[1]);
    }
}

/* Both wires taut (1 N), reference 0: no anti-slack, P = S(0) = a each. */
static void test_diff_taut_wires(void **state)
{
    (void)state;
    rig_t r;
    s_rig_init(&r, NULL, 0.0f);
    r.cmd.mode = CTL_MODE_DIFF;
    s_forces(&r, 1.0, 1.0);
    s_tick(&r);
    assert_int_equal(r.tlm.p_as_q22, 0);
    assert_int_equal(r.tlm.p_ao_q22, 0);
    ASSERT_NEAR(fq(r.tlm.p_q22[0], 22U), A_W, SS_TOL_W);
    assert_int_equal(r.tlm.p_q22[0], r.tlm.p_q22[1]);
    assert_true((r.tlm.limits & CTL_LIM_ANTISLACK) == 0U);
}

/* Positive force error (ref +0.5 N, equal forces 1 N): Kp e = 35 W is
 * clipped at the left ceiling (Plo on the first tick, no anti-slack):
 * P_L = S(2.92 W) = 2.92 W exactly (above 4a S is the identity), P_R =
 * S(-2.92 W) = 0 exactly; 2.92 W is DAC code 922 (test_cal.c). */
static void test_diff_sign_and_ceiling(void **state)
{
    (void)state;
    rig_t r;
    s_rig_init(&r, NULL, 0.0f);
    r.cmd.mode = CTL_MODE_DIFF;
    r.cmd.ref_q22 = tq(0.5, 22);
    s_forces(&r, 1.0, 1.0);
    s_tick(&r);
    assert_int_equal(r.tlm.p_diff_q22, r.cfg.rapid.plo_q22);
    assert_int_equal(r.tlm.p_q22[0], r.cfg.rapid.plo_q22);
    assert_int_equal(r.tlm.p_q22[1], 0);
    assert_int_equal(r.out.dac_code[0], 922);
    assert_int_equal(r.out.dac_code[1], 0);
    assert_true((r.tlm.limits & CTL_LIM_PID_SAT) != 0U);
    /* Mirror image. */
    s_rig_init(&r, NULL, 0.0f);
    r.cmd.mode = CTL_MODE_DIFF;
    r.cmd.ref_q22 = tq(-0.5, 22);
    s_forces(&r, 1.0, 1.0);
    s_tick(&r);
    assert_int_equal(r.tlm.p_q22[0], 0);
    assert_int_equal(r.tlm.p_q22[1], r.cfg.rapid.plo_q22);
    assert_int_equal(r.out.dac_code[1], 922);
}

/* Anti-overload with BOTH wires above Fmax (e.g. an external load on the
 * pulley; thesis fig. 6.19: P_ao = min(0, Ko (Fmax - max)) is added to both
 * wires, so both heaters go to zero). 5 N each: P_ao = 80 * (3.3 - 5) =
 * -136 W. Mode 1 (thesis placement) cuts both powers to 0.
 * Regression test for a bug found and fixed (was: ctl_step.c s_diff_force, ao_mode 2): the anti-overload term only
 * shrinks the differential limits [lo, hi] to [0, 0]; the soft saturation
 * then still gives S(0) = a = 0.3 W to each wire, so in the default mode
 * the overload cannot reduce the heating below 2 x 0.3 W whatever the
 * force. Input that failed before the fix: defaults (antioverload.mode 2), mode DIFF, ref 0,
 * both load cells 5 N -> P_L = P_R = 0.3 W (expected 0). */
static void s_both_overloaded(float ao_mode)
{
    rig_t r;
    s_rig_init(&r, "antioverload.mode", ao_mode);
    r.cmd.mode = CTL_MODE_DIFF;
    s_forces(&r, 5.0, 5.0);
    for (int n = 0; n < 10; ++n) {
        s_tick(&r);
    }
    ASSERT_NEAR(fq(r.tlm.p_ao_q22, 22U), 80.0 * (3.3 - fq(r.tlm.fm_q22[0], 22U)), 80.0 * LSB_Q22 + LSB_Q22);
    assert_true((r.tlm.limits & CTL_LIM_ANTIOVERLOAD) != 0U);
    if (r.tlm.p_q22[0] != 0 || r.tlm.p_q22[1] != 0) {
        print_error("antioverload.mode %g: P_L %.4f W, P_R %.4f W with both wires at 5 N\n",
                    (double)ao_mode, fq(r.tlm.p_q22[0], 22U), fq(r.tlm.p_q22[1], 22U));
    }
    assert_int_equal(r.tlm.p_q22[0], 0);
    assert_int_equal(r.tlm.p_q22[1], 0);
    assert_int_equal(r.out.dac_code[0], 0);
    assert_int_equal(r.out.dac_code[1], 0);
}

static void test_diff_antioverload_thesis_mode(void **state)
{
    (void)state;
    s_both_overloaded(1.0f);
}

static void test_diff_antioverload_inside_mode(void **state)
{
    (void)state;
    s_both_overloaded(2.0f);
}

/* Open loop with the rapid-heating rule through the whole path: ref 10 W.
 * Tick 1: no current yet -> R untrusted -> Pmax = Plo -> 2.92 W, code 922.
 * Tick 2: the wire voltage says R = 95 ohm at the current of code 922 ->
 * cold wire -> Pmax = Phi -> 10 W, code sqrt(10/90)/0.8*4095 = 1706.3.
 * R tolerance: the V code is the nearest to 95 ohm * I, 0.5 code *
 * 1.526 mV / 0.18 A = 4.2 mohm, plus the current's Q24/Q32 rounding. */
static void test_openloop_rapid_heating_path(void **state)
{
    (void)state;
    rig_t r;
    s_rig_init(&r, NULL, 0.0f);
    r.cmd.mode = CTL_MODE_OPENLOOP;
    r.cmd.ref_q22 = tq(10.0, 22);
    s_tick(&r);
    assert_int_equal(r.tlm.p_q22[0], r.cfg.rapid.plo_q22);
    assert_int_equal(r.out.dac_code[0], 922);
    assert_int_equal(r.out.dac_code[1], 0);
    const double i = fq(r.tlm.i_q24[0], 24U);
    ASSERT_NEAR(i, 922.0 * 0.8 / 4095.0, 1e-6);
    const double gv = (double)r.p.v[CTL_P_CAL_V_L_GAIN];
    r.raw.v_code[0] = (uint16_t)lround(95.0 * i / gv);
    s_tick(&r);
    ASSERT_NEAR(fq(r.tlm.r_q16[0], 16U), 95.0, 0.5 * gv / i + 1e-4);
    assert_int_equal(r.tlm.pmax_q22[0], r.cfg.rapid.phi_q22);
    assert_int_equal(r.tlm.p_q22[0], tq(10.0, 22));
    ASSERT_NEAR(r.out.dac_code[0], sqrt(10.0 / 90.0) / 0.8 * 4095.0, 0.5005);
    assert_true((r.tlm.limits & CTL_LIM_RAPID_L) == 0U);
    /* Right wire: no current ever flowed -> untrusted. */
    assert_int_equal(r.tlm.r_q16[1], -1);
    /* Wire heats up: R = 82 ohm -> Plo again. */
    const double i2 = fq(r.tlm.i_q24[0], 24U);
    r.raw.v_code[0] = (uint16_t)lround(82.0 * i2 / gv);
    s_tick(&r);
    ASSERT_NEAR(fq(r.tlm.r_q16[0], 16U), 82.0, 0.5 * gv / i2 + 1e-4);
    assert_int_equal(r.tlm.p_q22[0], r.cfg.rapid.plo_q22);
    /* Open wire (full-scale voltage): Plo, never Phi. */
    r.raw.v_code[0] = 65535U;
    s_tick(&r);
    s_tick(&r);
    assert_int_equal(r.tlm.pmax_q22[0], r.cfg.rapid.plo_q22);
}

/* ctl_pos_ref_lowpass against the form it replaces, the widened
 * difference times alpha rounded by q_rshift64_sym_fast and the sum
 * saturated (bit for bit): every pair of the int32 corners and near-corner
 * values of ref and u at the ends and middle of alpha's range [0, 2^30],
 * then 2 000 000 random triples (ref and u over the whole int32 range or
 * near each other, alpha over [0, 2^30]). */
static int32_t s_pos_ref_widened(int32_t ref, int32_t u, int32_t alpha)
{
    const int64_t dref = (int64_t)u - (int64_t)ref;
    return q_sat32((int64_t)ref + q_rshift64_sym_fast(dref * alpha, 30U));
}

static void test_pos_ref_lowpass_equals_widened_form(void **state)
{
    (void)state;
    const int32_t edge[] = {INT32_MIN, INT32_MIN + 1, -(1 << 30), -2, -1, 0, 1, 2,
                            1 << 30, INT32_MAX - 1, INT32_MAX};
    const int32_t alphas[] = {0, 1, 2, 3, 1 << 29, (1 << 30) - 1, 1 << 30};
    const size_t ne = sizeof edge / sizeof edge[0];
    for (size_t a = 0; a < sizeof alphas / sizeof alphas[0]; ++a) {
        for (size_t i = 0; i < ne; ++i) {
            for (size_t j = 0; j < ne; ++j) {
                assert_int_equal(ctl_pos_ref_lowpass(edge[i], edge[j], alphas[a]),
                                 s_pos_ref_widened(edge[i], edge[j], alphas[a]));
            }
        }
    }
    uint64_t seed = 0x9E3779B97F4A7C15ULL;
    for (unsigned k = 0U; k < 2000000U; ++k) {
        const int32_t ref = (int32_t)(uint32_t)tu_rand(&seed);
        int32_t u = (int32_t)(uint32_t)tu_rand(&seed);
        if ((k & 1U) != 0U) {
            /* near the reference: the rounding of small steps and ties */
            u = q_add(ref, (int32_t)(tu_rand(&seed) % 4097U) - 2048);
        }
        const int32_t alpha = (int32_t)(tu_rand(&seed) % ((1ULL << 30) + 1U));
        assert_int_equal(ctl_pos_ref_lowpass(ref, u, alpha), s_pos_ref_widened(ref, u, alpha));
    }
}

/* ctl_dw_ref against q_mul(w, r, 16), the saturated form it replaces, bit
 * for bit: every int32 corner and near-corner r at the ends and middle of
 * w's range [0, 2^16] (force.dw and pos.force_dw in [0, 1]), then
 * 2 000 000 random pairs (r over the whole int32 range, w over [0, 2^16],
 * half of them r at a rounding tie). */
static void test_dw_ref_equals_q_mul(void **state)
{
    (void)state;
    const int32_t edge[] = {INT32_MIN, INT32_MIN + 1, -(1 << 30), -32769, -32768, -2, -1, 0,
                            1, 2, 32768, 1 << 30, INT32_MAX - 1, INT32_MAX};
    const int32_t ws[] = {0, 1, 2, 32767, 32768, 65535, 65536};
    for (size_t a = 0; a < sizeof ws / sizeof ws[0]; ++a) {
        for (size_t i = 0; i < sizeof edge / sizeof edge[0]; ++i) {
            assert_int_equal(ctl_dw_ref(ws[a], edge[i]), q_mul(ws[a], edge[i], 16U));
        }
    }
    uint64_t seed = 0xBF58476D1CE4E5B9ULL;
    for (unsigned k = 0U; k < 2000000U; ++k) {
        int32_t r = (int32_t)(uint32_t)tu_rand(&seed);
        const int32_t w = (int32_t)(tu_rand(&seed) % 65537U);
        if ((k & 1U) != 0U) {
            /* w = 2^15 makes odd r a tie of the 16-bit rounding */
            r = (int32_t)(((uint32_t)r & ~1U) | 1U);
            assert_int_equal(ctl_dw_ref(32768, r), q_mul(32768, r, 16U));
        }
        assert_int_equal(ctl_dw_ref(w, r), q_mul(w, r, 16U));
    }
}

/* ctl_step's overforce trip as a window on the raw code (cfg.lc_ok_lo,
 * lc_ok_span from ctl_config_compile) against the test it replaces,
 * |F| >= fover or the code at a rail with F = ctl_cal_force(code), for
 * every code of both channels: 98 parameter sets with the gain at the
 * ends and middle of the range that compiles, of either sign, one that
 * rounds to 0 in Q38, the offset at both rails, next to them and mid-scale, and
 * sup.fover at both ends of its range. */
static int s_trip_reference(const ctl_cfg_t *cfg, unsigned ch, uint32_t code)
{
    const int32_t f = ctl_cal_force(&cfg->cal, ch, (uint16_t)code);
    return (f >= cfg->fover_q22) || (f <= -cfg->fover_q22) || (code == 0U) ||
           (code == 0xFFFFU);
}

static void test_overforce_window_equals_force_test(void **state)
{
    (void)state;
    /* +-0.0078 N/code: the largest that fits Q38 (2^31 / 2^38 = 0.0078125) */
    const float gains[] = {0.0078f, 2.74658e-4f, 1.0e-6f, 1.0e-13f, -1.0e-6f, -2.74658e-4f, -0.0078f};
    const float offs[] = {0.0f, 1.0f, 2.0f, 32768.0f, 65533.0f, 65534.0f, 65535.0f};
    const float fovers[] = {0.5f, 9.0f};
    unsigned sets = 0U;
    /* k runs over every (gain, offset, fover) triple; the right channel
     * takes the gain three and the offset two entries further on. */
    for (size_t k = 0U; k < 98U; ++k) {
        const size_t g = k / 14U;
        const size_t o = (k / 2U) % 7U;
        ctl_params_t p;
        ctl_cfg_t cfg;
        int bad = -1;
        ctl_params_defaults(&p);
        assert_int_equal(ctl_params_set(&p, "cal.lc_l_gain", gains[g]), PRM_OK);
        assert_int_equal(ctl_params_set(&p, "cal.lc_r_gain", gains[(g + 3U) % 7U]), PRM_OK);
        assert_int_equal(ctl_params_set(&p, "cal.lc_l_offset", offs[o]), PRM_OK);
        assert_int_equal(ctl_params_set(&p, "cal.lc_r_offset", offs[(o + 2U) % 7U]), PRM_OK);
        assert_int_equal(ctl_params_set(&p, "sup.fover", fovers[k % 2U]), PRM_OK);
        /* fmin < fmax < fover (ctl_config_compile's rules) */
        assert_int_equal(ctl_params_set(&p, "antislack.fmin", 0.1f), PRM_OK);
        assert_int_equal(ctl_params_set(&p, "antioverload.fmax", 0.4f), PRM_OK);
        assert_int_equal(ctl_config_compile(&p, &cfg, &bad), PRM_OK);
        ++sets;
        for (unsigned ch = 0U; ch < 2U; ++ch) {
            for (uint32_t code = 0U; code <= 0xFFFFU; ++code) {
                const int trip = ((code - cfg.lc_ok_lo[ch]) > cfg.lc_ok_span[ch]) ? 1 : 0;
                if (trip != s_trip_reference(&cfg, ch, code)) {
                    print_error("set %u ch %u code %u: window %d\n", sets, ch, code, trip);
                    fail();
                }
            }
        }
    }
    print_message("overforce window: %u parameter sets, every code equal\n", sets);
    assert_int_equal(sets, 98U);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mode_off_is_safe),
        cmocka_unit_test(test_overforce_latches),
        cmocka_unit_test(test_overforce_default_cal_full_scale),
        cmocka_unit_test(test_diff_equal_forces_at_fmin),
        cmocka_unit_test(test_diff_taut_wires),
        cmocka_unit_test(test_diff_sign_and_ceiling),
        cmocka_unit_test(test_diff_antioverload_thesis_mode),
        cmocka_unit_test(test_diff_antioverload_inside_mode),
        cmocka_unit_test(test_openloop_rapid_heating_path),
        cmocka_unit_test(test_pos_ref_lowpass_equals_widened_form),
        cmocka_unit_test(test_dw_ref_equals_q_mul),
        cmocka_unit_test(test_overforce_window_equals_force_test),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
