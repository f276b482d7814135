/* The board's command path (firmware/service/svc_cmd.c) on its own, and
 * host_sim obeying it in closed loop: what each command frame changes,
 * that refused frames change nothing, and that on a bus the board boots
 * disarmed, arms on ARM, changes mode on SET_MODE and latches KEEPALIVE
 * when the bus goes silent. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "ctl_cfgbuf.h"
#include "hal_can_sim.h"
#include "sim.h"
#include "svc_cmd.h"
#include "svc_test_rig.h"
#include "sma_proto.h"
#include "sup_supervisor.h"

#define NODE 3U

static svc_frame_t s_frame(uint32_t func, uint8_t len)
{
    svc_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = (func << SMA_NODE_BITS) | NODE;
    f.len = len;
    return f;
}

static svc_frame_t s_cmd(uint8_t c)
{
    svc_frame_t f = s_frame(SMA_FUNC_COMMAND, SMA_LEN_COMMAND);
    sma_command_msg_t m = {c};
    f.len = sma_pack_command(&m, f.data);
    return f;
}

static svc_frame_t s_mode(uint8_t mode)
{
    svc_frame_t f = s_frame(SMA_FUNC_SET_MODE, SMA_LEN_SET_MODE);
    sma_set_mode_msg_t m = {mode};
    f.len = sma_pack_set_mode(&m, f.data);
    return f;
}

static svc_frame_t s_wave(uint8_t shape, uint8_t seg, double amp, double off, double dur_s,
                          uint8_t repeat)
{
    svc_frame_t f = s_frame(SMA_FUNC_WAVEFORM, SMA_LEN_WAVEFORM);
    sma_waveform_msg_t m = {shape, seg, (int16_t)lround(amp * 256.0),
                            (int16_t)lround(off * 256.0), (uint16_t)lround(dur_s * 1000.0),
                            repeat};
    f.len = sma_pack_waveform(&m, f.data);
    return f;
}

static sma_ack_msg_t s_ack(const svc_frame_t *out)
{
    assert_int_equal(out->id, (SMA_FUNC_ACK << SMA_NODE_BITS) | NODE);
    sma_ack_msg_t a;
    uint16_t d = 0;
    assert_int_equal(sma_unpack_ack(&a, out->data, out->len, &d), SMA_PROTO_ERR_OK);
    return a;
}

static void test_mode_setpoint_requests(void **state)
{
    (void)state;
    rig_t *r = rig_new(NODE);
    svc_cmd_t *b = &r->b;
    svc_frame_t out;
    svc_frame_t f = s_mode(SMA_MODE_DIFF);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    assert_int_equal(s_ack(&out).err, SMA_PROTO_ERR_OK);
    assert_int_equal(b->cmd.mode, CTL_MODE_DIFF);
    assert_int_equal(b->mode_set, 1);

    /* Setpoint 1.25 N: Q16 on the bus, Q22 in the core, exact. */
    f = s_frame(SMA_FUNC_SETPOINT, SMA_LEN_SETPOINT);
    sma_setpoint_msg_t sp = {(int32_t)(1.25 * 65536.0)};
    f.len = sma_pack_setpoint(&sp, f.data);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    assert_int_equal(b->cmd.ref_q22, (int32_t)(1.25 * 4194304.0));

    /* Requests reach the tick one per tick, in order; ESTOP jumps the
     * queue; a full queue answers BUSY; ESTOP is never dropped. */
    const uint8_t seq0 = b->cmd.req_seq;
    f = s_cmd(SMA_COMMAND_CLEAR_FAULTS);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    f = s_cmd(SMA_COMMAND_ARM);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    f = s_cmd(SMA_COMMAND_DISARM);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    f = s_cmd(SMA_COMMAND_ARM);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    assert_int_equal(s_ack(&out).err, SMA_PROTO_ERR_OK);
    f = s_cmd(SMA_COMMAND_ARM);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    assert_int_equal(s_ack(&out).err, SMA_PROTO_ERR_BUSY);
    f = s_cmd(SMA_COMMAND_ESTOP);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    assert_int_equal(s_ack(&out).err, SMA_PROTO_ERR_OK);
    const uint8_t want[] = {SUP_REQ_ESTOP, SUP_REQ_CLEAR, SUP_REQ_ARM, SUP_REQ_DISARM};
    for (unsigned i = 0; i < 4; ++i) {
        svc_cmd_pre_tick(b);
        assert_int_equal(b->cmd.req, want[i]);
        assert_int_equal(b->cmd.req_seq, (uint8_t)(seq0 + i + 1U));
    }
    svc_cmd_pre_tick(b); /* empty: nothing new for the supervisor */
    assert_int_equal(b->cmd.req_seq, (uint8_t)(seq0 + 4U));

    /* KEEPALIVE, addressed or broadcast (no answer to a broadcast). */
    const uint32_t ka = b->cmd.keepalive_seq;
    f = s_cmd(SMA_COMMAND_KEEPALIVE);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    f = s_frame(SMA_FUNC_BCAST, SMA_LEN_BCAST);
    f.id = 0x000;
    sma_bcast_msg_t bc = {SMA_COMMAND_KEEPALIVE};
    f.len = sma_pack_bcast(&bc, f.data);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 0);
    assert_int_equal(b->cmd.keepalive_seq, ka + 2U);
    free(r);
}

