/* The board's command path; see svc_cmd.h. */
#include "svc_cmd.h"

#include <string.h>

#include "q.h"
#include "svc_sweep_rx.h"
#include "sup_supervisor.h"

void svc_cmd_init(svc_cmd_t *b, uint8_t node, uint8_t fd, uint32_t rate_hz,
                    const ctl_params_t *p, ctl_cfgbuf_t *cb)
{
    memset(b, 0, sizeof *b);
    b->node = node;
    b->rate_hz = rate_hz;
    b->live = *p;
    b->cfgbuf = cb;
    ctl_wave_init(&b->wave);
    ctl_sweep_init(&b->sweep);
    svc_streamer_init(&b->st, node, fd, rate_hz);
}

sma_proto_err_t svc_cmd_request(svc_cmd_t *b, uint8_t req)
{
    if (req == (uint8_t)SUP_REQ_ESTOP) {
        const uint8_t n = (b->req_n < SVC_CMD_REQ_QUEUE) ? b->req_n : (uint8_t)(SVC_CMD_REQ_QUEUE - 1U);
        memmove(&b->req_q[1], &b->req_q[0], n);
        b->req_q[0] = req;
        b->req_n = (uint8_t)(n + 1U);
        return SMA_PROTO_ERR_OK;
    }
    if (b->req_n >= SVC_CMD_REQ_QUEUE) {
        return SMA_PROTO_ERR_BUSY;
    }
    b->req_q[b->req_n++] = req;
    return SMA_PROTO_ERR_OK;
}

static sma_proto_err_t s_command(svc_cmd_t *b, uint8_t cmd)
{
    switch (cmd) {
    case SMA_COMMAND_KEEPALIVE:
        b->cmd.keepalive_seq++;
        return SMA_PROTO_ERR_OK;
    case SMA_COMMAND_ARM:
        return svc_cmd_request(b, (uint8_t)SUP_REQ_ARM);
    case SMA_COMMAND_DISARM:
        return svc_cmd_request(b, (uint8_t)SUP_REQ_DISARM);
    case SMA_COMMAND_CLEAR_FAULTS:
        return svc_cmd_request(b, (uint8_t)SUP_REQ_CLEAR);
    case SMA_COMMAND_ESTOP:
        return svc_cmd_request(b, (uint8_t)SUP_REQ_ESTOP);
    case SMA_COMMAND_TARE:
        /* Needs the load cells over many ticks, unloaded: refused while
         * the board may heat (the wires would pull during the tare); the
         * application checks the supervisor's state before it starts. One
         * at a time. */
        if (b->cmd.mode != (uint8_t)CTL_MODE_OFF && b->mode_set != 0U) {
            return SMA_PROTO_ERR_STATE;
        }
        if ((b->pending & SVC_CMD_PEND_TARE) != 0U) {
            return SMA_PROTO_ERR_BUSY;
        }
        b->pending |= SVC_CMD_PEND_TARE;
        return SMA_PROTO_ERR_OK;
    case SMA_COMMAND_CAPTURE_ARM:
        return b->cap != NULL ? svc_capture_arm(b->cap) : SMA_PROTO_ERR_STATE;
    case SMA_COMMAND_CAPTURE_READ:
        return b->cap != NULL ? svc_capture_read(b->cap) : SMA_PROTO_ERR_STATE;
    case SMA_COMMAND_IDENTIFY:
        /* Answered by the application (three frames, svc_loop.c); a
         * second request before the answer goes out gets the same one. */
        b->pending |= SVC_CMD_PEND_IDENT;
        return SMA_PROTO_ERR_OK;
    default:
        return SMA_PROTO_ERR_ENUM; /* the decoder refuses these first */
    }
}

/* Q16 (bus) -> Q22 (core): |ref| <= 180 by the decoder's range check, so
 * the shift cannot overflow; saturate anyway. */
static int32_t s_q16_to_q22(int32_t v_q16)
{
    return q_sat32((int64_t)v_q16 * 64);
}

static sma_proto_err_t s_waveform(svc_cmd_t *b, const sma_waveform_msg_t *w)
{
    /* Duration in ticks: period [ms] * rate [Hz] / 1000, at least 1. */
    const uint64_t ticks = ((uint64_t)w->period * b->rate_hz + 500U) / 1000U;
    const ctl_wave_err_t e = ctl_wave_segment(&b->wave, w->seg, w->shape,
                                              (int32_t)w->amplitude * 16384,
                                              (int32_t)w->offset * 16384,
                                              (uint32_t)(ticks > 0U ? ticks : 1U), w->repeat);
    if (e != CTL_WAVE_OK) {
        return (e == CTL_WAVE_E_SHAPE) ? SMA_PROTO_ERR_ENUM : SMA_PROTO_ERR_STATE;
    }
    if (w->shape != (uint8_t)CTL_WAVE_OFF || w->seg == 0U) {
        return SMA_PROTO_ERR_OK;
    }
    b->ref_set = 1U; /* a program was published: the generator drives */
    return SMA_PROTO_ERR_OK;
}

