/* proto/generated: generated pack/unpack, the streamer, command checks and
 * parameter requests over CAN; host_sim's candump writer and SocketCAN
 * open path. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "can_dump.h"
#include "can_sock.h"
#include "ctl_cfgbuf.h"
#include "sim.h"
#include "svc_cmd.h"
#include "sma_proto.h"
#include "svc_stream.h"
#include "sup_supervisor.h"

/* The protocol's value tables are the firmware's codes. */
_Static_assert((int)SMA_MODE_OFF == (int)CTL_MODE_OFF && (int)SMA_MODE_SINGLE == (int)CTL_MODE_SINGLE &&
                   (int)SMA_MODE_DIFF == (int)CTL_MODE_DIFF && (int)SMA_MODE_POS == (int)CTL_MODE_POS &&
                   (int)SMA_MODE_OPENLOOP == (int)CTL_MODE_OPENLOOP,
               "mode table");
_Static_assert((int)SMA_PRM_ERR_UNKNOWN_KEY == (int)PRM_E_UNKNOWN_KEY &&
                   (int)SMA_PRM_ERR_NOT_FINITE == (int)PRM_E_NOT_FINITE && (int)SMA_PRM_ERR_RANGE == (int)PRM_E_RANGE &&
                   (int)SMA_PRM_ERR_NOT_INTEGER == (int)PRM_E_NOT_INTEGER &&
                   (int)SMA_PRM_ERR_INCONSISTENT == (int)PRM_E_INCONSISTENT &&
                   (int)SMA_PRM_ERR_PARSE == (int)PRM_E_PARSE,
               "prm_err table");
_Static_assert((int)SMA_STATE_BOOT == (int)SUP_BOOT && (int)SMA_STATE_DISARMED == (int)SUP_DISARMED &&
                   (int)SMA_STATE_ARMED == (int)SUP_ARMED && (int)SMA_STATE_RUNNING == (int)SUP_RUNNING &&
                   (int)SMA_STATE_FAULT == (int)SUP_FAULT && (int)SMA_STATE_ESTOP == (int)SUP_ESTOP,
               "state table");
_Static_assert((int)SMA_FAULT__COUNT == (int)SUP_F_COUNT && (int)SMA_FAULT_OVERFORCE == (int)SUP_F_OVERFORCE &&
                   (int)SMA_FAULT_LIMIT == (int)SUP_F_LIMIT && (int)SMA_FAULT_ESTOP == (int)SUP_F_ESTOP &&
                   (int)SMA_FAULT_KEEPALIVE == (int)SUP_F_KEEPALIVE && (int)SMA_FAULT_SUPPLY == (int)SUP_F_SUPPLY,
               "fault table");
_Static_assert(CTL_P_COUNT < 255, "a key index is one byte (255 = none)");

static void test_id_layout(void **state)
{
    (void)state;
    assert_int_equal(SMA_CAN_ID(SMA_FUNC_HEARTBEAT, 1), 0x021);
    assert_int_equal(SMA_CAN_ID(SMA_FUNC_TLM_FD, 31), (0x0C << 5) | 31);
    uint8_t node = 99;
    assert_int_equal(sma_msg_lookup(0x021, &node), SMA_MSG_HEARTBEAT);
    assert_int_equal(node, 1);
    assert_int_equal(sma_msg_lookup(SMA_BCAST_ID, &node), SMA_MSG_BCAST);
    assert_int_equal(sma_msg_lookup(0x001, &node), -1);    /* func 0, node 1: reserved */
    assert_int_equal(sma_msg_lookup(0x7ff, &node), -1);
    assert_int_equal(sma_msg_lookup(0x800, &node), -1);
    /* every function code is below 64 and unique */
    for (int i = 0; i < SMA_MSG__COUNT; ++i) {
        assert_true(sma_msg_info[i].func < 64);
        for (int j = i + 1; j < SMA_MSG__COUNT; ++j) {
            assert_int_not_equal(sma_msg_info[i].func, sma_msg_info[j].func);
        }
        assert_true(sma_msg_info[i].len <= (sma_msg_info[i].fd ? 64 : 8));
    }
}

