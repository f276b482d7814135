/* The safety supervisor (sup_supervisor.c) on its own: states, every
 * fault detected within its stated bound, output cut in the detecting
 * tick, no automatic re-arm, clear only once the cause has gone. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "ctl_config.h"
#include "sup_supervisor.h"

#define Q22(x) ((int32_t)((x) * 4194304.0))
#define Q16(x) ((int32_t)((x) * 65536.0))

/* The bound of a rotated check with a debounce of w ticks (sup_supervisor.c):
 * it runs every P = SUP_ROT_TICKS ticks and trips after
 * k = ceil((w - 1) / P) + 1 consecutive checks that see the condition (the
 * first and the last (k - 1) P >= w - 1 ticks apart); the first check comes
 * at most P - 1 ticks after the condition starts, so the detection tick,
 * counted from the first tick with the cause, is at most
 * (P - 1) + (k - 1) P + 1 = k P. */
static unsigned s_rot_checks(unsigned w)
{
    return (w <= 1U) ? 1U : (w - 1U + SUP_ROT_TICKS - 1U) / SUP_ROT_TICKS + 1U;
}

static unsigned s_rot_bound(unsigned w)
{
    return SUP_ROT_TICKS * s_rot_checks(w);
}

/* The rig's inputs, flat; s_tick lays them out as the tick does (raw
 * samples, command, snapshot, previous outputs) and points sup_in_t at
 * them. */
typedef struct {
    uint16_t lc_code[2];
    int32_t f_raw_q22[2];
    int32_t f_filt_q22[2];
    int32_t r_fresh_q16[2];
    int32_t p_prev_q22[2];
    uint16_t dac_prev[2];
    uint16_t v_code[2];
    int32_t enc_count;
    uint8_t status;
    uint8_t din;
    uint16_t vsup_code;
    uint8_t req;
    uint8_t req_seq;
    uint8_t link;
    uint32_t keepalive_seq;
    uint8_t mode_active;
} in_t;

typedef struct {
    ctl_cfg_t cfg;
    sup_t s;
    in_t in;
    uint8_t seq;
    ctl_raw_t raw;
    ctl_cmd_t cmd;
    tlm_snapshot_t tlm;
} rig_t;

/* A healthy running pair: 1 N on each wire, 0.5 W, R = 90 ohm, live codes. */
static void s_rig(rig_t *r)
{
    ctl_params_t p;
    ctl_params_defaults(&p);
    int bad = -1;
    assert_int_equal(ctl_config_compile(&p, &r->cfg, &bad), PRM_OK);
    sup_init(&r->s, 0U);
    memset(&r->in, 0, sizeof r->in);
    for (int ch = 0; ch < 2; ++ch) {
        r->in.lc_code[ch] = 32768U + 3641U; /* ~1 N */
        r->in.f_raw_q22[ch] = Q22(1.0);
        r->in.f_filt_q22[ch] = Q22(1.0);
        r->in.r_fresh_q16[ch] = Q16(90.0);
        r->in.p_prev_q22[ch] = Q22(0.5);
        r->in.v_code[ch] = 4000U;
        r->in.dac_prev[ch] = 380U;
    }
    r->in.mode_active = 1U;
    r->seq = 0U;
}

/* One supervisor tick on the rig's inputs as they are. */
static uint8_t s_step(rig_t *r)
{
    memset(&r->raw, 0, sizeof r->raw);
    memset(&r->cmd, 0, sizeof r->cmd);
    memset(&r->tlm, 0, sizeof r->tlm);
    for (int ch = 0; ch < 2; ++ch) {
        r->raw.lc_code[ch] = r->in.lc_code[ch];
        r->raw.v_code[ch] = r->in.v_code[ch];
        r->tlm.fraw_q22[ch] = r->in.f_raw_q22[ch];
        r->tlm.fm_q22[ch] = r->in.f_filt_q22[ch];
        r->tlm.r_fresh_q16[ch] = r->in.r_fresh_q16[ch];
    }
    r->raw.enc_count = r->in.enc_count;
    r->raw.status = r->in.status;
    r->raw.din = r->in.din;
    r->raw.vsup_code = r->in.vsup_code;
    r->cmd.mode = r->in.mode_active; /* any mode other than off */
    r->cmd.req = r->in.req;
    r->cmd.req_seq = r->in.req_seq;
    r->cmd.link = r->in.link;
    r->cmd.keepalive_seq = r->in.keepalive_seq;
    const sup_in_t in = {&r->raw, &r->cmd, &r->tlm, r->in.p_prev_q22, r->in.dac_prev};
    return isr_sup_step(&r->s, &r->cfg.sup, &in);
}

