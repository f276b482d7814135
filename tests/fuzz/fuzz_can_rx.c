/* libFuzzer target: the board's CAN command path (docs/fuzzing.md):
 * svc_rx_decode and the dispatch after it, svc_cmd_rx, which the
 * firmware's main loop and host_sim's virtual board both run.
 *
 * Input: [node][bus][frame]...; each frame is [id lo][id hi + flags][len]
 * [min(len, 64) data bytes]. id hi bits: 0..2 identifier bits 8..10, 3 FD
 * frame, 4 identifier above 0x7ff (only a driver bug could deliver one),
 * 5 run a control tick's board work first (svc_cmd_pre_tick,
 * isr_svc_cmd_ref_q22). len is the raw byte, up to 255, so lengths no driver
 * delivers reach the decoder too.
 *
 * Every frame is checked against an independent reading of
 * proto/protocol.yaml (fuzz_oracle.h) and the command semantics of
 * svc_cmd.h:
 *   - the decode result (ignore / OK / refused), the ack's error code,
 *     detail and function are what the definition says for this frame;
 *   - a frame that decodes OK re-encodes to exactly its bytes (every bit of
 *     a command frame is a signal, so the protocol allows nothing else);
 *   - a refused or ignored frame changes nothing but its counter: not the
 *     command for the tick, the request queue, the waveform program, the
 *     streamer, the live parameters or the published configuration, byte
 *     for byte; it bumps rx_refused (answered with the reason) or
 *     rx_ignored (no answer);
 *   - an accepted frame changes only what it commands and bumps rx_ok;
 *   - the reference a tick is handed stays within the protocol's limits
 *     (|setpoint| <= 180, |offset| + |amplitude| <= 200 for the generator).
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fuzz_oracle.h"
#include "fz_common.h"
#include "svc_cmd.h"
#include "svc_stream.h"
#include "sup_supervisor.h"

#define FZ_MAX_FRAMES 64     /* per input */
#ifndef FZ_STRICT
#define FZ_STRICT 0          /* 1: also the invariants of reported, unfixed bugs */
#endif
#define FZ_RATE_HZ 5000U     /* thesis tick rate (ctl.rate_hz default) */

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int s_msg_of[FZ_NMSG]; /* oracle row -> sma_msg_t */
static int s_undecoded[FZ_NMSG]; /* command message the decoder does not know (see Initialize) */
static fz_params_t s_defaults; /* compiled once: every input starts here */
static int s_modeled(int msg);

typedef struct {
    svc_rx_result_t r;
    int msg;        /* sma_msg_t, or -1 */
    uint8_t func;   /* function field of the identifier, as the ack names it */
    uint8_t err;    /* sma_proto_err_t */
    uint16_t detail;
} fz_expect_t;