static void test_heartbeat_bytes(void **state)
{
    (void)state;
    sma_heartbeat_msg_t h = {SMA_STATE_RUNNING, SMA_MODE_DIFF, SMA_FAULT_OVERFORCE, 0x21,
                             0x123456, 200};
    uint8_t b[8];
    assert_int_equal(sma_pack_heartbeat(&h, b), 8);
    const uint8_t want[8] = {3, 2, 1, 0x21, 0x56, 0x34, 0x12, 200};
    assert_memory_equal(b, want, 8);
    sma_heartbeat_msg_t g;
    uint16_t d = 0;
    assert_int_equal(sma_unpack_heartbeat(&g, b, 8, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(g.state, h.state);
    assert_int_equal(g.mode, h.mode);
    assert_int_equal(g.fault, h.fault);
    assert_int_equal(g.limits, h.limits);
    assert_int_equal(g.uptime, h.uptime);
    assert_int_equal(g.isr_load, h.isr_load);
}

static void test_fd_roundtrip_extremes(void **state)
{
    (void)state;
    sma_tlm_fd_msg_t m;
    memset(&m, 0, sizeof m);
    m.seq = 0xBEEF;
    m.mode = SMA_MODE_POS;
    m.fault = SMA_FAULT_SUPPLY;
    m.tick = 0xA5;
    for (int k = 0; k < 2; ++k) {
        sma_tlm_fd_sample_t *s = &m.s[k];
        s->f_ref = k ? -16384 : 16383;
        s->fm_l = k ? 16383 : -16384;
        s->fm_r = -1;
        s->fraw_l = 1;
        s->fraw_r = -2;
        s->theta = -16384;
        s->theta_ref = 16383;
        s->r_l = 8191;
        s->r_r = 0;
        s->pmax_l = 2047;
        s->pmax_r = 1;
        s->p_l = 8191;
        s->p_r = 4096;
        s->p_diff = -8192;
        s->p_as = 511;
        s->p_ao = 256;
        s->i_l = 2047;
        s->i_r = 1024;
        s->limits = 0x3f;
    }
    uint8_t b[64];
    assert_int_equal(sma_pack_tlm_fd(&m, b), 64);
    sma_tlm_fd_msg_t g;
    uint16_t d = 0;
    assert_int_equal(sma_unpack_tlm_fd(&g, b, 64, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(g.seq, m.seq);
    assert_int_equal(g.tick, m.tick);
    assert_int_equal(g.fault, m.fault);
    for (int k = 0; k < 2; ++k) {
        const sma_tlm_fd_sample_t *a = &g.s[k], *e = &m.s[k];
        const long got[] = {a->f_ref, a->fm_l, a->fm_r, a->fraw_l, a->fraw_r, a->theta,
                            a->theta_ref, a->r_l, a->r_r, a->pmax_l, a->pmax_r, a->p_l,
                            a->p_r, a->p_diff, a->p_as, a->p_ao, a->i_l, a->i_r, a->limits};
        const long want[] = {e->f_ref, e->fm_l, e->fm_r, e->fraw_l, e->fraw_r, e->theta,
                             e->theta_ref, e->r_l, e->r_r, e->pmax_l, e->pmax_r, e->p_l,
                             e->p_r, e->p_diff, e->p_as, e->p_ao, e->i_l, e->i_r, e->limits};
        for (size_t j = 0; j < sizeof got / sizeof got[0]; ++j) {
            assert_int_equal(got[j], want[j]);
        }
    }
}

static void test_malformed_unpack_changes_nothing(void **state)
{
    (void)state;
    uint16_t d = 0;
    uint8_t b[8] = {0};
    sma_set_mode_msg_t sm = {SMA_MODE_DIFF};
    /* wrong DLC */
    assert_int_equal(sma_unpack_set_mode(&sm, b, 2, &d), SMA_PROTO_ERR_DLC);
    assert_int_equal(d, 2);
    assert_int_equal(sm.mode, SMA_MODE_DIFF);
    /* bad enum */
    b[0] = 7;
    assert_int_equal(sma_unpack_set_mode(&sm, b, 1, &d), SMA_PROTO_ERR_ENUM);
    assert_int_equal(d, 0);
    assert_int_equal(sm.mode, SMA_MODE_DIFF);
    /* out of range: setpoint above +180 (2^-16 units) */
    sma_setpoint_msg_t sp = {12345};
    sma_setpoint_msg_t big = {(int32_t)(181 * 65536)};
    sma_pack_setpoint(&big, b);
    assert_int_equal(sma_unpack_setpoint(&sp, b, 4, &d), SMA_PROTO_ERR_RANGE);
    assert_int_equal(sp.ref, 12345);
    sma_setpoint_msg_t edge = {(int32_t)(-180 * 65536)};
    sma_pack_setpoint(&edge, b);
    assert_int_equal(sma_unpack_setpoint(&sp, b, 4, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(sp.ref, edge.ref);
    /* waveform period 0 is below its minimum */
    sma_waveform_msg_t w = {SMA_WAVE_SHAPE_SINE, 0, 256, 0, 1000, 0}, w2 = w;
    w2.period = 0;
    sma_pack_waveform(&w2, b);
    assert_int_equal(sma_unpack_waveform(&w, b, 8, &d), SMA_PROTO_ERR_RANGE);
    assert_int_equal(d, 4);
    assert_int_equal(w.period, 1000);
}

static svc_rx_result_t s_rx(uint32_t id, const uint8_t *data, uint8_t len, svc_rx_t *rx,
                            sma_ack_msg_t *ack)
{
    svc_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    memcpy(f.data, data, len);
    return svc_rx_decode(3, &f, rx, ack);
}

static void test_rx_decode(void **state)
{
    (void)state;
    svc_rx_t rx;
    sma_ack_msg_t ack;
    const uint8_t arm[1] = {SMA_COMMAND_ARM};
    assert_int_equal(s_rx(SMA_CAN_ID(SMA_FUNC_COMMAND, 3), arm, 1, &rx, &ack), SVC_RX_OK);
    assert_int_equal(rx.msg, SMA_MSG_COMMAND);
    assert_int_equal(rx.u.command.cmd, SMA_COMMAND_ARM);
    /* another node's command, and board -> laptop frames: ignored */
    assert_int_equal(s_rx(SMA_CAN_ID(SMA_FUNC_COMMAND, 4), arm, 1, &rx, &ack), SVC_RX_IGNORE);
    const uint8_t hb[8] = {0};
    assert_int_equal(s_rx(SMA_CAN_ID(SMA_FUNC_HEARTBEAT, 3), hb, 8, &rx, &ack), SVC_RX_IGNORE);
    /* unknown id addressed to us */
    assert_int_equal(s_rx(SMA_CAN_ID(0x3f, 3), arm, 1, &rx, &ack), SVC_RX_REFUSED);
    assert_int_equal(ack.err, SMA_PROTO_ERR_UNKNOWN_ID);
    assert_int_equal(ack.req_func, 0x3f);
    /* wrong DLC, bad enum */
    assert_int_equal(s_rx(SMA_CAN_ID(SMA_FUNC_COMMAND, 3), hb, 8, &rx, &ack), SVC_RX_REFUSED);
    assert_int_equal(ack.err, SMA_PROTO_ERR_DLC);
    assert_int_equal(ack.detail, 8);
    const uint8_t bad[1] = {200};
    assert_int_equal(s_rx(SMA_CAN_ID(SMA_FUNC_COMMAND, 3), bad, 1, &rx, &ack), SVC_RX_REFUSED);
    assert_int_equal(ack.err, SMA_PROTO_ERR_ENUM);
    /* broadcast: e-stop yes, arm no */
    const uint8_t es[1] = {SMA_COMMAND_ESTOP};
    assert_int_equal(s_rx(SMA_BCAST_ID, es, 1, &rx, &ack), SVC_RX_OK);
    assert_int_equal(rx.msg, SMA_MSG_BCAST);
    assert_int_equal(s_rx(SMA_BCAST_ID, arm, 1, &rx, &ack), SVC_RX_REFUSED);
    assert_int_equal(ack.err, SMA_PROTO_ERR_ENUM);
    /* the ack frame */
    svc_frame_t f;
    svc_frame_ack(3, &ack, &f);
    assert_int_equal(f.id, SMA_CAN_ID(SMA_FUNC_ACK, 3));
    assert_int_equal(f.len, 4);
}

/* What host_sim's --set key=text does to a set: the error code of the
 * first check that fails, PRM_OK if the set is accepted. */
static prm_err_t s_cli_set(const char *key, const char *text)
{
    static sim_setup_t su;
    char err[256];
    assert_int_equal(sim_setup_init(&su, "fig6.22", err, sizeof err), 0);
    const int i = prm_find(ctl_param_defs, CTL_P_COUNT, key);
    assert_true(i >= 0);
    const prm_err_t want = prm_check(&ctl_param_defs[i], strtof(text, NULL));
    const int rc = sim_setup_set(&su, key, text, err, sizeof err);
    assert_int_equal(rc == 0, want == PRM_OK);
    if (rc != 0) {
        return want;
    }
    ctl_cfg_t cfg;
    int bad = -1;
    const prm_err_t e = ctl_config_compile(&su.ctl, &cfg, &bad);
    assert_int_equal(sim_setup_validate(&su, err, sizeof err) == 0, e == PRM_OK);
    return e;
}

static prm_err_t s_can_set(ctl_params_t *live, ctl_cfgbuf_t *cb, const char *key, float v,
                           float *now)
{
    sma_param_req_msg_t req = {0, SMA_PARAM_OP_SET, 0, v};
    const int i = prm_find(ctl_param_defs, CTL_P_COUNT, key);
    assert_true(i >= 0);
    req.key = (uint8_t)i;
    req.key_hash = svc_key_hash16(key);
    /* through the wire: pack, check, unpack */
    svc_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = SMA_CAN_ID(SMA_FUNC_PARAM_REQ, 3);
    f.len = sma_pack_param_req(&req, f.data);
    svc_rx_t rx;
    sma_ack_msg_t ack;
    assert_int_equal(svc_rx_decode(3, &f, &rx, &ack), SVC_RX_OK);
    sma_param_rsp_msg_t rsp;
    const ctl_params_t before = *live;
    const unsigned gen = cb->generation;
    svc_param_handle(&rx.u.param_req, live, cb, &rsp);
    assert_int_equal(rsp.key, i);
    assert_int_equal(rsp.key_hash8, req.key_hash & 0xffU); /* the echo */
    if (rsp.err != PRM_OK) {
        assert_memory_equal(&before, live, sizeof before);
        assert_int_equal(cb->generation, gen);
    } else {
        assert_int_equal(cb->generation, gen + 1U);
    }
    svc_frame_t out;
    svc_frame_param_rsp(3, &rsp, &out);
    sma_param_rsp_msg_t back;
    uint16_t d;
    assert_int_equal(sma_unpack_param_rsp(&back, out.data, out.len, &d), SMA_PROTO_ERR_OK);
    *now = back.value;
    return (prm_err_t)back.err;
}

static void test_param_set_like_cli(void **state)
{
    (void)state;
    static ctl_cfgbuf_t cb;
    static sim_setup_t su;
    char err[256];
    assert_int_equal(sim_setup_init(&su, "fig6.22", err, sizeof err), 0);
    ctl_params_t live = su.ctl;
    int bad = -1;
    assert_int_equal(ctl_cfgbuf_init(&cb, &live, &bad), PRM_OK);
    static const struct {
        const char *key;
        const char *text;
        float v;
        prm_err_t want;
    } cases[] = {
        {"force.kp", "135", 135.0f, PRM_OK},
        {"force.kp", "1001", 1001.0f, PRM_E_RANGE},
        {"force.kp", "-1", -1.0f, PRM_E_RANGE},
        {"force.kp", "inf", INFINITY, PRM_E_NOT_FINITE},
        {"force.kp", "nan", NAN, PRM_E_NOT_FINITE},
        {"antioverload.mode", "1.5", 1.5f, PRM_E_NOT_INTEGER},
        {"antioverload.mode", "1", 1.0f, PRM_OK},
        {"rapid.rt", "95", 95.0f, PRM_E_INCONSISTENT},   /* Rt >= Rramp */
        {"softsat.a", "0.01", 0.01f, PRM_E_RANGE},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        const prm_err_t cli = s_cli_set(cases[k].key, cases[k].text);
        float now = 0.0f;
        const int i = prm_find(ctl_param_defs, CTL_P_COUNT, cases[k].key);
        const float old = live.v[i];
        const prm_err_t can = s_can_set(&live, &cb, cases[k].key, cases[k].v, &now);
        printf("  %-18s = %-5s  --set: %d  CAN: %d (%s)\n", cases[k].key, cases[k].text,
               (int)cli, (int)can, prm_strerror(can));
        assert_int_equal(cli, cases[k].want);
        assert_int_equal(can, cli);
        if (can == PRM_OK) {
            assert_true(now == cases[k].v);
        } else {
            assert_true(now == old);
        }
    }
    /* unknown key index, get */
    sma_param_req_msg_t req = {250, SMA_PARAM_OP_SET, 0, 1.0f};
    sma_param_rsp_msg_t rsp;
    svc_param_handle(&req, &live, &cb, &rsp);
    assert_int_equal(rsp.err, PRM_E_UNKNOWN_KEY);
    req.key = (uint8_t)CTL_P_FORCE_KP;
    req.op = SMA_PARAM_OP_GET;
    req.key_hash = svc_key_hash16("force.kp");
    svc_param_handle(&req, &live, &cb, &rsp);
    assert_int_equal(rsp.err, PRM_OK);
    assert_true(rsp.value == 135.0f);
    /* A laptop whose table has another key at this index (another
     * firmware): the hash of its name does not match, so a SET is refused
     * UNKNOWN_KEY and nothing changes -- for every other key's hash. */
    const ctl_params_t before = live;
    const unsigned gen = cb.generation;
    req.op = SMA_PARAM_OP_SET;
    req.value = 200.0f; /* in force.kp's range: only the hash can refuse it */
    for (int k = 0; k < (int)CTL_P_COUNT; ++k) {
        if (k == (int)CTL_P_FORCE_KP) {
            continue;
        }
        req.key_hash = svc_key_hash16(ctl_param_defs[k].key);
        assert_true(req.key_hash != svc_key_hash16("force.kp")); /* no collision in the table */
        svc_param_handle(&req, &live, &cb, &rsp);
        assert_int_equal(rsp.err, PRM_E_UNKNOWN_KEY);
    }
    assert_memory_equal(&before, &live, sizeof before);
    assert_int_equal(cb.generation, gen);
    /* FNV-1a of "a" is 0xe40c292c (the published test vector), folded
     * 0xe40c ^ 0x292c = 0xcd20. */
    assert_int_equal(svc_key_hash16("a"), 0xcd20);
}

static void s_snap(tlm_snapshot_t *t, uint32_t tick)
{
    memset(t, 0, sizeof *t);
    t->tick = tick;
    t->mode = SMA_MODE_DIFF;
    t->f_ref_q22 = (int32_t)(1.5 * 4194304.0);
    t->fm_q22[0] = (int32_t)(2.25 * 4194304.0);
    t->fm_q22[1] = -(int32_t)(0.75 * 4194304.0);
    t->r_q16[0] = -1;
    t->r_q16[1] = 90 * 65536;
    t->p_q22[0] = 14 * 4194304;
    t->i_q24[0] = (int32_t)(0.4 * 16777216.0);
    t->theta_q22 = -(int32_t)(12.5 * 4194304.0);
    t->limits = CTL_LIM_RAPID_L;
}

static void test_streamer_fd(void **state)
{
    (void)state;
    svc_streamer_t st;
    svc_streamer_init(&st, 2, 1, 5000);
    svc_frame_t fr[SVC_STREAM_MAX_FRAMES];
    tlm_snapshot_t t;
    int fd_frames = 0, hb = 0, status = 0;
    for (uint32_t k = 0; k < 5000; ++k) {
        s_snap(&t, k);
        const int n = svc_stream_tick(&st, &t, NULL, fr);
        for (int i = 0; i < n; ++i) {
            if (fr[i].id == SMA_CAN_ID(SMA_FUNC_TLM_FD, 2)) {
                assert_int_equal(fr[i].len, 64);
                assert_true(fr[i].fd);
                sma_tlm_fd_msg_t m;
                uint16_t d;
                assert_int_equal(sma_unpack_tlm_fd(&m, fr[i].data, 64, &d), SMA_PROTO_ERR_OK);
                assert_int_equal(m.seq, fd_frames);
                assert_int_equal(m.tick, (k - 1U) & 0xffU);
                assert_int_equal(m.s[1].fm_l, 2304);     /* 2.25 N * 1024 */
                assert_int_equal(m.s[1].fm_r, -768);
                assert_int_equal(m.s[1].r_l, SMA_TLM_FD_R_L_NONE);
                assert_int_equal(m.s[1].r_r, 90 * 32);
                assert_int_equal(m.s[1].i_l, 410);       /* 0.4 A * 1024 = 409.6 */
                assert_int_equal(m.s[1].theta, -1600);
                ++fd_frames;
            } else if (fr[i].id == SMA_CAN_ID(SMA_FUNC_HEARTBEAT, 2)) {
                ++hb;
            } else if (fr[i].id == SMA_CAN_ID(SMA_FUNC_STATUS, 2)) {
                sma_status_msg_t m;
                uint16_t d;
                assert_int_equal(sma_unpack_status(&m, fr[i].data, fr[i].len, &d), SMA_PROTO_ERR_OK);
                assert_int_equal(m.rx_refused, 0); /* bs NULL: no counters */
                ++status;
            } else {
                fail_msg("unexpected id 0x%03x", (unsigned)fr[i].id);
            }
        }
    }
    assert_int_equal(fd_frames, 2500);   /* every tick, two per frame */
    assert_int_equal(hb, 10);            /* 10 Hz */
    assert_int_equal(status, 1);         /* 1 Hz */
}

static void test_streamer_classic(void **state)
{
    (void)state;
    svc_streamer_t st;
    svc_streamer_init(&st, 2, 0, 5000);
    assert_int_equal(svc_streamer_set_div(&st, SMA_STREAM_TLM_FD, 1), SMA_PROTO_ERR_ENUM);
    assert_int_equal(svc_streamer_set_div(&st, 9, 1), SMA_PROTO_ERR_ENUM);
    svc_frame_t fr[SVC_STREAM_MAX_FRAMES];
    tlm_snapshot_t t;
    int count[64] = {0};
    for (uint32_t k = 0; k < 5000; ++k) {
        s_snap(&t, k);
        const int n = svc_stream_tick(&st, &t, NULL, fr);
        for (int i = 0; i < n; ++i) {
            assert_false(fr[i].fd);
            assert_true(fr[i].len <= 8);
            count[fr[i].id >> SMA_NODE_BITS]++;
        }
    }
    assert_int_equal(count[SMA_FUNC_TLM_FORCE], 1000);
    assert_int_equal(count[SMA_FUNC_TLM_POWER], 1000);
    assert_int_equal(count[SMA_FUNC_TLM_POS], 1000);
    assert_int_equal(count[SMA_FUNC_HEARTBEAT], 10);
    assert_int_equal(count[SMA_FUNC_TLM_FD], 0);
    /* a rate set over CAN: force stream at 100 Hz, power off */
    assert_int_equal(svc_streamer_set_div(&st, SMA_STREAM_TLM_FORCE, 50), SMA_PROTO_ERR_OK);
    assert_int_equal(svc_streamer_set_div(&st, SMA_STREAM_TLM_POWER, 0), SMA_PROTO_ERR_OK);
    memset(count, 0, sizeof count);
    for (uint32_t k = 0; k < 5000; ++k) {
        s_snap(&t, k);
        const int n = svc_stream_tick(&st, &t, NULL, fr);
        for (int i = 0; i < n; ++i) {
            count[fr[i].id >> SMA_NODE_BITS]++;
        }
    }
    assert_int_equal(count[SMA_FUNC_TLM_FORCE], 100);
    assert_int_equal(count[SMA_FUNC_TLM_POWER], 0);
}

static void test_candump_format(void **state)
{
    (void)state;
    svc_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = 0x021;
    f.len = 3;
    f.data[0] = 0xDE;
    f.data[1] = 0xAD;
    f.data[2] = 0x01;
    char line[256];
    /* candump -l's stamp: 10-digit seconds, 6-digit microseconds */
    assert_true(can_dump_format(line, sizeof line, 1700000000500000LL, "can0", &f) > 0);
    assert_string_equal(line, "(1700000000.500000) can0 021#DEAD01");
    f.fd = 1;
    f.id = 0x181;
    f.len = 2;
    assert_true(can_dump_format(line, sizeof line, 200, "vcan1", &f) > 0);
    assert_string_equal(line, "(0000000000.000200) vcan1 181##1DEAD");
    assert_int_equal(can_dump_format(line, sizeof line, -1, "can0", &f), -1);
    f.fd = 0;
    f.len = 12;
    assert_int_equal(can_dump_format(line, sizeof line, 0, "can0", &f), -1);
}

static void test_candump_start(void **state)
{
    (void)state;
    int64_t us = -1;
    assert_int_equal(can_dump_parse_start("1700000000.000001", &us), 0);
    assert_int_equal(us, 1700000000000001LL);
    assert_int_equal(can_dump_parse_start("1700000000.25", &us), 0);
    assert_int_equal(us, 1700000000250000LL);
    assert_int_equal(can_dump_parse_start("0", &us), 0);
    assert_int_equal(us, 0);
    assert_int_equal(can_dump_parse_start("9999999999.999999", &us), 0);
    static const char *const bad[] = {"", ".5", "1.", "1.0000001", "10000000000", "-1",
                                      "1e9", "17x", " 1", "1.5 "};
    for (unsigned i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        assert_int_equal(can_dump_parse_start(bad[i], &us), -1);
    }
    /* simulated time on top of the start, in whole microseconds */
    const char *path = "test_proto_candump_start.log"; /* in the test's directory */
    can_dump_t d;
    assert_int_equal(can_dump_open(&d, path, "can0", 1700000000999900LL), 0);
    svc_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = 0x021;
    f.len = 1;
    can_dump_write(&d, 0.0002, &f, 1);
    assert_int_equal(can_dump_close(&d), 0);
    FILE *in = fopen(path, "r");
    char line[128] = "";
    assert_non_null(fgets(line, sizeof line, in));
    fclose(in);
    remove(path);
    assert_string_equal(line, "(1700000001.000100) can0 021#00\n");
}

static void test_socket_open_fails_cleanly(void **state)
{
    (void)state;
    can_sock_t c;
    char err[256];
    assert_int_equal(can_sock_open(&c, "smanosuchif0", 1, 1, err, sizeof err), -1);
    printf("  %s\n", err);
    assert_true(strstr(err, "socket(AF_CAN)") != NULL || strstr(err, "no such interface") != NULL);
    assert_int_equal(can_sock_open(&c, "vcan0", 40, 1, err, sizeof err), -1);
    assert_true(strstr(err, "--node 40") != NULL);
}

/* The virtual board's answers (the command path host_sim runs,
 * svc_cmd_rx), on a classic bus. */
static void test_virtual_board_answers(void **state)
{
    (void)state;
    static ctl_cfgbuf_t cb;
    static svc_cmd_t b;
    ctl_params_t p;
    ctl_params_defaults(&p);
    int bad = -1;
    assert_int_equal(ctl_cfgbuf_init(&cb, &p, &bad), PRM_OK);
    svc_cmd_init(&b, 4, 0, 5000, &p, &cb);
    svc_streamer_t *st = &b.st;
    svc_frame_t in, out;
    memset(&in, 0, sizeof in);
    sma_stream_rate_msg_t sr = {SMA_STREAM_TLM_FORCE, 0, 10};
    in.id = SMA_CAN_ID(SMA_FUNC_STREAM_RATE, 4);
    in.len = sma_pack_stream_rate(&sr, in.data);
    assert_int_equal(svc_cmd_rx(&b, &in, &out), 1);
    assert_int_equal(st->div[SMA_STREAM_TLM_FORCE], 10);
    assert_int_equal(out.id, SMA_CAN_ID(SMA_FUNC_ACK, 4));
    sma_ack_msg_t a;
    uint16_t d;
    assert_int_equal(sma_unpack_ack(&a, out.data, out.len, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(a.err, SMA_PROTO_ERR_OK);
    assert_int_equal(a.req_func, SMA_FUNC_STREAM_RATE);
    /* TLM_FD on a classic bus: refused, divider unchanged */
    sr.stream = SMA_STREAM_TLM_FD;
    in.len = sma_pack_stream_rate(&sr, in.data);
    assert_int_equal(svc_cmd_rx(&b, &in, &out), 1);
    assert_int_equal(sma_unpack_ack(&a, out.data, out.len, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(a.err, SMA_PROTO_ERR_ENUM);
    assert_int_equal(st->div[SMA_STREAM_TLM_FD], 0);
    /* truncated frame: DLC, nothing changed */
    sr.stream = SMA_STREAM_TLM_FORCE;
    sr.div = 99;
    in.len = sma_pack_stream_rate(&sr, in.data);
    in.len = 3;
    assert_int_equal(svc_cmd_rx(&b, &in, &out), 1);
    assert_int_equal(sma_unpack_ack(&a, out.data, out.len, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(a.err, SMA_PROTO_ERR_DLC);
    assert_int_equal(a.detail, 3);
    assert_int_equal(st->div[SMA_STREAM_TLM_FORCE], 10);
    /* another node's: no answer */
    in.id = SMA_CAN_ID(SMA_FUNC_STREAM_RATE, 5);
    assert_int_equal(svc_cmd_rx(&b, &in, &out), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_id_layout),
        cmocka_unit_test(test_heartbeat_bytes),
        cmocka_unit_test(test_fd_roundtrip_extremes),
        cmocka_unit_test(test_malformed_unpack_changes_nothing),
        cmocka_unit_test(test_rx_decode),
        cmocka_unit_test(test_param_set_like_cli),
        cmocka_unit_test(test_streamer_fd),
        cmocka_unit_test(test_streamer_classic),
        cmocka_unit_test(test_candump_format),
        cmocka_unit_test(test_candump_start),
        cmocka_unit_test(test_socket_open_fails_cleanly),
        cmocka_unit_test(test_virtual_board_answers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