/* Malformed frames are answered with the reason, counted, and change
 * nothing else: the whole board struct except the counter is the same. */
static void test_refused_change_nothing(void **state)
{
    (void)state;
    rig_t *r = rig_new(NODE);
    svc_cmd_t *b = &r->b;
    svc_frame_t bad[6];
    bad[0] = s_mode(SMA_MODE_DIFF);
    bad[0].len = 2; /* wrong DLC */
    bad[1] = s_mode(9); /* not a mode */
    bad[2] = s_cmd(SMA_COMMAND_ARM);
    bad[2].len = 0;
    bad[3] = s_frame(0x3f, 8); /* unknown function at our node */
    bad[4] = s_wave(SMA_WAVE_SHAPE_SINE, 0, 1.0, 0.0, 0.0, 0); /* period 0 < min */
    bad[5] = s_wave(SMA_WAVE_SHAPE_STEP, 3, 1.0, 0.0, 1.0, 0); /* out of order */
    const uint8_t why[] = {SMA_PROTO_ERR_DLC, SMA_PROTO_ERR_ENUM, SMA_PROTO_ERR_DLC,
                           SMA_PROTO_ERR_UNKNOWN_ID, SMA_PROTO_ERR_RANGE, SMA_PROTO_ERR_STATE};
    for (unsigned i = 0; i < 6; ++i) {
        svc_cmd_t before = *b;
        svc_frame_t out;
        assert_int_equal(svc_cmd_rx(b, &bad[i], &out), 1);
        assert_int_equal(s_ack(&out).err, why[i]);
        assert_int_equal(b->rx_refused, before.rx_refused + 1U);
        before.rx_refused = b->rx_refused;
        assert_memory_equal(&before, b, sizeof before);
    }
    /* Another node's frame is not ours: ignored, counted, not answered. */
    svc_frame_t other = s_mode(SMA_MODE_DIFF);
    other.id = (SMA_FUNC_SET_MODE << SMA_NODE_BITS) | (NODE + 1U);
    svc_frame_t out;
    assert_int_equal(svc_cmd_rx(b, &other, &out), 0);
    assert_int_equal(b->rx_ignored, 1U);
    assert_int_equal(b->mode_set, 0);
    free(r);
}