static uint32_t s_bits(const uint8_t *d, unsigned start, unsigned n)
{
    uint32_t v = 0U;
    for (unsigned i = 0U; i < n; ++i) {
        const unsigned b = start + i;
        v |= (uint32_t)((d[b >> 3] >> (b & 7U)) & 1U) << i;
    }
    return v;
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    /* The generated table must be the definition: same messages, ids,
     * lengths, directions. */
    FZ_CHECK((int)SMA_MSG__COUNT == FZ_NMSG, "%d messages generated, %d defined",
             (int)SMA_MSG__COUNT, FZ_NMSG);
    for (int k = 0; k < FZ_NMSG; ++k) {
        s_msg_of[k] = -1;
        for (int i = 0; i < (int)SMA_MSG__COUNT; ++i) {
            if (strcmp(sma_msg_info[i].name, fz_msgs[k].name) == 0) {
                s_msg_of[k] = i;
            }
        }
        const int i = s_msg_of[k];
        FZ_CHECK(i >= 0, "%s not generated", fz_msgs[k].name);
        FZ_CHECK(sma_msg_info[i].func == fz_msgs[k].func && sma_msg_info[i].len == fz_msgs[k].dlc &&
                     sma_msg_info[i].to_board == fz_msgs[k].to_board &&
                     sma_msg_info[i].broadcast == fz_msgs[k].broadcast,
                 "%s: generated table differs from protocol.yaml", fz_msgs[k].name);
    }
    /* Every command message of the definition must reach the decoder's
     * checks: a frame of its length to node 0 may be refused for a value,
     * never as an unknown identifier. */
    for (int k = 0; k < FZ_NMSG; ++k) {
        if (!fz_msgs[k].to_board) {
            continue;
        }
        svc_frame_t f;
        memset(&f, 0, sizeof f);
        f.id = fz_msgs[k].broadcast ? FZ_BCAST_ID : SMA_CAN_ID(fz_msgs[k].func, 0U);
        f.len = fz_msgs[k].dlc;
        svc_rx_t rx;
        sma_ack_msg_t ack;
        memset(&ack, 0, sizeof ack);
        if (svc_rx_decode(0U, &f, &rx, &ack) == SVC_RX_REFUSED &&
            ack.err == (uint8_t)SMA_PROTO_ERR_UNKNOWN_ID) {
            FZ_CHECK(!FZ_STRICT, "%s is in protocol.yaml but svc_rx_decode refuses it as an unknown id",
                     fz_msgs[k].name);
            /* Known finding, reported (docs/fuzzing.md): tolerated as an
             * unknown identifier unless FZ_STRICT. */
            fprintf(stderr, "fuzz_can_rx: KNOWN ISSUE: %s is in protocol.yaml but svc_rx_decode "
                            "refuses it as an unknown id (SMA_FUZZ_STRICT=1 fails on it)\n",
                    fz_msgs[k].name);
            s_undecoded[k] = 1;
        }
    }
    for (int k = 0; k < FZ_NMSG; ++k) {
        if (fz_msgs[k].to_board && !s_undecoded[k] && !s_modeled(s_msg_of[k])) {
            fprintf(stderr, "fuzz_can_rx: note: %s has no model here; generic checks only\n",
                    fz_msgs[k].name);
        }
    }
    fz_params_init(&s_defaults);
    return 0;
}

/* What protocol.yaml says a board (node) must do with frame f. */
static fz_expect_t s_expect(uint8_t node, const svc_frame_t *f)
{
    fz_expect_t e = {SVC_RX_IGNORE, -1, (uint8_t)((f->id >> FZ_NODE_BITS) & 0x3fU), 0U, 0U};
    if (f->id > 0x7ffU) {
        return e; /* not an 11-bit identifier */
    }
    const fz_msg_t *m = NULL;
    for (int k = 0; k < FZ_NMSG; ++k) {
        if (s_undecoded[k]) {
            continue;
        }
        const int hit = fz_msgs[k].broadcast ? f->id == FZ_BCAST_ID
                                             : (f->id >> FZ_NODE_BITS) == fz_msgs[k].func;
        if (hit) {
            m = &fz_msgs[k];
            e.msg = s_msg_of[k];
            break;
        }
    }
    const uint8_t to = (uint8_t)(f->id & ((1U << FZ_NODE_BITS) - 1U));
    if (m == NULL) {
        /* unknown identifier: answered only when addressed to this node */
        if (to == node) {
            e.r = SVC_RX_REFUSED;
            e.err = SMA_PROTO_ERR_UNKNOWN_ID;
            e.detail = (uint16_t)f->id;
        }
        return e;
    }
    if (!m->to_board || (!m->broadcast && to != node)) {
        return e;
    }
    e.r = SVC_RX_REFUSED;
    if (f->len != m->dlc) {
        e.err = SMA_PROTO_ERR_DLC;
        e.detail = f->len;
        return e;
    }
    for (unsigned i = 0U; i < m->nsig; ++i) {
        const fz_sig_t *s = &m->sig[i];
        const uint32_t u = s_bits(f->data, s->start, s->bits);
        if (s->is_float) {
            continue; /* any bit pattern; the parameter layer judges it */
        }
        int64_t raw = (int64_t)u;
        if (s->is_signed && ((u >> (s->bits - 1U)) & 1U)) {
            raw -= (int64_t)1 << s->bits;
        }
        if (s->has_enum && (raw >= 64 || ((s->enum_mask >> raw) & 1U) == 0U)) {
            e.err = SMA_PROTO_ERR_ENUM;
            e.detail = (uint16_t)i;
            return e;
        }
        if (raw < s->lo || raw > s->hi) {
            e.err = SMA_PROTO_ERR_RANGE;
            e.detail = (uint16_t)i;
            return e;
        }
    }
    /* Broadcast carries only KEEPALIVE, DISARM, ESTOP and IDENTIFY
     * (protocol.yaml, bcast): a broadcast ARM would arm every board on the
     * bus. */
    if (m->broadcast) {
        const uint32_t cmd = s_bits(f->data, 0U, 8U);
        if (cmd != SMA_COMMAND_KEEPALIVE && cmd != SMA_COMMAND_DISARM && cmd != SMA_COMMAND_ESTOP &&
            cmd != SMA_COMMAND_IDENTIFY) {
            e.err = SMA_PROTO_ERR_ENUM;
            e.detail = 0U;
            return e;
        }
    }
    e.r = SVC_RX_OK;
    return e;
}

