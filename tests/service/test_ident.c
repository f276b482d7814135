/* Boards on a bus (docs/protocol.md "Boards on a bus"): command IDENTIFY,
 * node-addressed or broadcast, answered by the three identity frames
 * (identify, uid_lo, uid_hi) with the tree's VERSION, the build id and the
 * HAL's UID; a malformed IDENTIFY refused with its reason and counted; the
 * node id as the parameter can.node (a SET is validated and kept, the
 * board keeps answering at its boot node); host_sim's board answering a
 * broadcast IDENTIFY through the whole main-loop pass. */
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
#include "hal_id.h"
#include "hal_id_sim.h"
#include "sim.h"
#include "sma_proto.h"
#include "svc_cmd.h"
#include "svc_test_rig.h"
#include "svc_loop.h"

#define NODE 3U

static svc_frame_t s_cmd(uint32_t id, uint8_t c)
{
    svc_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    const sma_command_msg_t m = {c};
    f.len = sma_pack_command(&m, f.data);
    return f;
}

/* The tree's VERSION file, as CMake reads it into PROJECT_VERSION. */
static void s_tree_version(unsigned v[3])
{
    FILE *f = fopen(SMA_SOURCE_DIR "/VERSION", "r");
    assert_non_null(f);
    assert_int_equal(fscanf(f, "%u.%u.%u", &v[0], &v[1], &v[2]), 3);
    fclose(f);
}