static uint8_t s_tick(rig_t *r)
{
    /* Live ADC: the low bit of every code toggles, as a 16-bit converter's
     * noise does, so the stuck check sees fresh data. */
    for (int ch = 0; ch < 2; ++ch) {
        if (r->in.lc_code[ch] != 0U && r->in.lc_code[ch] != 0xFFFFU) {
            r->in.lc_code[ch] ^= 1U;
        }
        r->in.v_code[ch] ^= 1U;
    }
    return s_step(r);
}

static void s_request(rig_t *r, uint8_t req)
{
    r->in.req = req;
    r->in.req_seq = ++r->seq;
}

/* Boot, arm, run. */
static void s_run(rig_t *r)
{
    for (unsigned i = 0; i < r->cfg.sup.boot_ticks; ++i) {
        assert_int_equal(s_tick(r), 0);
    }
    assert_int_equal(r->s.state, SUP_DISARMED);
    s_request(r, SUP_REQ_ARM);
    assert_int_equal(s_tick(r), 1);
    assert_int_equal(r->s.state, SUP_RUNNING);
}

static void test_states(void **state)
{
    (void)state;
    rig_t r;
    s_rig(&r);
    /* An arm request during boot waits for the end of boot (the first tick
     * only adopts the request sequence). */
    assert_int_equal(s_tick(&r), 0);
    s_request(&r, SUP_REQ_ARM);
    for (unsigned i = 0; i + 2 < r.cfg.sup.boot_ticks; ++i) {
        assert_int_equal(s_tick(&r), 0);
        assert_int_equal(r.s.state, SUP_BOOT);
    }
    assert_int_equal(s_tick(&r), 1);
    assert_int_equal(r.s.state, SUP_RUNNING);
    r.in.mode_active = 0U;
    assert_int_equal(s_tick(&r), 0);
    assert_int_equal(r.s.state, SUP_ARMED);
    s_request(&r, SUP_REQ_DISARM);
    r.in.mode_active = 1U;
    assert_int_equal(s_tick(&r), 0);
    assert_int_equal(r.s.state, SUP_DISARMED);
    /* Repeating the same request (same seq) does nothing. */
    assert_int_equal(s_tick(&r), 0);
    assert_int_equal(r.s.state, SUP_DISARMED);
}

typedef struct {
    sup_fault_t code;
    unsigned bound;     /* detection bound in ticks after the cause starts */
    void (*cause)(rig_t *);
    void (*heal)(rig_t *);
} case_t;