static void test_waveform_program(void **state)
{
    (void)state;
    rig_t *r = rig_new(NODE);
    svc_cmd_t *b = &r->b;
    svc_frame_t out;
    /* 0.5 N step for 1 ms (5 ticks at 5 kHz), a ramp of +1 N over 2 ms,
     * played twice. */
    svc_frame_t f = s_wave(SMA_WAVE_SHAPE_STEP, 0, 0.5, 0.0, 0.001, 0);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    f = s_wave(SMA_WAVE_SHAPE_RAMP, 1, 1.0, 0.5, 0.002, 0);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    assert_int_equal(b->ref_set, 0); /* nothing plays before the end segment */
    f = s_wave(SMA_WAVE_SHAPE_OFF, 2, 0.0, 0.0, 0.001, 2);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    assert_int_equal(s_ack(&out).err, SMA_PROTO_ERR_OK);
    assert_int_equal(b->ref_set, 1);
    for (int rep = 0; rep < 2; ++rep) {
        for (int k = 0; k < 15; ++k) {
            ctl_cmd_t c = b->cmd;
            (void)isr_svc_cmd_ref_q22(b, &c.ref_q22);
            const double want = k < 5 ? 0.5 : 0.5 + (k - 5) / 10.0;
            assert_true(fabs((double)c.ref_q22 / 4194304.0 - want) < 1e-6);
            b->cmd = c;
        }
    }
    /* Done: holds the last value (0.5 + 0.9 N). */
    ctl_cmd_t c = b->cmd;
    (void)isr_svc_cmd_ref_q22(b, &c.ref_q22);
    assert_true(fabs((double)c.ref_q22 / 4194304.0 - 1.4) < 1e-6);
    free(r);
}

/* The longest program the bus carries: segments 0..14 and the end frame at
 * seg 15, the largest number the 4-bit field holds (the end takes a
 * segment number, so 15 segments, not CTL_WAVE_SEGS = 16: smactl refuses
 * a 16th). Each a 1 ms (5-tick) step of its own value, played once in
 * order; then the last value holds. */
static void test_waveform_longest_program(void **state)
{
    (void)state;
    rig_t *r = rig_new(NODE);
    svc_cmd_t *b = &r->b;
    svc_frame_t out;
    for (uint8_t g = 0; g < 15U; ++g) {
        /* values g / 8 N, exact in Q8 and Q22 */
        svc_frame_t f = s_wave(SMA_WAVE_SHAPE_STEP, g, 0.125 * g, 0.0, 0.001, 0);
        assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
        assert_int_equal(s_ack(&out).err, SMA_PROTO_ERR_OK);
    }
    assert_int_equal(b->ref_set, 0);
    svc_frame_t f = s_wave(SMA_WAVE_SHAPE_OFF, 15, 0.0, 0.0, 0.001, 1);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    assert_int_equal(s_ack(&out).err, SMA_PROTO_ERR_OK);
    assert_int_equal(b->ref_set, 1);
    for (int k = 0; k < 100; ++k) {
        ctl_cmd_t c = b->cmd;
        assert_int_equal(isr_svc_cmd_ref_q22(b, &c.ref_q22), 1);
        const int g = k / 5 < 15 ? k / 5 : 14;
        assert_int_equal(c.ref_q22, g * 524288); /* g / 8 N in Q22 */
    }
    free(r);
}

/* host_sim on a bus, in process: a sink plays the laptop. */
typedef struct {
    int keepalive_until_ms;   /* send keepalives every 10 ms until then */
    int arm_ms, mode_off_ms;
    int state_at_arm;         /* supervisor state just before ARM */
    long running_tick, mode_off_tick, off_seen_tick, fault_tick;
    int fault_code;
    double p_after_fault;
    long tick;
} laptop_t;

/* A frame from the laptop into the simulated controller: the board
 * service's pass after this tick takes it (hal_can_sim.h). */
static void s_deliver(const svc_frame_t *f)
{
    hal_can_frame_t h;
    svc_frame_to_hal(f, 1U, &h);
    assert_int_equal(hal_can_sim_deliver(&h), 0);
}