/* The three frames of an answer, for node. */
static void s_check_answer(const svc_frame_t *out, uint8_t node, const svc_ident_t *id)
{
    uint16_t d = 0U;
    sma_identify_msg_t v;
    assert_int_equal(out[0].id, SMA_CAN_ID(SMA_FUNC_IDENTIFY, node));
    assert_int_equal(out[0].len, SMA_LEN_IDENTIFY);
    assert_int_equal(out[0].fd, 0); /* classic-CAN sized, any bus */
    assert_int_equal(sma_unpack_identify(&v, out[0].data, out[0].len, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(v.ver_major, id->ver[0]);
    assert_int_equal(v.ver_minor, id->ver[1]);
    assert_int_equal(v.ver_patch, id->ver[2]);
    assert_int_equal(v.proto, SMA_PROTO_VERSION);
    assert_int_equal(v.build_id, id->build_id);
    sma_uid_lo_msg_t lo;
    assert_int_equal(out[1].id, SMA_CAN_ID(SMA_FUNC_UID_LO, node));
    assert_int_equal(sma_unpack_uid_lo(&lo, out[1].data, out[1].len, &d), SMA_PROTO_ERR_OK);
    sma_uid_hi_msg_t hi;
    assert_int_equal(out[2].id, SMA_CAN_ID(SMA_FUNC_UID_HI, node));
    assert_int_equal(out[2].len, SMA_LEN_UID_HI);
    assert_int_equal(sma_unpack_uid_hi(&hi, out[2].data, out[2].len, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(lo.w0, id->uid[0]);
    assert_int_equal(lo.w1, id->uid[1]);
    assert_int_equal(hi.w2, id->uid[2]);
}

/* Addressed: taken on without an ACK (the identity frames are the
 * answer), counted as obeyed, answered by the application once. */
static void test_identify_addressed(void **state)
{
    (void)state;
    rig_t *r = rig_new(NODE);
    svc_cmd_t *b = &r->b;
    svc_frame_t in = s_cmd(SMA_CAN_ID(SMA_FUNC_COMMAND, NODE), SMA_COMMAND_IDENTIFY);
    svc_frame_t out[SVC_CMD_IDENT_FRAMES];
    assert_int_equal(svc_cmd_rx(b, &in, &out[0]), 0);
    assert_int_equal(b->rx_ok, 1U);
    assert_int_equal(b->rx_refused, 0U);
    assert_true((b->pending & SVC_CMD_PEND_IDENT) != 0U);
    const svc_ident_t id = {{1U, 2U, 3U}, 0xA303497AU, {0x00470031U, 0x3331510FU, 0x20353935U}};
    assert_int_equal(svc_cmd_answer_identify(b, &id, out), (int)SVC_CMD_IDENT_FRAMES);
    assert_int_equal(b->pending & SVC_CMD_PEND_IDENT, 0U);
    s_check_answer(out, NODE, &id);
    /* Little-endian on the wire (protocol.yaml): the build id's low byte
     * first at byte 4. */
    assert_int_equal(out[0].data[4], 0x7AU);
    assert_int_equal(out[0].data[7], 0xA3U);
    /* Another board's IDENTIFY is not ours. */
    in = s_cmd(SMA_CAN_ID(SMA_FUNC_COMMAND, NODE + 1U), SMA_COMMAND_IDENTIFY);
    assert_int_equal(svc_cmd_rx(b, &in, &out[0]), 0);
    assert_int_equal(b->pending & SVC_CMD_PEND_IDENT, 0U);
    assert_int_equal(b->rx_ignored, 1U);
    free(r);
}

/* Broadcast: every board takes it (the one broadcast a board answers). */
static void test_identify_broadcast(void **state)
{
    (void)state;
    rig_t *r = rig_new(NODE);
    svc_cmd_t *b = &r->b;
    svc_frame_t in;
    memset(&in, 0, sizeof in);
    in.id = SMA_BCAST_ID;
    const sma_bcast_msg_t m = {SMA_COMMAND_IDENTIFY};
    in.len = sma_pack_bcast(&m, in.data);
    svc_frame_t out;
    assert_int_equal(svc_cmd_rx(b, &in, &out), 0);
    assert_int_equal(b->rx_ok, 1U);
    assert_true((b->pending & SVC_CMD_PEND_IDENT) != 0U);
    free(r);
}

/* A malformed IDENTIFY (two bytes where command has one) is refused with
 * DLC and the length received, counted, and asks for nothing. */
static void test_identify_malformed_refused(void **state)
{
    (void)state;
    rig_t *r = rig_new(NODE);
    svc_cmd_t *b = &r->b;
    svc_frame_t in = s_cmd(SMA_CAN_ID(SMA_FUNC_COMMAND, NODE), SMA_COMMAND_IDENTIFY);
    in.len = 2U;
    svc_frame_t out;
    assert_int_equal(svc_cmd_rx(b, &in, &out), 1);
    sma_ack_msg_t a;
    uint16_t d = 0U;
    assert_int_equal(out.id, SMA_CAN_ID(SMA_FUNC_ACK, NODE));
    assert_int_equal(sma_unpack_ack(&a, out.data, out.len, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(a.req_func, SMA_FUNC_COMMAND);
    assert_int_equal(a.err, SMA_PROTO_ERR_DLC);
    assert_int_equal(a.detail, 2U);
    assert_int_equal(b->rx_refused, 1U);
    assert_int_equal(b->pending & SVC_CMD_PEND_IDENT, 0U);
    /* A broadcast of a command no board may take from the broadcast id
     * (ARM) is still refused: IDENTIFY widened the list by one. */
    memset(&in, 0, sizeof in);
    in.id = SMA_BCAST_ID;
    const sma_bcast_msg_t m = {SMA_COMMAND_ARM};
    in.len = sma_pack_bcast(&m, in.data);
    assert_int_equal(svc_cmd_rx(b, &in, &out), 1);
    assert_int_equal(b->rx_refused, 2U);
    free(r);
}

/* can.node: a whole number 0..31 (SMA_NODE_MAX: the id's 5 node bits),
 * default 1; a SET over CAN is validated, becomes the live value (SAVE
 * stores it) and the board still answers at the node it booted with. */
static void test_node_key(void **state)
{
    (void)state;
    const int k = prm_find(ctl_param_defs, CTL_P_COUNT, "can.node");
    assert_int_equal(k, (int)CTL_P_CAN_NODE);
    assert_true(ctl_param_defs[k].def == 1.0f);
    assert_true(ctl_param_defs[k].min == 0.0f);
    assert_true(ctl_param_defs[k].max == (float)SMA_NODE_MAX);
    assert_int_equal(ctl_param_defs[k].integer, 1);
    ctl_params_t p;
    ctl_params_defaults(&p);
    assert_int_equal(ctl_params_set(&p, "can.node", 32.0f), PRM_E_RANGE);
    assert_int_equal(ctl_params_set(&p, "can.node", 2.5f), PRM_E_NOT_INTEGER);
    assert_int_equal(ctl_params_set(&p, "can.node", -1.0f), PRM_E_RANGE);

    rig_t *r = rig_new(NODE);
    svc_cmd_t *b = &r->b;
    sma_param_req_msg_t q = {(uint8_t)CTL_P_CAN_NODE, SMA_PARAM_OP_SET,
                             svc_key_hash16("can.node"), 7.0f};
    svc_frame_t in;
    memset(&in, 0, sizeof in);
    in.id = SMA_CAN_ID(SMA_FUNC_PARAM_REQ, NODE);
    in.len = sma_pack_param_req(&q, in.data);
    svc_frame_t out;
    assert_int_equal(svc_cmd_rx(b, &in, &out), 1);
    sma_param_rsp_msg_t rsp;
    uint16_t d = 0U;
    assert_int_equal(out.id, SMA_CAN_ID(SMA_FUNC_PARAM_RSP, NODE)); /* still node 3 */
    assert_int_equal(sma_unpack_param_rsp(&rsp, out.data, out.len, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(rsp.err, PRM_OK);
    assert_true(rsp.value == 7.0f);
    assert_true(b->live.v[CTL_P_CAN_NODE] == 7.0f);
    assert_int_equal(b->node, NODE);
    /* 32 does not fit the id: refused RANGE, the live value stays 7. */
    q.value = 32.0f;
    in.len = sma_pack_param_req(&q, in.data);
    assert_int_equal(svc_cmd_rx(b, &in, &out), 1);
    assert_int_equal(sma_unpack_param_rsp(&rsp, out.data, out.len, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(rsp.err, PRM_E_RANGE);
    assert_true(b->live.v[CTL_P_CAN_NODE] == 7.0f);
    free(r);
}

/* The answer to a SAVE echoes the request's key and key-hash byte, as
 * every param_rsp does (svc_param_handle): smactl config save matches its
 * answer by both, so a SAVE with any other echo goes unanswered for it. */
static void test_save_answer_echoes_hash(void **state)
{
    (void)state;
    rig_t *r = rig_new(NODE);
    svc_cmd_t *b = &r->b;
    const uint16_t h = svc_key_hash16(ctl_param_defs[0].key);
    sma_param_req_msg_t q = {0U, SMA_PARAM_OP_SAVE, h, 0.0f};
    svc_frame_t in;
    memset(&in, 0, sizeof in);
    in.id = SMA_CAN_ID(SMA_FUNC_PARAM_REQ, NODE);
    in.len = sma_pack_param_req(&q, in.data);
    svc_frame_t out;
    assert_int_equal(svc_cmd_rx(b, &in, &out), 0);
    assert_true((b->pending & SVC_CMD_PEND_SAVE) != 0U);
    memset(&out, 0xA5, sizeof out);
    svc_cmd_answer_save(b, (uint8_t)PRM_OK, &out);
    sma_param_rsp_msg_t rsp;
    uint16_t d = 0U;
    assert_int_equal(sma_unpack_param_rsp(&rsp, out.data, out.len, &d), SMA_PROTO_ERR_OK);
    assert_int_equal(rsp.key, 0U);
    assert_int_equal(rsp.op, SMA_PARAM_OP_SAVE);
    assert_int_equal(rsp.key_hash8, h & 0xFFU);
    assert_int_equal(rsp.pad, 0U);
    free(r);
}

/* The identity frames host_sim's board sent, per function. */
typedef struct {
    long sent_at;        /* pass the IDENTIFY was delivered after, -1 none yet */
    long answered_at;    /* pass its answer came out of */
    svc_frame_t got[SVC_CMD_IDENT_FRAMES];
    int n;
    long pass;
} s_bus_t;

static void s_after_pass(void *ctx, const sim_tick_t *tk)
{
    (void)tk;
    s_bus_t *l = ctx;
    hal_can_frame_t h;
    while (hal_can_sim_take(&h) == 1) {
        const uint32_t func = h.id >> SMA_NODE_BITS;
        if ((func == SMA_FUNC_IDENTIFY || func == SMA_FUNC_UID_LO || func == SMA_FUNC_UID_HI) &&
            l->n < (int)SVC_CMD_IDENT_FRAMES) {
            svc_frame_from_hal(&h, &l->got[l->n++]);
            l->answered_at = l->pass;
        }
    }
    if (l->pass == 1000) { /* 0.2 s in: a broadcast IDENTIFY from the laptop */
        svc_frame_t f;
        memset(&f, 0, sizeof f);
        f.id = SMA_BCAST_ID;
        const sma_bcast_msg_t m = {SMA_COMMAND_IDENTIFY};
        f.len = sma_pack_bcast(&m, f.data);
        svc_frame_to_hal(&f, 1U, &h);
        assert_int_equal(hal_can_sim_deliver(&h), 0);
        l->sent_at = l->pass;
    }
    l->pass++;
}

/* host_sim's board at node 5 with the UID of serial 77 answers a broadcast
 * IDENTIFY in the next pass: the tree's VERSION, protocol version, the
 * executable's build id (this test links with --build-id), the UID. */
static void test_host_sim_answers(void **state)
{
    (void)state;
    static sim_setup_t su;
    char err[256];
    assert_int_equal(sim_setup_init(&su, "fig5.4", err, sizeof err), 0);
    su.bus = 1U;
    su.node = 5U;
    su.canfd = 1U;
    su.duration = 0.4;
    uint32_t uid[3];
    hal_id_sim_uid_of(77U, uid);
    hal_id_sim_set_uid(uid);
    static s_bus_t l;
    memset(&l, 0, sizeof l);
    l.sent_at = -1;
    l.answered_at = -1;
    su.after_pass = s_after_pass;
    su.after_ctx = &l;
    assert_true(sim_run(&su, NULL, NULL, err, sizeof err) > 0);
    assert_int_equal(l.n, (int)SVC_CMD_IDENT_FRAMES);
    assert_int_equal(l.answered_at, l.sent_at + 1);
    unsigned v[3];
    s_tree_version(v);
    svc_ident_t want = {{(uint8_t)v[0], (uint8_t)v[1], (uint8_t)v[2]}, hal_build_id(),
                        {uid[0], uid[1], uid[2]}};
    assert_true(want.build_id != 0U);
    s_check_answer(l.got, 5U, &want);
    /* Serials 1, 2, 3 give three different UIDs, word 2 the "SMAS" mark. */
    uint32_t a[3], b[3], c[3];
    hal_id_sim_uid_of(1U, a);
    hal_id_sim_uid_of(2U, b);
    hal_id_sim_uid_of(3U, c);
    assert_true(memcmp(a, b, sizeof a) != 0 && memcmp(b, c, sizeof b) != 0 &&
                memcmp(a, c, sizeof a) != 0);
    assert_int_equal(a[2], 0x53414D53U);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identify_addressed),
        cmocka_unit_test(test_identify_broadcast),
        cmocka_unit_test(test_identify_malformed_refused),
        cmocka_unit_test(test_node_key),
        cmocka_unit_test(test_save_answer_echoes_hash),
        cmocka_unit_test(test_host_sim_answers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
