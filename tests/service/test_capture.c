/* The capture buffer (firmware/service/svc_capture.c): trigger kinds,
 * pre-trigger placement, the ring wrapping many times before the trigger,
 * decimation, readout order and pacing, sequence numbers that expose a
 * lost frame, and setups refused without changing anything. The signal is
 * a ramp of the tick number, so every read-back word says which tick it
 * came from. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "svc_capture.h"

#define NODE 2U

/* Tick k: fm_l = k * 2^-10 N (raw word k mod 2^15), theta = -k * 2^-7 deg,
 * fault latched from tick fault_at on. */
static void s_snap(tlm_snapshot_t *t, uint32_t k, uint32_t fault_at)
{
    memset(t, 0, sizeof *t);
    t->tick = k;
    t->fm_q22[0] = (int32_t)((k % 16384U) << 12);
    t->theta_q22 = -(int32_t)((k % 16384U) << 15);
    t->fault = k >= fault_at ? 3U : 0U;
    t->r_q16[0] = -1;
}

static svc_capture_t *s_cap(uint8_t s0, uint8_t s1, uint8_t trig, int16_t level,
                            uint8_t pre_pct, uint8_t div)
{
    svc_capture_t *c = calloc(1, sizeof *c);
    assert_non_null(c);
    svc_capture_init(c);
    sma_capture_cfg_msg_t m = {s0, s1, SMA_CAP_SIG_NONE, trig, level, pre_pct, div, 1U};
    assert_int_equal(svc_capture_config(c, &m), SMA_PROTO_ERR_OK);
    assert_int_equal(svc_capture_arm(c), SMA_PROTO_ERR_OK);
    return c;
}

/* Run ticks from k0 until DONE; returns the tick after the last. */
static uint32_t s_run(svc_capture_t *c, uint32_t k0, uint32_t fault_at, uint32_t max)
{
    tlm_snapshot_t t;
    uint32_t k = k0;
    while (c->state != SMA_CAP_STATE_DONE && k < k0 + max) {
        s_snap(&t, k, fault_at);
        svc_capture_tick(c, &t);
        ++k;
    }
    assert_int_equal(c->state, SMA_CAP_STATE_DONE);
    return k;
}

/* Read everything out: words[] in stream order; returns frames received,
 * optionally dropping frame `drop` (a lost frame on the bus). */
static uint32_t s_read(svc_capture_t *c, int16_t *words, int drop, int *gap_at)
{
    assert_int_equal(svc_capture_read(c), SMA_PROTO_ERR_OK);
    svc_frame_t f;
    uint32_t got = 0U;
    long expect = 0;
    *gap_at = -1;
    for (uint32_t i = 0; i < 200000U && c->state == SMA_CAP_STATE_READING; ++i) {
        if (svc_capture_poll(c, NODE, &f) == 0) {
            continue;
        }
        if (f.id == SMA_CAN_ID(SMA_FUNC_CAPTURE_INFO, NODE)) {
            continue;
        }
        assert_int_equal(f.id, SMA_CAN_ID(SMA_FUNC_CAPTURE_DATA, NODE));
        sma_capture_data_msg_t m;
        uint16_t d;
        assert_int_equal(sma_unpack_capture_data(&m, f.data, f.len, &d), SMA_PROTO_ERR_OK);
        if ((int)m.seq == drop) {
            continue;
        }
        if ((long)m.seq != expect && *gap_at < 0) {
            *gap_at = (int)expect; /* what a laptop sees: a sequence gap */
        }
        expect = (long)m.seq + 1;
        words[m.seq * 3U] = m.w0;
        words[m.seq * 3U + 1U] = m.w1;
        words[m.seq * 3U + 2U] = m.w2;
        ++got;
    }
    assert_int_equal(c->state, SMA_CAP_STATE_DONE);
    return got;
}

static void test_fault_trigger_pre_and_wrap(void **state)
{
    (void)state;
    /* Two signals: depth 16384 samples; 25 % before the trigger. The fault
     * comes at tick 100000: the ring has wrapped 6 times by then. */
    svc_capture_t *c = s_cap(SMA_CAP_SIG_FM_L, SMA_CAP_SIG_THETA, SMA_CAP_TRIG_FAULT, 0, 25U, 1U);
    assert_int_equal(c->depth, SVC_CAP_WORDS / 2U);
    assert_int_equal(c->pre, 4096U);
    const uint32_t end = s_run(c, 0U, 100000U, 200000U);
    assert_int_equal(end, 100000U + (16384U - 4096U));
    assert_int_equal(c->tick0, 100000U - 4096U);
    int16_t *w = calloc(SVC_CAP_WORDS + 3U, sizeof *w);
    assert_non_null(w);
    int gap = 0;
    const uint32_t frames = s_read(c, w, -1, &gap);
    assert_int_equal(frames, (SVC_CAP_WORDS + 2U) / 3U);
    assert_int_equal(gap, -1);
    for (uint32_t s = 0; s < c->depth; ++s) {
        const uint32_t k = c->tick0 + s;
        assert_int_equal(w[2U * s], (int16_t)(k % 16384U));         /* fm_l: 2^-10 N */
        assert_int_equal(w[2U * s + 1U], -(int16_t)(k % 16384U));   /* theta: 2^-7 deg */
    }
    /* Sample `pre` is the trigger tick. */
    assert_int_equal(w[2U * c->pre], (int16_t)(100000U % 16384U));
    /* Read again, losing frame 1234: the sequence gap shows where. */
    const uint32_t again = s_read(c, w, 1234, &gap);
    assert_int_equal(again, frames - 1U);
    assert_int_equal(gap, 1234);
    free(w);
    free(c);
}