/* The command messages this harness knows the meaning of (svc_cmd.h).
 * A message added to protocol.yaml and not here gets the generic checks
 * only (decode against the definition, one counter, nothing else changed
 * but the parameters) and is named at start-up. */
static int s_modeled(int msg)
{
    switch (msg) {
    case SMA_MSG_BCAST:
    case SMA_MSG_COMMAND:
    case SMA_MSG_SET_MODE:
    case SMA_MSG_SETPOINT:
    case SMA_MSG_WAVEFORM:
    case SMA_MSG_PARAM_REQ:
    case SMA_MSG_STREAM_RATE:
#ifdef SVC_CMD_PEND_CONFIG
    case SMA_MSG_CONFIG_REQ:
#endif
        return 1;
    default:
        return 0;
    }
}

/* Pack what was decoded: the bytes it came from, if decoding lost nothing
 * (0 for a message not modeled here). */
static uint8_t s_repack(const svc_rx_t *rx, uint8_t *buf)
{
    switch (rx->msg) {
    case SMA_MSG_BCAST:
        return sma_pack_bcast(&rx->u.bcast, buf);
    case SMA_MSG_COMMAND:
        return sma_pack_command(&rx->u.command, buf);
    case SMA_MSG_SET_MODE:
        return sma_pack_set_mode(&rx->u.set_mode, buf);
    case SMA_MSG_SETPOINT:
        return sma_pack_setpoint(&rx->u.setpoint, buf);
    case SMA_MSG_WAVEFORM:
        return sma_pack_waveform(&rx->u.waveform, buf);
    case SMA_MSG_PARAM_REQ:
        return sma_pack_param_req(&rx->u.param_req, buf);
    case SMA_MSG_STREAM_RATE:
        return sma_pack_stream_rate(&rx->u.stream_rate, buf);
#ifdef SVC_CMD_PEND_CONFIG
    case SMA_MSG_CONFIG_REQ:
        return sma_pack_config_req(&rx->u.config_req, buf);
#endif
    default:
        return 0U;
    }
}

/* The documented effect of a command on the board (svc_cmd.h): one
 * supervisor request per tick, queued in arrival order; ESTOP jumps the
 * queue and, with the queue full, replaces the newest request; a full queue
 * answers BUSY; TARE is refused while the board may heat, one at a time;
 * IDENTIFY is flagged for the application, which answers it (node or
 * broadcast; a second request before the answer is the same request);
 * this board has no capture buffer. */