int svc_cmd_rx(svc_cmd_t *b, const svc_frame_t *in, svc_frame_t *out)
{
    svc_rx_t rx;
    sma_ack_msg_t ack;
    const svc_rx_result_t r = svc_rx_decode(b->node, in, &rx, &ack);
    if (r == SVC_RX_IGNORE) {
        b->rx_ignored++;
        return 0;
    }
    if (r == SVC_RX_REFUSED) {
        b->rx_refused++;
        svc_frame_ack(b->node, &ack, out);
        return 1;
    }
    sma_proto_err_t e = SMA_PROTO_ERR_OK;
    switch (rx.msg) {
    case SMA_MSG_BCAST:
        /* Obeyed by every board, answered by none (32 ACKs at once would
         * be a burst on the bus for nothing), except IDENTIFY, whose
         * answer is the point: every board's three frames, which
         * arbitration orders by id (docs/protocol.md "Boards on a bus"). */
        if (s_command(b, rx.u.bcast.cmd) == SMA_PROTO_ERR_OK) {
            b->rx_ok++;
        } else {
            b->rx_refused++; /* not obeyed (request queue full): counted so */
        }
        return 0;
    case SMA_MSG_COMMAND:
        e = s_command(b, rx.u.command.cmd);
        if (e == SMA_PROTO_ERR_OK && (rx.u.command.cmd == (uint8_t)SMA_COMMAND_TARE ||
                                      rx.u.command.cmd == (uint8_t)SMA_COMMAND_IDENTIFY)) {
            b->rx_ok++;
            return 0; /* answered when done (svc_cmd_answer_tare, _identify) */
        }
        break;
    case SMA_MSG_SET_MODE:
        b->cmd.mode = rx.u.set_mode.mode;
        b->mode_set = 1U;
        break;
    case SMA_MSG_SETPOINT:
        ctl_wave_stop(&b->wave);
        ctl_sweep_stop(&b->sweep);
        b->cmd.ref_q22 = s_q16_to_q22(rx.u.setpoint.ref);
        b->ref_set = 1U;
        break;
    case SMA_MSG_WAVEFORM:
        e = s_waveform(b, &rx.u.waveform);
        if (e == SMA_PROTO_ERR_OK && rx.u.waveform.shape == (uint8_t)CTL_WAVE_OFF) {
            ctl_sweep_stop(&b->sweep); /* a program published or stopped: no sweep */
        }
        break;
    case SMA_MSG_SWEEP: {
        /* Plays around the setpoint in force (4.2.2's a); a published
         * sweep replaces the waveform generator's program. */
        uint8_t pub = 0U;
        e = svc_sweep_rx(&b->sweep, &rx.u.sweep, b->rate_hz, b->cmd.ref_q22, &pub, &ack.detail);
        if (pub != 0U) {
            ctl_wave_stop(&b->wave);
            b->ref_set = 1U;
        }
        break;
    }
    case SMA_MSG_CAPTURE_CFG:
        e = b->cap != NULL ? svc_capture_config(b->cap, &rx.u.capture_cfg) : SMA_PROTO_ERR_STATE;
        break;
    case SMA_MSG_STREAM_RATE:
        e = svc_streamer_set_div(&b->st, rx.u.stream_rate.stream, rx.u.stream_rate.div);
        break;
    case SMA_MSG_CONFIG_REQ:
        b->pending |= SVC_CMD_PEND_CONFIG;
        b->pend_cfg_op = rx.u.config_req.op;
        b->rx_ok++;
        return 0;
    case SMA_MSG_PARAM_REQ: {
        if (rx.u.param_req.op == SMA_PARAM_OP_SAVE) {
            b->pending |= SVC_CMD_PEND_SAVE;
            b->pend_key = rx.u.param_req.key;
            b->pend_hash8 = (uint8_t)(rx.u.param_req.key_hash & 0xFFU);
            b->rx_ok++;
            return 0;
        }
        sma_param_rsp_msg_t rsp;
        svc_param_handle(&rx.u.param_req, &b->live, b->cfgbuf, &rsp);
        if (rsp.err == (uint8_t)PRM_OK) {
            b->rx_ok++;
        } else {
            b->rx_refused++;
        }
        svc_frame_param_rsp(b->node, &rsp, out);
        return 1;
    }
    default:
        e = SMA_PROTO_ERR_UNKNOWN_ID;
        break;
    }
    ack.err = (uint8_t)e;
    if (e == SMA_PROTO_ERR_OK) {
        b->rx_ok++;
    } else {
        b->rx_refused++;
    }
    svc_frame_ack(b->node, &ack, out);
    return 1;
}