static void s_laptop(void *ctx, const sim_tick_t *tk)
{
    laptop_t *l = ctx;
    const long ms10 = lround(tk->t_s * 1e4); /* 0.1 ms units */
    const int ms = (int)(ms10 / 10);
    const int on_ms = (ms10 % 10) == 0;
    if (on_ms && ms <= l->keepalive_until_ms && ms % 10 == 0) {
        svc_frame_t f = s_cmd(SMA_COMMAND_KEEPALIVE);
        s_deliver(&f);
    }
    if (on_ms && ms == l->arm_ms) {
        l->state_at_arm = tk->tlm->sup_state;
        svc_frame_t f = s_cmd(SMA_COMMAND_ARM);
        s_deliver(&f);
    }
    if (l->running_tick < 0 && tk->tlm->sup_state == SUP_RUNNING) {
        l->running_tick = l->tick;
    }
    if (on_ms && ms == l->mode_off_ms) {
        svc_frame_t f = s_mode(SMA_MODE_OFF);
        s_deliver(&f);
        l->mode_off_tick = l->tick;
    }
    if (l->mode_off_tick >= 0 && l->off_seen_tick < 0 && tk->tlm->mode == CTL_MODE_OFF) {
        l->off_seen_tick = l->tick;
    }
    if (l->fault_tick < 0 && tk->tlm->fault != 0U) {
        l->fault_tick = l->tick;
        l->fault_code = tk->tlm->fault;
    }
    if (l->fault_tick >= 0) {
        const double p = (double)(tk->tlm->p_q22[0] + tk->tlm->p_q22[1]) / 4194304.0;
        l->p_after_fault = p > l->p_after_fault ? p : l->p_after_fault;
    }
    l->tick++;
}

static laptop_t s_run_bus(const char *scn, double keepalive_s, int keepalive_until_ms,
                            int arm_ms, int mode_off_ms, double duration)
{
    static sim_setup_t su;
    char err[256];
    assert_int_equal(sim_setup_init(&su, scn, err, sizeof err), 0);
    char v[32];
    snprintf(v, sizeof v, "%g", keepalive_s);
    assert_int_equal(sim_setup_set(&su, "sup.keepalive_s", v, err, sizeof err), 0);
    su.bus = 1U;
    su.node = NODE;
    su.canfd = 1U;
    su.duration = duration;
    laptop_t l = {keepalive_until_ms, arm_ms, mode_off_ms, -1, -1, -1, -1, -1, 0, 0.0, 0};
    assert_true(sim_run(&su, s_laptop, &l, err, sizeof err) > 0);
    return l;
}

/* A laptop that sets a setpoint, plays a board waveform and stops it. */
typedef struct {
    double ref_playing, ref_after_stop;
} wave_laptop_t;

static void s_wave_laptop(void *ctx, const sim_tick_t *tk)
{
    wave_laptop_t *l = ctx;
    const long t01 = lround(tk->t_s * 1e4); /* 0.1 ms units */
    if (t01 == 500) {
        svc_frame_t f = s_cmd(SMA_COMMAND_ARM); /* f_ref is reported while running */
        s_deliver(&f);
    } else if (t01 == 1000) {
        svc_frame_t f = s_frame(SMA_FUNC_SETPOINT, SMA_LEN_SETPOINT);
        sma_setpoint_msg_t sp = {(int32_t)(1.25 * 65536.0)};
        f.len = sma_pack_setpoint(&sp, f.data);
        s_deliver(&f);
    } else if (t01 == 2000) {
        svc_frame_t f = s_wave(SMA_WAVE_SHAPE_STEP, 0, 0.5, 1.0, 0.01, 0);
        s_deliver(&f);
        f = s_wave(SMA_WAVE_SHAPE_OFF, 1, 0.0, 0.0, 0.001, 0);
        s_deliver(&f);
    } else if (t01 == 3000) {
        l->ref_playing = (double)tk->tlm->f_ref_q22 / 4194304.0;
    } else if (t01 == 4000) {
        svc_frame_t f = s_wave(SMA_WAVE_SHAPE_OFF, 0, 0.0, 0.0, 0.001, 0);
        s_deliver(&f);
    } else if (t01 == 5000) {
        l->ref_after_stop = (double)tk->tlm->f_ref_q22 / 4194304.0;
    }
}