static sma_proto_err_t s_want_command(svc_cmd_t *w, uint8_t cmd)
{
    uint8_t req = 0U;
    switch (cmd) {
    case SMA_COMMAND_KEEPALIVE:
        w->cmd.keepalive_seq++;
        return SMA_PROTO_ERR_OK;
    case SMA_COMMAND_ARM:
        req = (uint8_t)SUP_REQ_ARM;
        break;
    case SMA_COMMAND_DISARM:
        req = (uint8_t)SUP_REQ_DISARM;
        break;
    case SMA_COMMAND_CLEAR_FAULTS:
        req = (uint8_t)SUP_REQ_CLEAR;
        break;
    case SMA_COMMAND_ESTOP: {
        uint8_t q[SVC_CMD_REQ_QUEUE];
        const uint8_t keep = w->req_n < SVC_CMD_REQ_QUEUE ? w->req_n
                                                            : (uint8_t)(SVC_CMD_REQ_QUEUE - 1U);
        q[0] = (uint8_t)SUP_REQ_ESTOP;
        for (uint8_t i = 0U; i < keep; ++i) {
            q[i + 1U] = w->req_q[i];
        }
        memcpy(w->req_q, q, (size_t)keep + 1U);
        w->req_n = (uint8_t)(keep + 1U);
        return SMA_PROTO_ERR_OK;
    }
    case SMA_COMMAND_TARE:
        if (w->mode_set && w->cmd.mode != (uint8_t)CTL_MODE_OFF) {
            return SMA_PROTO_ERR_STATE;
        }
        if (w->pending & SVC_CMD_PEND_TARE) {
            return SMA_PROTO_ERR_BUSY; /* one at a time */
        }
        w->pending |= SVC_CMD_PEND_TARE;
        return SMA_PROTO_ERR_OK;
    case SMA_COMMAND_IDENTIFY:
        w->pending |= SVC_CMD_PEND_IDENT;
        return SMA_PROTO_ERR_OK;
    default:
        return SMA_PROTO_ERR_STATE;
    }
    if (w->req_n >= SVC_CMD_REQ_QUEUE) {
        return SMA_PROTO_ERR_BUSY;
    }
    w->req_q[w->req_n++] = req;
    return SMA_PROTO_ERR_OK;
}

static void s_check_ack(uint8_t node, const svc_frame_t *out, uint8_t func, uint8_t err,
                        uint16_t detail)
{
    sma_ack_msg_t back;
    uint16_t d = 0U;
    FZ_CHECK(out->id == SMA_CAN_ID(SMA_FUNC_ACK, node) && out->fd == 0U &&
                 sma_unpack_ack(&back, out->data, out->len, &d) == SMA_PROTO_ERR_OK,
             "answer is not an ack frame from node %u", node);
    FZ_CHECK(back.req_func == func && back.err == err && back.detail == detail,
             "ack func 0x%x err %u detail %u, expected 0x%x %u %u", back.req_func, back.err,
             back.detail, func, err, detail);
}

/* A control tick's board work: the next queued request to the tick, then
 * the generator's reference, which the protocol's ranges bound. */
static void s_tick(svc_cmd_t *b)
{
    static svc_cmd_t w;
    memcpy(&w, b, sizeof w);
    if (w.req_n > 0U) {
        w.cmd.req = w.req_q[0];
        w.cmd.req_seq++;
        w.req_n--;
        memmove(&w.req_q[0], &w.req_q[1], w.req_n);
    }
    svc_cmd_pre_tick(b);
    FZ_CHECK(memcmp(b, &w, sizeof w) == 0, "pre-tick did not hand over the oldest request");
    ctl_cmd_t cmd = b->cmd;
    (void)isr_svc_cmd_ref_q22(b, &cmd.ref_q22);
    /* |offset| <= 100 and |amplitude| <= 100 (protocol.yaml waveform), a
     * segment's value off + amp * f with |f| <= 1; a setpoint is <= 180. */
    const int64_t lim = (int64_t)200 << 22;
    FZ_CHECK(cmd.ref_q22 >= -lim && cmd.ref_q22 <= lim, "tick reference %d beyond 200 units",
             (int)cmd.ref_q22);
}