static void c_overforce(rig_t *r) { r->in.f_raw_q22[1] = Q22(9.0); }
static void h_overforce(rig_t *r) { r->in.f_raw_q22[1] = Q22(1.0); }
static void c_lc_open(rig_t *r) { r->in.lc_code[0] = 0xFFFFU; }
static void h_lc_open(rig_t *r) { r->in.lc_code[0] = 32768U + 3641U; }
static void c_lc_short(rig_t *r) { r->in.lc_code[1] = 0U; }
static void h_lc_short(rig_t *r) { r->in.lc_code[1] = 32768U + 3641U; }
static void c_stale(rig_t *r) { r->in.status |= SUP_ST_ADC_STALE; }
static void h_stale(rig_t *r) { r->in.status &= (uint8_t)~SUP_ST_ADC_STALE; }
static void c_enc(rig_t *r) { r->in.enc_count += 1000; }
static void h_none(rig_t *r) { (void)r; }
static void c_wire_open(rig_t *r) { r->in.r_fresh_q16[0] = Q16(2000.0); }
static void h_wire(rig_t *r) { r->in.r_fresh_q16[0] = Q16(90.0); r->in.r_fresh_q16[1] = Q16(90.0); }
static void c_wire_short(rig_t *r) { r->in.r_fresh_q16[1] = Q16(5.0); }
static void c_overtemp(rig_t *r) { r->in.r_fresh_q16[0] = Q16(82.0); r->in.p_prev_q22[0] = Q22(3.5); }
static void h_overtemp(rig_t *r) { r->in.r_fresh_q16[0] = Q16(90.0); r->in.p_prev_q22[0] = Q22(0.5); }
static void c_noresp(rig_t *r) { r->in.p_prev_q22[1] = Q22(3.5); r->in.f_filt_q22[1] = Q22(0.0); }
static void h_noresp(rig_t *r) { r->in.p_prev_q22[1] = Q22(0.5); r->in.f_filt_q22[1] = Q22(1.0); }
static void c_limit(rig_t *r) { r->in.din |= SUP_DIN_LIMIT_HI; }
static void h_limit(rig_t *r) { r->in.din = 0U; }
static void c_estop(rig_t *r) { r->in.din |= SUP_DIN_ESTOP; }
static void c_busoff(rig_t *r) { r->in.link |= SUP_LINK_BUS_OFF; }
static void h_busoff(rig_t *r) { r->in.link = 0U; }
static void c_overrun(rig_t *r) { r->in.status |= SUP_ST_ISR_OVERRUN; }
static void h_overrun(rig_t *r) { r->in.status &= (uint8_t)~SUP_ST_ISR_OVERRUN; }

static void s_check_case(const case_t *k)
{
    rig_t r;
    s_rig(&r);
    s_run(&r);
    k->cause(&r);
    unsigned t = 0;
    uint8_t out = 1;
    while (out != 0U && t < k->bound + 10U) {
        out = s_tick(&r);
        ++t;
    }
    /* Detected within the bound, and the output is cut in that very tick. */
    printf("%-16s detected after %u tick(s), bound %u\n", sup_fault_name(k->code), t, k->bound);
    assert_int_equal(out, 0);
    assert_true(t <= k->bound);
    assert_int_equal(r.s.first_fault, k->code);
    assert_int_equal(r.s.counter[k->code], 1);
    assert_true(r.s.state == SUP_FAULT || r.s.state == SUP_ESTOP);
    /* Latched: still off after the cause has gone, no automatic re-arm. */
    k->heal(&r);
    for (int i = 0; i < 20; ++i) {
        assert_int_equal(s_tick(&r), 0);
    }
    /* Clear works once the cause has gone and leaves the board disarmed. */
    s_request(&r, SUP_REQ_CLEAR);
    assert_int_equal(s_tick(&r), 0);
    assert_int_equal(r.s.latched, 0U);
    assert_int_equal(r.s.state, SUP_DISARMED);
    s_request(&r, SUP_REQ_ARM);
    assert_int_equal(s_tick(&r), 1);
}

static void test_every_fault(void **state)
{
    (void)state;
    rig_t r;
    s_rig(&r);
    const sup_cfg_t *c = &r.cfg.sup;
    const case_t cases[] = {
        {SUP_F_OVERFORCE, 1, c_overforce, h_overforce},
        {SUP_F_LC_OPEN, 1, c_lc_open, h_lc_open},
        {SUP_F_LC_SHORT, 1, c_lc_short, h_lc_short},
        {SUP_F_ADC_STALE, c->stale_ticks, c_stale, h_stale},
        {SUP_F_ENC_GLITCH, 1, c_enc, h_none},
        /* the rotated checks: B(w) = P k ticks (s_rot_bound) */
        {SUP_F_WIRE_OPEN, s_rot_bound(c->wire_ticks), c_wire_open, h_wire},
        {SUP_F_WIRE_SHORT, s_rot_bound(c->wire_ticks), c_wire_short, h_wire},
        {SUP_F_OVERTEMP, s_rot_bound(c->hot_ticks), c_overtemp, h_overtemp},
        {SUP_F_NO_RESPONSE, s_rot_bound(c->resp_ticks), c_noresp, h_noresp},
        {SUP_F_LIMIT, 1, c_limit, h_limit},
        {SUP_F_ESTOP, 1, c_estop, h_limit},
        {SUP_F_BUS_OFF, 1, c_busoff, h_busoff},
        {SUP_F_ISR_OVERRUN, 1, c_overrun, h_overrun},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        s_check_case(&cases[i]);
    }
}