void svc_cmd_pre_tick(svc_cmd_t *b)
{
    if (b->req_n == 0U) {
        return;
    }
    b->cmd.req = b->req_q[0];
    b->cmd.req_seq++;
    b->req_n--;
    memmove(&b->req_q[0], &b->req_q[1], b->req_n);
}

void svc_cmd_answer_save(svc_cmd_t *b, uint8_t err, svc_frame_t *out)
{
    sma_param_rsp_msg_t rsp;
    rsp.key = b->pend_key;
    rsp.op = (uint8_t)SMA_PARAM_OP_SAVE;
    rsp.err = err;
    rsp.pad = 0U;
    rsp.bad_key = 255U;
    /* The echo a laptop matches its request's answer by (smactl's
     * param_request takes only an answer with its key and hash byte). */
    rsp.key_hash8 = b->pend_hash8;
    rsp.value = 0.0f;
    b->pending &= (uint8_t)~SVC_CMD_PEND_SAVE;
    svc_frame_param_rsp(b->node, &rsp, out);
}

int svc_cmd_tare_feed(svc_cmd_t *b, svc_tare_buf_t *buf, const uint16_t lc[2])
{
    if ((b->pending & SVC_CMD_PEND_TARE) == 0U) {
        buf->n = 0U;
        return 0;
    }
    if (buf->n < SVC_TARE_TICKS) {
        buf->code[0][buf->n] = lc[0];
        buf->code[1][buf->n] = lc[1];
        buf->n++;
    }
    return buf->n >= SVC_TARE_TICKS ? 1 : 0;
}

void svc_cmd_answer_tare(svc_cmd_t *b, uint8_t err, uint16_t detail, svc_frame_t *out)
{
    sma_ack_msg_t a;
    a.req_func = (uint8_t)SMA_FUNC_COMMAND;
    a.err = err;
    a.detail = detail;
    b->pending &= (uint8_t)~SVC_CMD_PEND_TARE;
    if (err != (uint8_t)SMA_PROTO_ERR_OK) {
        b->rx_ok--;      /* counted as obeyed when it was taken on */
        b->rx_refused++;
    }
    svc_frame_ack(b->node, &a, out);
}

void svc_cmd_answer_config(svc_cmd_t *b, const sma_config_rsp_msg_t *rsp, svc_frame_t *out)
{
    b->pending &= (uint8_t)~SVC_CMD_PEND_CONFIG;
    memset(out, 0, sizeof *out);
    out->id = ((uint32_t)SMA_FUNC_CONFIG_RSP << SMA_NODE_BITS) | b->node;
    out->len = sma_pack_config_rsp(rsp, out->data);
}

void svc_cmd_link(const svc_cmd_t *b, ctl_cmd_t *cmd)
{
    if (b->uncal != 0U) {
        cmd->link |= (uint8_t)SUP_LINK_UNCAL;
    }
}

int svc_cmd_answer_identify(svc_cmd_t *b, const svc_ident_t *id, svc_frame_t *out)
{
    sma_identify_msg_t v;
    v.ver_major = id->ver[0];
    v.ver_minor = id->ver[1];
    v.ver_patch = id->ver[2];
    v.proto = (uint8_t)SMA_PROTO_VERSION;
    v.build_id = id->build_id;
    sma_uid_lo_msg_t lo;
    lo.w0 = id->uid[0];
    lo.w1 = id->uid[1];
    sma_uid_hi_msg_t hi;
    hi.w2 = id->uid[2];
    memset(out, 0, SVC_CMD_IDENT_FRAMES * sizeof *out);
    out[0].id = SMA_CAN_ID(SMA_FUNC_IDENTIFY, b->node);
    out[0].len = sma_pack_identify(&v, out[0].data);
    out[1].id = SMA_CAN_ID(SMA_FUNC_UID_LO, b->node);
    out[1].len = sma_pack_uid_lo(&lo, out[1].data);
    out[2].id = SMA_CAN_ID(SMA_FUNC_UID_HI, b->node);
    out[2].len = sma_pack_uid_hi(&hi, out[2].data);
    b->pending &= (uint8_t)~SVC_CMD_PEND_IDENT;
    return (int)SVC_CMD_IDENT_FRAMES;
}