/* host_sim's tick, like the firmware's, lets the generator write a copy of
 * the command: once the program is stopped the bus setpoint stands again
 * (ctl_wave.h: "the reference is the setpoint again"). */
static void test_host_sim_wave_stop_restores_setpoint(void **state)
{
    (void)state;
    static sim_setup_t su;
    char err[256];
    assert_int_equal(sim_setup_init(&su, "fig5.4", err, sizeof err), 0);
    su.bus = 1U;
    su.node = NODE;
    su.canfd = 1U;
    su.duration = 0.6;
    wave_laptop_t l = {0.0, 0.0};
    assert_true(sim_run(&su, s_wave_laptop, &l, err, sizeof err) > 0);
    /* The commanded values (offset 1 + step 0.5 N; the setpoint 1.25 N),
     * to within the Q22 reference's 2.4e-7 N step. */
    assert_true(fabs(l.ref_playing - 1.5) < 1e-6);
    assert_true(fabs(l.ref_after_stop - 1.25) < 1e-6);
}

static void test_host_sim_on_a_bus(void **state)
{
    (void)state;
    /* fig5.4 (single wire); its scenario settles before t = 0, so the
     * sink's clock starts at the first logged tick. */
    laptop_t l = s_run_bus("fig5.4", 0.5, 100000, 200, 600, 1.0);
    /* No virtual operator on a bus: still disarmed 200 ms in. */
    assert_int_equal(l.state_at_arm, SUP_DISARMED);
    /* ARM received between ticks k and k+1 takes effect at tick k+1. */
    assert_int_equal(l.running_tick, 200 * 5 + 1);
    /* SET_MODE OFF likewise, one tick later. */
    assert_int_equal(l.off_seen_tick, l.mode_off_tick + 1);
    assert_int_equal(l.fault_tick, -1);

    /* The bus goes silent at 300 ms with sup.keepalive_s = 0.5: KEEPALIVE
     * latches 0.5 s after the last keepalive, within the rotated check's
     * bound P ceil(K / P) + P - 1 ticks for K = keepalive_s * rate
     * (docs/safety.md, fault 13; P = SUP_ROT_TICKS), counted here from the
     * tick before the keepalive's (+ 1), never before K; the heaters are
     * at zero from that tick on. */
    const long k_ticks = 2500;
    const long p_rot = (long)SUP_ROT_TICKS;
    const long ka_bound = p_rot * ((k_ticks + p_rot - 1) / p_rot) + p_rot - 1;
    l = s_run_bus("fig5.4", 0.5, 300, 100, 100000, 1.5);
    assert_true(l.fault_tick >= 0);
    assert_int_equal(l.fault_code, SUP_F_KEEPALIVE);
    const long last_ka = 300 * 5;
    printf("keepalive: last at tick %ld, fault at tick %ld (%.1f ms later)\n", last_ka,
           l.fault_tick, (double)(l.fault_tick - last_ka) / 5.0);
    assert_true(l.fault_tick > last_ka + k_ticks - 2);
    assert_true(l.fault_tick <= last_ka + ka_bound + 1);
    assert_true(l.p_after_fault == 0.0);
}

/* TARE: taken on without an answer, a second one BUSY while the first
 * collects, SVC_TARE_TICKS ticks of codes gathered, then one ACK with the
 * application's verdict (a refusal counts as refused, not obeyed). */