static void test_clear_refused_while_cause_present(void **state)
{
    (void)state;
    rig_t r;
    s_rig(&r);
    s_run(&r);
    c_limit(&r);
    assert_int_equal(s_tick(&r), 0);
    s_request(&r, SUP_REQ_CLEAR);
    assert_int_equal(s_tick(&r), 0);
    assert_int_not_equal(r.s.latched, 0U);
    assert_int_equal(r.s.events[SUP_EV_REQ_REFUSED], 1);
    /* Arming is refused while a fault is latched. */
    s_request(&r, SUP_REQ_ARM);
    assert_int_equal(s_tick(&r), 0);
    assert_int_equal(r.s.state, SUP_FAULT);
}

static void test_stuck_adc(void **state)
{
    (void)state;
    rig_t r;
    s_rig(&r);
    s_run(&r);
    /* Frozen codes while the DAC moves: detected after sup.stuck_ticks. */
    unsigned t = 0;
    uint8_t out = 1;
    while (out != 0U && t < r.cfg.sup.stuck_ticks + 10U) {
        r.in.dac_prev[0] = (uint16_t)(380U + (t & 1U));
        out = s_step(&r); /* no toggling: frozen */
        ++t;
    }
    printf("adc_stuck detected after %u ticks, bound %u\n", t, r.cfg.sup.stuck_ticks + 1U);
    assert_int_equal(r.s.first_fault, SUP_F_ADC_STUCK);
    assert_true(t <= r.cfg.sup.stuck_ticks + 1U);
    /* Frozen codes with a steady output (a quiet, settled loop) are not. */
    s_rig(&r);
    s_run(&r);
    for (unsigned i = 0; i < 2U * r.cfg.sup.stuck_ticks; ++i) {
        assert_int_equal(s_step(&r), 1);
    }
}

static void test_keepalive_and_boot_reasons(void **state)
{
    (void)state;
    ctl_params_t p;
    ctl_params_defaults(&p);
    assert_int_equal(ctl_params_set(&p, "sup.keepalive_s", 0.1f), PRM_OK);
    rig_t r;
    s_rig(&r);
    int bad = -1;
    assert_int_equal(ctl_config_compile(&p, &r.cfg, &bad), PRM_OK);
    s_run(&r);
    unsigned t = 0;
    while (s_tick(&r) != 0U && t < 1000U) {
        ++t;
    }
    /* 0.1 s at 5 kHz = K = 500 ticks without a keepalive since the arm;
     * the rotated check comes at its first turn K or more ticks after the
     * arm, so K..K + P - 1 (sup_supervisor.c, group 3). */
    assert_int_equal(r.s.first_fault, SUP_F_KEEPALIVE);
    assert_true(t + 1U >= 500U);
    assert_true(t + 1U <= 500U + SUP_ROT_TICKS - 1U);
    /* Released only by a clear, once keepalives flow again. */
    s_request(&r, SUP_REQ_CLEAR);
    assert_int_equal(s_tick(&r), 0);
    assert_int_not_equal(r.s.latched, 0U);
    r.in.keepalive_seq++;
    s_request(&r, SUP_REQ_CLEAR);
    assert_int_equal(s_tick(&r), 0);
    assert_int_equal(r.s.latched, 0U);

    /* A watchdog reset is reported at the next boot and must be cleared. */
    sup_init(&r.s, SUP_BOOT_WDG);
    assert_int_equal(r.s.first_fault, SUP_F_WDG_RESET);
    r.in.keepalive_seq++;
    for (unsigned i = 0; i < r.cfg.sup.boot_ticks + 5U; ++i) {
        r.in.keepalive_seq++;
        assert_int_equal(s_tick(&r), 0);
    }
    assert_int_equal(r.s.state, SUP_FAULT);

    /* So is a hard fault (hal_fault.c records it for the next boot): the
     * board boots into FAULT with heaters off, and a clear releases it
     * (the cause is an event, gone once reported). */
    sup_init(&r.s, SUP_BOOT_HARDFAULT);
    assert_int_equal(r.s.first_fault, SUP_F_HARDFAULT);
    assert_true((r.s.latched & (1UL << SUP_F_HARDFAULT)) != 0U);
    assert_int_equal(r.s.counter[SUP_F_HARDFAULT], 1U);
    for (unsigned i = 0; i < r.cfg.sup.boot_ticks + 5U; ++i) {
        r.in.keepalive_seq++;
        assert_int_equal(s_tick(&r), 0);
    }
    assert_int_equal(r.s.state, SUP_FAULT);
    s_request(&r, SUP_REQ_ARM);
    r.in.keepalive_seq++;
    assert_int_equal(s_tick(&r), 0); /* no arming over a latched fault */
    assert_int_equal(r.s.state, SUP_FAULT);
    s_request(&r, SUP_REQ_CLEAR);
    r.in.keepalive_seq++;
    assert_int_equal(s_tick(&r), 0);
    assert_int_equal(r.s.latched, 0U);
    assert_int_equal(r.s.state, SUP_DISARMED);
}

