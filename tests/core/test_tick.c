/* The supervised tick (ctl_tick.c): the snapshot's state and mode agree on
 * the ticks where the supervisor changes its mind. A heartbeat pairs the
 * two (svc_stream.c), so a snapshot saying RUNNING with mode OFF would tell
 * the laptop the board runs nothing; the socketcan test saw exactly that on
 * the arming tick once (1 heartbeat in 500 ticks falls on it). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "ctl_config.h"
#include "ctl_tick.h"

typedef struct {
    ctl_params_t p;
    ctl_cfg_t cfg;
    ctl_core_t b;
    ctl_cmd_t cmd;
    ctl_raw_t raw;
    ctl_out_t out;
    tlm_snapshot_t tlm;
} rig_t;

/* Both wires at about 1 N (the default offset plus 1 N of codes), the
 * voltage sense live. */
static void s_rig_init(rig_t *r)
{
    int bad = -1;
    memset(r, 0, sizeof *r);
    ctl_params_defaults(&r->p);
    assert_int_equal(ctl_config_compile(&r->p, &r->cfg, &bad), PRM_OK);
    ctl_core_init(&r->b, 0U);
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        const double off = (double)r->p.v[ch == 0U ? CTL_P_CAL_LC_L_OFF : CTL_P_CAL_LC_R_OFF];
        const double gain = (double)r->p.v[ch == 0U ? CTL_P_CAL_LC_L_GAIN : CTL_P_CAL_LC_R_GAIN];
        r->raw.lc_code[ch] = (uint16_t)lround(off + 1.0 / gain);
        r->raw.v_code[ch] = 4000U;
    }
    r->cmd.mode = CTL_MODE_DIFF;
}

static void s_tick(rig_t *r)
{
    /* The low bit of a live 16-bit converter toggles: the stuck-ADC check
     * sees fresh data. */
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        r->raw.lc_code[ch] ^= 1U;
        r->raw.v_code[ch] ^= 1U;
    }
    isr_ctl_tick(&r->b, &r->cfg, &r->cmd, &r->raw, &r->out, &r->tlm);
}

static void s_request(rig_t *r, uint8_t req)
{
    r->cmd.req = req;
    r->cmd.req_seq++;
}

/* The output of a tick is off: no power, no current, amplifiers disabled. */
static void s_assert_off(const rig_t *r)
{
    assert_int_equal(r->out.amp_enable, 0);
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        assert_int_equal(r->out.dac_code[ch], 0);
        assert_int_equal(r->tlm.p_q22[ch], 0);
        assert_int_equal(r->tlm.i_q24[ch], 0);
    }
}

static void s_boot(rig_t *r)
{
    for (unsigned i = 0U; i < r->cfg.sup.boot_ticks; ++i) {
        s_tick(r);
        s_assert_off(r);
        assert_int_equal(r->tlm.mode, CTL_MODE_OFF);
    }
    assert_int_equal(r->tlm.sup_state, SUP_DISARMED);
}

static void test_arming_tick_reports_the_mode_it_runs(void **state)
{
    (void)state;
    rig_t r;
    s_rig_init(&r);
    s_boot(&r);
    /* DIFF commanded while disarmed: nothing runs, the snapshot says OFF. */
    s_tick(&r);
    assert_int_equal(r.tlm.sup_state, SUP_DISARMED);
    assert_int_equal(r.tlm.mode, CTL_MODE_OFF);
    /* The arming tick: the law ran with its output held off (the
     * supervisor decides after it), and the snapshot says RUNNING, DIFF. */
    s_request(&r, SUP_REQ_ARM);
    s_tick(&r);
    assert_int_equal(r.tlm.sup_state, SUP_RUNNING);
    assert_int_equal(r.tlm.mode, CTL_MODE_DIFF);
    s_assert_off(&r);
    /* From the next tick the output follows the mode. */
    s_tick(&r);
    assert_int_equal(r.tlm.sup_state, SUP_RUNNING);
    assert_int_equal(r.tlm.mode, CTL_MODE_DIFF);
    assert_int_equal(r.out.amp_enable, 1);
}

static void test_cut_ticks_report_off(void **state)
{
    (void)state;
    static const struct {
        uint8_t req;
        uint8_t state;
    } cases[] = {{SUP_REQ_DISARM, SUP_DISARMED}, {SUP_REQ_ESTOP, SUP_ESTOP}};
    for (size_t k = 0U; k < sizeof cases / sizeof cases[0]; ++k) {
        rig_t r;
        s_rig_init(&r);
        s_boot(&r);
        s_request(&r, SUP_REQ_ARM);
        s_tick(&r);
        s_tick(&r);
        assert_int_equal(r.out.amp_enable, 1);
        /* The law ran in DIFF on this tick; the supervisor cut it, and the
         * snapshot names the state and the mode that follow. */
        s_request(&r, cases[k].req);
        s_tick(&r);
        assert_int_equal(r.tlm.sup_state, cases[k].state);
        assert_int_equal(r.tlm.mode, CTL_MODE_OFF);
        s_assert_off(&r);
        s_tick(&r);
        assert_int_equal(r.tlm.mode, CTL_MODE_OFF);
        s_assert_off(&r);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_arming_tick_reports_the_mode_it_runs),
        cmocka_unit_test(test_cut_ticks_report_off),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