static void test_tare_deferred(void **state)
{
    (void)state;
    rig_t *r = rig_new(NODE);
    svc_cmd_t *b = &r->b;
    svc_tare_buf_t *buf = calloc(1, sizeof *buf);
    assert_non_null(buf);
    svc_frame_t out;
    const uint16_t lc[2] = {32800U, 32700U};
    assert_int_equal(svc_cmd_tare_feed(b, buf, lc), 0); /* none pending: nothing kept */
    assert_int_equal(buf->n, 0);
    svc_frame_t f = s_cmd(SMA_COMMAND_TARE);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 0);       /* answered when done */
    assert_true((b->pending & SVC_CMD_PEND_TARE) != 0U);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    assert_int_equal(s_ack(&out).err, SMA_PROTO_ERR_BUSY);
    for (unsigned k = 1; k < SVC_TARE_TICKS; ++k) {
        assert_int_equal(svc_cmd_tare_feed(b, buf, lc), 0);
    }
    assert_int_equal(svc_cmd_tare_feed(b, buf, lc), 1);
    assert_int_equal(buf->code[0][SVC_TARE_TICKS - 1U], 32800U);
    assert_int_equal(buf->code[1][0], 32700U);
    const uint32_t ok = b->rx_ok, refused = b->rx_refused;
    svc_cmd_answer_tare(b, SMA_PROTO_ERR_RANGE, (2U << 8) | 1U, &out);
    const sma_ack_msg_t a = s_ack(&out);
    assert_int_equal(a.req_func, SMA_FUNC_COMMAND);
    assert_int_equal(a.err, SMA_PROTO_ERR_RANGE);
    assert_int_equal(a.detail, (2U << 8) | 1U);
    assert_int_equal(b->rx_ok, ok - 1U);
    assert_int_equal(b->rx_refused, refused + 1U);
    assert_int_equal(b->pending & SVC_CMD_PEND_TARE, 0);
    /* Refused while a heating mode was set over the bus. */
    f = s_mode(SMA_MODE_DIFF);
    (void)svc_cmd_rx(b, &f, &out);
    f = s_cmd(SMA_COMMAND_TARE);
    assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    assert_int_equal(s_ack(&out).err, SMA_PROTO_ERR_STATE);
    assert_int_equal(b->pending & SVC_CMD_PEND_TARE, 0);
    free(buf);
    free(r);
}

/* Found by tests/fuzz: a broadcast DISARM meeting a full request queue was
 * dropped but counted as obeyed. It is not answered (a broadcast), so the
 * counters are the only trace: refused, not ok. */
static void test_bcast_disarm_queue_full(void **state)
{
    (void)state;
    rig_t *r = rig_new(NODE);
    svc_cmd_t *b = &r->b;
    svc_frame_t out;
    for (unsigned k = 0; k < SVC_CMD_REQ_QUEUE; ++k) {
        svc_frame_t f = s_cmd(SMA_COMMAND_ARM);
        assert_int_equal(svc_cmd_rx(b, &f, &out), 1);
    }
    svc_frame_t f = s_frame(SMA_FUNC_BCAST, SMA_LEN_BCAST);
    f.id = 0x000;
    const sma_bcast_msg_t bc = {SMA_COMMAND_DISARM};
    f.len = sma_pack_bcast(&bc, f.data);
    const uint32_t ok = b->rx_ok, refused = b->rx_refused;
    assert_int_equal(svc_cmd_rx(b, &f, &out), 0);
    assert_int_equal(b->rx_ok, ok);
    assert_int_equal(b->rx_refused, refused + 1U);
    free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mode_setpoint_requests),
        cmocka_unit_test(test_refused_change_nothing),
        cmocka_unit_test(test_waveform_program),
        cmocka_unit_test(test_waveform_longest_program),
        cmocka_unit_test(test_host_sim_wave_stop_restores_setpoint),
        cmocka_unit_test(test_host_sim_on_a_bus),
        cmocka_unit_test(test_tare_deferred),
        cmocka_unit_test(test_bcast_disarm_queue_full),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