/* A board with no stored calibration refuses to arm (issue 8: 'runs the
 * compiled defaults, refuses to arm until calibrated'); the refusal is
 * counted, and the same request is taken once the calibration is there. */
static void test_uncalibrated_refuses_arm(void **state)
{
    (void)state;
    rig_t r;
    s_rig(&r);
    r.in.link = SUP_LINK_UNCAL;
    for (unsigned i = 0; i < r.cfg.sup.boot_ticks; ++i) {
        assert_int_equal(s_tick(&r), 0);
    }
    assert_int_equal(r.s.state, SUP_DISARMED);
    s_request(&r, SUP_REQ_ARM);
    for (int i = 0; i < 100; ++i) {
        assert_int_equal(s_tick(&r), 0);
    }
    assert_int_equal(r.s.state, SUP_DISARMED);
    assert_int_equal(r.s.latched, 0U);
    assert_int_equal(r.s.events[SUP_EV_REQ_REFUSED], 1U);
    r.in.link = 0U;
    assert_int_equal(s_tick(&r), 0); /* no replay of the refused request */
    assert_int_equal(r.s.state, SUP_DISARMED);
    s_request(&r, SUP_REQ_ARM);
    assert_int_equal(s_tick(&r), 1);
    assert_int_equal(r.s.state, SUP_RUNNING);
}

/* Keepalive timeout only where heat can flow: a disarmed board waiting
 * for its laptop does not latch; after ARM the age starts from zero and
 * the timeout latches within sup.keepalive_s. */
static void test_keepalive_only_when_armed(void **state)
{
    (void)state;
    ctl_params_t p;
    ctl_params_defaults(&p);
    assert_int_equal(ctl_params_set(&p, "sup.keepalive_s", 0.1f), PRM_OK);
    rig_t r;
    s_rig(&r);
    int bad = -1;
    assert_int_equal(ctl_config_compile(&p, &r.cfg, &bad), PRM_OK);
    for (unsigned i = 0; i < r.cfg.sup.boot_ticks + 1000U; ++i) {
        assert_int_equal(s_tick(&r), 0);
    }
    assert_int_equal(r.s.state, SUP_DISARMED);
    assert_int_equal(r.s.latched, 0U);
    s_request(&r, SUP_REQ_ARM);
    unsigned t = 0;
    while (s_tick(&r) != 0U && t < 1000U) {
        ++t;
    }
    /* t counts the arm tick and the running ticks after it: the fault
     * latches at the keepalive check's first turn 0.1 s at 5 kHz = K = 500
     * or more ticks after the arm (the arm stamps its own tick; the check
     * runs every P ticks): K..K + P - 1 ticks after the arm. */
    print_message("keepalive after arm: fault %u ticks after the arm\n", t);
    assert_int_equal(r.s.first_fault, SUP_F_KEEPALIVE);
    assert_true(t >= 500U);
    assert_true(t <= 500U + SUP_ROT_TICKS - 1U);
}