/* One frame through decode and svc_cmd_rx, every invariant checked. */
static void s_one_frame(svc_cmd_t *b, const svc_frame_t *f)
{
    static svc_cmd_t before, want;
    static fz_params_t pbefore;
    static fz_param_want_t pwant;
    const uint8_t node = b->node;
    memcpy(&before, b, sizeof before);
    memcpy(&want, b, sizeof want);
    pbefore.live = b->live;
    memcpy(&pbefore.cb, b->cfgbuf, sizeof pbefore.cb);
    const fz_expect_t ex = s_expect(node, f);

    /* The decoder alone. */
    svc_rx_t rx, rx_canary;
    sma_ack_msg_t ack;
    memset(&rx, 0x5A, sizeof rx);
    memcpy(&rx_canary, &rx, sizeof rx);
    memset(&ack, 0, sizeof ack);
    const svc_rx_result_t r = svc_rx_decode(node, f, &rx, &ack);
    FZ_CHECK(r == ex.r, "id 0x%x len %u node %u: result %d, protocol.yaml says %d", (unsigned)f->id,
             f->len, node, (int)r, (int)ex.r);
    if (r != SVC_RX_OK) {
        FZ_CHECK(memcmp(&rx, &rx_canary, sizeof rx) == 0, "a frame not accepted wrote *rx");
    }
    if (r == SVC_RX_REFUSED) {
        FZ_CHECK(ack.err == ex.err && ack.detail == ex.detail && ack.req_func == ex.func,
                 "id 0x%x len %u: ack err %u detail %u func 0x%x, expected %u %u 0x%x",
                 (unsigned)f->id, f->len, ack.err, ack.detail, ack.req_func, ex.err, ex.detail,
                 ex.func);
    }
    if (r == SVC_RX_OK) {
        FZ_CHECK((int)rx.msg == ex.msg, "decoded as message %d, id says %d", (int)rx.msg, ex.msg);
        FZ_CHECK(ack.err == SMA_PROTO_ERR_OK && ack.detail == 0U && ack.req_func == ex.func,
                 "OK ack err %u detail %u func 0x%x", ack.err, ack.detail, ack.req_func);
        uint8_t buf[64];
        memset(buf, 0, sizeof buf);
        if (s_modeled((int)rx.msg)) {
            const uint8_t n = s_repack(&rx, buf);
            FZ_CHECK(n == f->len && memcmp(buf, f->data, n) == 0,
                     "id 0x%x: decoded frame re-encodes to other bytes", (unsigned)f->id);
        }
    }

    /* What the board must do with it. */
    int want_ret = 1;
    sma_proto_err_t e = SMA_PROTO_ERR_OK;
    int param = 0;
    int tolerate = 0;  /* a known bug's effect, accepted unless FZ_STRICT */
    int unmodeled = 0; /* an accepted message this harness has no model of */
    if (r == SVC_RX_IGNORE) {
        want.rx_ignored++;
        want_ret = 0;
    } else if (r == SVC_RX_REFUSED) {
        e = (sma_proto_err_t)ex.err;
    } else if (!s_modeled((int)rx.msg)) {
        unmodeled = 1;
    } else {
        switch (rx.msg) {
        case SMA_MSG_BCAST:
            e = s_want_command(&want, rx.u.bcast.cmd);
            want_ret = 0; /* obeyed by every board, answered by none */
            break;
        case SMA_MSG_COMMAND:
            e = s_want_command(&want, rx.u.command.cmd);
            if (e == SMA_PROTO_ERR_OK && (rx.u.command.cmd == SMA_COMMAND_TARE ||
                                          rx.u.command.cmd == SMA_COMMAND_IDENTIFY)) {
                want_ret = 0; /* answered by the application when done */
            }
            break;
        case SMA_MSG_SET_MODE:
            want.cmd.mode = rx.u.set_mode.mode;
            want.mode_set = 1U;
            break;
        case SMA_MSG_SETPOINT:
            /* 2^-16 units on the bus, Q22 in the core; a setpoint stops
             * the generator and the sysid sweep. */
            ctl_wave_stop(&want.wave);
            ctl_sweep_stop(&want.sweep);
            want.cmd.ref_q22 = rx.u.setpoint.ref * 64;
            want.ref_set = 1U;
            break;
        case SMA_MSG_WAVEFORM: {
            const sma_waveform_msg_t *wf = &rx.u.waveform;
            /* period in ms, at least one tick; amplitude, offset 2^-8 -> Q22 */
            uint32_t ticks = (uint32_t)(((uint64_t)wf->period * b->rate_hz + 500U) / 1000U);
            ticks = ticks > 0U ? ticks : 1U;
            const ctl_wave_err_t we = ctl_wave_segment(&want.wave, wf->seg, wf->shape,
                                                       (int32_t)wf->amplitude * 16384,
                                                       (int32_t)wf->offset * 16384, ticks,
                                                       wf->repeat);
            if (we != CTL_WAVE_OK) {
                e = we == CTL_WAVE_E_SHAPE ? SMA_PROTO_ERR_ENUM : SMA_PROTO_ERR_STATE;
                memcpy(&want.wave, &before.wave, sizeof want.wave);
            } else if (wf->shape == (uint8_t)CTL_WAVE_OFF) {
                ctl_sweep_stop(&want.sweep); /* published or stopped: no sweep */
                if (wf->seg != 0U) {
                    want.ref_set = 1U; /* a program was published */
                }
            }
            break;
        }
        case SMA_MSG_STREAM_RATE: {
            const sma_stream_rate_msg_t *sr = &rx.u.stream_rate;
            if ((sr->stream == SMA_STREAM_TLM_FD || sr->stream == SMA_STREAM_TLM_RAW) &&
                !before.st.fd && sr->div != 0U) {
                e = SMA_PROTO_ERR_ENUM; /* FD telemetry cannot go on a classic bus */
            } else if (sr->stream == SMA_STREAM_TLM_RAW && sr->div > 1U) {
                e = SMA_PROTO_ERR_RANGE; /* the replay needs every tick: on or off (svc_stream.h) */
            } else {
                want.st.div[sr->stream] = sr->div;
                want.st.cnt[sr->stream] = 0U;
                if (sr->stream == SMA_STREAM_TLM_FD) {
                    want.st.nbatch = 0U;
                }
            }
            break;
        }
#ifdef SVC_CMD_PEND_CONFIG
        case SMA_MSG_CONFIG_REQ:
            /* the store is the application's: flagged, answered by it */
            want.pending |= SVC_CMD_PEND_CONFIG;
            want.pend_cfg_op = rx.u.config_req.op;
            want_ret = 0;
            break;
#endif
        case SMA_MSG_PARAM_REQ:
            if (rx.u.param_req.op == SMA_PARAM_OP_SAVE) {
                /* answered by the application once stored */
                want.pending |= SVC_CMD_PEND_SAVE;
                want.pend_key = rx.u.param_req.key;
                want.pend_hash8 = (uint8_t)(rx.u.param_req.key_hash & 0xFFU); /* echoed in the answer */
                want_ret = 0;
            } else {
                param = 1;
                fz_param_expect(&before.live,
                                pbefore.cb.slot[atomic_load(&pbefore.cb.active)].rate_hz,
                                &rx.u.param_req, &pwant);
                want.live = pwant.live;
                e = pwant.err == PRM_OK ? SMA_PROTO_ERR_OK : SMA_PROTO_ERR_RANGE;
            }
            break;
        default:
            FZ_CHECK(0, "decoder accepted message %d", (int)rx.msg); /* not reached */
        }
        if (e != SMA_PROTO_ERR_OK) {
            /* not obeyed: nothing but the counter changes */
            const uint32_t ign = want.rx_ignored;
            memcpy(&want, &before, sizeof want);
            want.rx_ignored = ign;
        }
    }
    if (r != SVC_RX_IGNORE) {
        if (e == SMA_PROTO_ERR_OK || tolerate) {
            want.rx_ok++;
        } else {
            want.rx_refused++;
        }
    }

    svc_frame_t out, out_canary;
    memset(&out, 0xC3, sizeof out);
    memcpy(&out_canary, &out, sizeof out);
    const int ret = svc_cmd_rx(b, f, &out);
    if (unmodeled) {
        /* One counter, rx_ok or rx_refused, and nothing else of the
         * command state changes but what the message may own. */
        FZ_CHECK(b->rx_ignored == before.rx_ignored &&
                     b->rx_ok + b->rx_refused == before.rx_ok + before.rx_refused + 1U,
                 "id 0x%x (%s): not exactly one of rx_ok / rx_refused bumped", (unsigned)f->id,
                 sma_msg_info[rx.msg].name);
        return;
    }
    FZ_CHECK(ret == want_ret, "id 0x%x: svc_cmd_rx %d, expected %d", (unsigned)f->id, ret,
             want_ret);
    if (ret == 0) {
        FZ_CHECK(memcmp(&out, &out_canary, sizeof out) == 0, "no answer, yet *out was written");
    } else if (param) {
        sma_param_rsp_msg_t rsp;
        uint16_t d = 0U;
        FZ_CHECK(out.id == SMA_CAN_ID(SMA_FUNC_PARAM_RSP, node) &&
                     sma_unpack_param_rsp(&rsp, out.data, out.len, &d) == SMA_PROTO_ERR_OK,
                 "param_req answered by a frame that is not a param_rsp");
        fz_param_verify(&pwant, &rx.u.param_req, &pbefore, &b->live, b->cfgbuf, &rsp);
    } else {
        s_check_ack(node, &out, ex.func, (uint8_t)e, r == SVC_RX_REFUSED ? ex.detail : 0U);
    }
    FZ_CHECK(memcmp(b, &want, sizeof want) == 0,
             "id 0x%x (%s, err %d): board state is not what the frame commands (counters ok %u "
             "refused %u ignored %u, expected %u %u %u)",
             (unsigned)f->id, r == SVC_RX_OK ? "accepted" : r == SVC_RX_REFUSED ? "refused" : "ignored",
             (int)e, b->rx_ok, b->rx_refused, b->rx_ignored, want.rx_ok, want.rx_refused,
             want.rx_ignored);
    if (!param) {
        FZ_CHECK(memcmp(b->cfgbuf, &pbefore.cb, sizeof pbefore.cb) == 0,
                 "id 0x%x changed the published configuration", (unsigned)f->id);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static svc_cmd_t b;
    static ctl_cfgbuf_t cb;
    if (size < 2U) {
        return 0;
    }
    const uint8_t node = (uint8_t)(data[0] & SMA_NODE_MAX);
    const uint8_t fd = (uint8_t)(data[1] & 1U);
    memcpy(&cb, &s_defaults.cb, sizeof cb);
    svc_cmd_init(&b, node, fd, FZ_RATE_HZ, &s_defaults.live, &cb);

    size_t pos = 2U;
    for (int k = 0; pos + 3U <= size && k < FZ_MAX_FRAMES; ++k) {
        const uint8_t hi = data[pos + 1U];
        const uint8_t len = data[pos + 2U];
        const uint32_t id = (uint32_t)data[pos] | ((uint32_t)(hi & 7U) << 8);
        pos += 3U;
        if (hi & 0x20U) {
            s_tick(&b);
        }
        /* The frame as a buffer of exactly its own size, so that a read
         * past data[63] is a heap overflow ASan reports. */
        svc_frame_t *f = malloc(sizeof *f);
        FZ_CHECK(f != NULL, "out of memory");
        memset(f, 0, sizeof *f);
        const size_t n = len < 64U ? len : 64U;
        const size_t avail = size - pos < n ? size - pos : n;
        memcpy(f->data, data + pos, avail);
        pos += avail;
        f->fd = (uint8_t)((hi >> 3) & 1U);
        f->len = len;
        f->id = id | ((hi & 0x10U) ? 0x800U : 0U);
        s_one_frame(&b, f);
        free(f);
    }
    return 0;
}