static void test_level_triggers_and_decimation(void **state)
{
    (void)state;
    /* Rising through 5000 (= 4.88 N) on fm_l, every 4th tick, 10 % pre. */
    svc_capture_t *c = s_cap(SMA_CAP_SIG_FM_L, SMA_CAP_SIG_NONE, SMA_CAP_TRIG_RISING, 5000, 10U, 4U);
    assert_int_equal(c->nch, 1);
    (void)s_run(c, 0U, UINT32_MAX, 400000U);
    int16_t *w = calloc(SVC_CAP_WORDS + 3U, sizeof *w);
    assert_non_null(w);
    int gap = 0;
    (void)s_read(c, w, -1, &gap);
    const uint32_t pre = c->pre;
    /* The ramp passes 5000 first at tick 5000 (a multiple of 4: sampled);
     * the pre part must be full first (3276 samples = 13104 ticks), so
     * the trigger is the first crossing after that: tick 16384 + 5000. */
    assert_int_equal(w[pre], 5000);
    assert_true(w[pre - 1U] < 5000);
    for (uint32_t s = 1; s < c->depth; ++s) {
        const int16_t d = (int16_t)(w[s] - w[s - 1U]);
        assert_true(d == 4 || d == 4 - 16384); /* every 4th tick, ramp wraps at 2^14 */
    }
    assert_int_equal(c->tick0 + pre * 4U, 16384U + 5000U);
    free(c);
    /* Falling on theta (-k): crosses -300 downward at tick 300; no pre. */
    c = s_cap(SMA_CAP_SIG_THETA, SMA_CAP_SIG_NONE, SMA_CAP_TRIG_FALLING, -300, 0U, 1U);
    (void)s_run(c, 0U, UINT32_MAX, 100000U);
    assert_int_equal(c->tick0, 300U);
    free(c);
    free(w);
}

static void test_immediate_pacing_and_refusals(void **state)
{
    (void)state;
    svc_capture_t *c = calloc(1, sizeof *c);
    assert_non_null(c);
    svc_capture_init(c);
    assert_int_equal(svc_capture_read(c), SMA_PROTO_ERR_STATE); /* nothing captured */
    /* Malformed setups change nothing. */
    const sma_capture_cfg_msg_t before = c->cfg;
    sma_capture_cfg_msg_t m = {SMA_CAP_SIG_NONE, SMA_CAP_SIG_FM_L, SMA_CAP_SIG_NONE,
                               SMA_CAP_TRIG_IMMEDIATE, 0, 0, 1, 1};
    assert_int_equal(svc_capture_config(c, &m), SMA_PROTO_ERR_ENUM); /* hole in the list */
    m.sig1 = SMA_CAP_SIG_NONE;
    assert_int_equal(svc_capture_config(c, &m), SMA_PROTO_ERR_ENUM); /* no signal at all */
    m.sig0 = SMA_CAP_SIG_FM_R;
    m.div = 0; /* the decoder refuses it first; the module too */
    assert_int_equal(svc_capture_config(c, &m), SMA_PROTO_ERR_RANGE);
    assert_memory_equal(&before, &c->cfg, sizeof before);
    /* The default setup: 3 signals, immediate, pace 2. */
    assert_int_equal(svc_capture_arm(c), SMA_PROTO_ERR_OK);
    svc_frame_t f;
    assert_int_equal(svc_capture_poll(c, NODE, &f), 1); /* info: ARMED */
    sma_capture_info_msg_t info;
    uint16_t d;
    assert_int_equal(sma_unpack_capture_info(&info, f.data, f.len, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(info.state, SMA_CAP_STATE_ARMED);
    assert_int_equal(info.nch, 3);
    assert_int_equal(svc_capture_config(c, &m), SMA_PROTO_ERR_STATE); /* while armed */
    (void)s_run(c, 7U, UINT32_MAX, 20000U);
    assert_int_equal(c->tick0, 7U); /* immediate: the first tick after ARM */
    assert_int_equal(svc_capture_read(c), SMA_PROTO_ERR_OK);
    assert_int_equal(svc_capture_arm(c), SMA_PROTO_ERR_STATE); /* while reading */
    /* Paced: one data frame every 2 polls (after the info frame). */
    int data = 0;
    for (int i = 0; i < 21; ++i) {
        if (svc_capture_poll(c, NODE, &f) == 1 && f.id == SMA_CAN_ID(SMA_FUNC_CAPTURE_DATA, NODE)) {
            ++data;
        }
    }
    assert_int_equal(data, 10);
    free(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fault_trigger_pre_and_wrap),
        cmocka_unit_test(test_level_triggers_and_decimation),
        cmocka_unit_test(test_immediate_pacing_and_refusals),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