/* The rotated checks' counts (sup_cfg_derive, compiled from the tick
 * parameters): k checks span (k - 1) P >= w - 1 ticks, so a condition seen
 * by all of them was seen at both ends of a w-tick span, and k is the least
 * such count (one check fewer would span less). */
static void test_rotation_counts(void **state)
{
    (void)state;
    /* w over every debounce up to 4 s at 5 kHz: all of sup.wire_ticks'
     * range (at most 1000, ctl_params.h) and the defaults of sup.hot_s and
     * sup.resp_s (0.5 s and 2 s: 2 500 and 10 000 ticks). Their ranges go
     * on to 60 s x 20 kHz; s_checks is the same closed form there. */
    for (unsigned w = 1U; w <= 20000U; ++w) {
        sup_cfg_t c;
        memset(&c, 0, sizeof c);
        c.wire_ticks = (uint16_t)((w <= 1000U) ? w : 1000U);
        c.hot_ticks = w;
        c.resp_ticks = w;
        sup_cfg_derive(&c);
        assert_int_equal(c.hot_checks, s_rot_checks(w));
        assert_int_equal(c.resp_checks, s_rot_checks(w));
        assert_int_equal(c.wire_checks, s_rot_checks(c.wire_ticks));
        const unsigned k = c.hot_checks;
        assert_true((k - 1U) * SUP_ROT_TICKS + 1U >= w);
        if (k >= 2U) {
            assert_true((k - 2U) * SUP_ROT_TICKS + 1U < w);
        }
        assert_true(SUP_ROT_TICKS * k <= w + 2U * SUP_ROT_TICKS - 2U);
    }
}

/* Every phase of the rotation: a wire open that starts at any tick of the
 * rotation is caught within B(sup.wire_ticks), and one that lasts
 * sup.wire_ticks - 1 ticks never is (the debounce still means the condition
 * held for sup.wire_ticks). */
static void test_rotation_phases(void **state)
{
    (void)state;
    unsigned worst = 0U;
    for (unsigned ph = 0U; ph < SUP_ROT_TICKS; ++ph) {
        rig_t r;
        s_rig(&r);
        s_run(&r);
        for (unsigned i = 0U; i < ph; ++i) {
            assert_int_equal(s_tick(&r), 1);
        }
        /* Too short: wire_ticks - 1 ticks of an open wire. */
        for (unsigned i = 0U; i + 1U < r.cfg.sup.wire_ticks; ++i) {
            c_wire_open(&r);
            assert_int_equal(s_tick(&r), 1);
        }
        h_wire(&r);
        const unsigned w1 = r.cfg.sup.wire_ticks - 1U;
        const unsigned heal = 2U * SUP_ROT_TICKS + (SUP_ROT_TICKS - w1 % SUP_ROT_TICKS) % SUP_ROT_TICKS;
        for (unsigned i = 0U; i < heal; ++i) {
            assert_int_equal(s_tick(&r), 1);
        }
        assert_int_equal(r.s.latched, 0U);
        /* Held: caught within the bound, in every phase (the episode and
         * the healing above took w1 + heal ticks, a multiple of P). */
        c_wire_open(&r);
        unsigned t = 0U;
        uint8_t out = 1U;
        while (out != 0U && t < 100U) {
            out = s_tick(&r);
            ++t;
        }
        assert_int_equal(r.s.first_fault, SUP_F_WIRE_OPEN);
        assert_true(t >= r.cfg.sup.wire_ticks);
        assert_true(t <= s_rot_bound(r.cfg.sup.wire_ticks));
        worst = (t > worst) ? t : worst;
    }
    print_message("wire_open over the rotation's phases: worst %u ticks, bound %u\n", worst,
                  s_rot_bound(5U));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_states),
        cmocka_unit_test(test_every_fault),
        cmocka_unit_test(test_clear_refused_while_cause_present),
        cmocka_unit_test(test_stuck_adc),
        cmocka_unit_test(test_keepalive_and_boot_reasons),
        cmocka_unit_test(test_uncalibrated_refuses_arm),
        cmocka_unit_test(test_keepalive_only_when_armed),
        cmocka_unit_test(test_rotation_counts),
        cmocka_unit_test(test_rotation_phases),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
