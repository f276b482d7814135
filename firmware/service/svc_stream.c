/* Telemetry streaming and command checks; see svc_stream.h. */
#include "svc_stream.h"

#include <string.h>

/* round(q / 2^sh) (half away from zero), saturated to [lo, hi]. */
static int32_t s_rs(int32_t q, unsigned sh, int32_t lo, int32_t hi)
{
    const int64_t half = (int64_t)1 << (sh - 1u);
    const int64_t d = (int64_t)1 << sh;
    const int64_t x = q >= 0 ? ((int64_t)q + half) / d : -((-(int64_t)q + half) / d);
    if (x < lo) {
        return lo;
    }
    if (x > hi) {
        return hi;
    }
    return (int32_t)x;
}

/* Q22 N -> 2^-10 N, 15-bit signed. */
static int16_t s_force15(int32_t q22)
{
    return (int16_t)s_rs(q22, 12u, -16384, 16383);
}

void svc_tlm_fd_sample(const tlm_snapshot_t *t, sma_tlm_fd_sample_t *s)
{
    s->f_ref = s_force15(t->f_ref_q22);
    s->fm_l = s_force15(t->fm_q22[0]);
    s->fm_r = s_force15(t->fm_q22[1]);
    s->fraw_l = s_force15(t->fraw_q22[0]);
    s->fraw_r = s_force15(t->fraw_q22[1]);
    s->theta = (int16_t)s_rs(t->theta_q22, 15u, -16384, 16383);
    s->theta_ref = (int16_t)s_rs(t->theta_ref_q22, 15u, -16384, 16383);
    s->r_l = t->r_q16[0] < 0 ? (uint16_t)SMA_TLM_FD_R_L_NONE
                             : (uint16_t)s_rs(t->r_q16[0], 11u, 0, 8190);
    s->r_r = t->r_q16[1] < 0 ? (uint16_t)SMA_TLM_FD_R_R_NONE
                             : (uint16_t)s_rs(t->r_q16[1], 11u, 0, 8190);
    s->pmax_l = (uint16_t)s_rs(t->pmax_q22[0], 17u, 0, 2047);
    s->pmax_r = (uint16_t)s_rs(t->pmax_q22[1], 17u, 0, 2047);
    s->p_l = (uint16_t)s_rs(t->p_q22[0], 15u, 0, 8191);
    s->p_r = (uint16_t)s_rs(t->p_q22[1], 15u, 0, 8191);
    s->p_diff = (int16_t)s_rs(t->p_diff_q22, 15u, -8192, 8191);
    s->p_as = (uint16_t)s_rs(t->p_as_q22, 18u, 0, 511);
    s->p_ao = (int16_t)s_rs(t->p_ao_q22, 18u, -512, 511);
    s->i_l = (uint16_t)s_rs(t->i_q24[0], 14u, 0, 2047);
    s->i_r = (uint16_t)s_rs(t->i_q24[1], 14u, 0, 2047);
    s->limits = (uint8_t)(t->limits & 0x3fU);
}

uint16_t svc_key_hash16(const char *key)
{
    uint32_t h = 2166136261U; /* FNV-1a 32-bit offset basis and prime */
    for (const unsigned char *c = (const unsigned char *)key; *c != '\0'; ++c) {
        h ^= *c;
        h *= 16777619U;
    }
    return (uint16_t)((h >> 16) ^ (h & 0xffffU));
}

void svc_streamer_init(svc_streamer_t *st, uint8_t node, uint8_t fd, uint32_t rate_hz)
{
    memset(st, 0, sizeof *st);
    st->node = (uint8_t)(node & SMA_NODE_MAX);
    st->fd = fd ? 1U : 0U;
    uint32_t hb = rate_hz / 10U;
    if (hb == 0U) {
        hb = 1U;
    }
    if (hb > 65535U) {
        hb = 65535U;
    }
    st->div[SMA_STREAM_HEARTBEAT] = (uint16_t)hb;
    st->div[SMA_STREAM_STATUS] = (uint16_t)(rate_hz > 65535U ? 65535U : (rate_hz == 0U ? 1U : rate_hz));
    if (st->fd) {
        st->div[SMA_STREAM_TLM_FD] = 1U;
    } else {
        /* 3 frames per sample: at 1 Mbit/s about 40 % of the bus at 1 kHz. */
        uint32_t d = (rate_hz + 999U) / 1000U;
        if (d == 0U) {
            d = 1U;
        }
        st->div[SMA_STREAM_TLM_FORCE] = (uint16_t)d;
        st->div[SMA_STREAM_TLM_POWER] = (uint16_t)d;
        st->div[SMA_STREAM_TLM_POS] = (uint16_t)d;
    }
}

sma_proto_err_t svc_streamer_set_div(svc_streamer_t *st, uint8_t stream, uint16_t div)
{
    if (stream >= SMA_STREAM__COUNT) {
        return SMA_PROTO_ERR_ENUM;
    }
    if ((stream == SMA_STREAM_TLM_FD || stream == SMA_STREAM_TLM_RAW) && !st->fd && div != 0U) {
        return SMA_PROTO_ERR_ENUM;
    }
    /* The replay needs every tick (svc_rawtx.h): on or off. */
    if (stream == SMA_STREAM_TLM_RAW && div > 1U) {
        return SMA_PROTO_ERR_RANGE;
    }
    st->div[stream] = div;
    st->cnt[stream] = 0U;
    if (stream == SMA_STREAM_TLM_FD) {
        st->nbatch = 0U;
    }
    return SMA_PROTO_ERR_OK;
}

/* Whether a stream is due this tick (its first frame goes on the first tick). */
static int s_due(svc_streamer_t *st, int s)
{
    if (st->div[s] == 0U) {
        return 0;
    }
    if (st->cnt[s] == 0U) {
        st->cnt[s] = (uint16_t)(st->div[s] - 1U);
        return 1;
    }
    st->cnt[s]--;
    return 0;
}

static void s_frame(svc_frame_t *f, uint8_t func, uint8_t node, uint8_t fd)
{
    f->id = SMA_CAN_ID(func, node);
    f->fd = fd;
}

int svc_stream_tick(svc_streamer_t *st, const tlm_snapshot_t *t,
                    const svc_status_t *bs, svc_frame_t *out)
{
    int n = 0;
    const uint8_t fault = bs != NULL ? bs->fault : t->fault;
    if (s_due(st, SMA_STREAM_HEARTBEAT)) {
        sma_heartbeat_msg_t h;
        h.state = bs != NULL ? bs->state
                             : (uint8_t)(t->fault ? SMA_STATE_FAULT
                                                  : (t->mode != 0U ? SMA_STATE_RUNNING
                                                                   : SMA_STATE_ARMED));
        h.mode = t->mode;
        h.fault = fault;
        h.limits = t->limits;
        h.uptime = bs != NULL ? (bs->uptime_cs & 0xffffffU) : 0U;
        h.isr_load = bs != NULL ? bs->isr_load_hp : 0U;
        s_frame(&out[n], SMA_FUNC_HEARTBEAT, st->node, 0U);
        out[n].len = sma_pack_heartbeat(&h, out[n].data);
        ++n;
    }
    if (s_due(st, SMA_STREAM_STATUS)) {
        /* 16-bit counters wrap: the laptop takes differences mod 2^16. */
        sma_status_msg_t m;
        m.rx_ok = bs != NULL ? (uint16_t)bs->rx_ok : 0U;
        m.rx_refused = bs != NULL ? (uint16_t)bs->rx_refused : 0U;
        m.rx_ignored = bs != NULL ? (uint16_t)bs->rx_ignored : 0U;
        m.tlm_dropped = bs != NULL ? (uint16_t)bs->tlm_dropped : 0U;
        s_frame(&out[n], SMA_FUNC_STATUS, st->node, 0U);
        out[n].len = sma_pack_status(&m, out[n].data);
        ++n;
    }
    if (st->fd && st->div[SMA_STREAM_TLM_FD] != 0U && s_due(st, SMA_STREAM_TLM_FD)) {
        if (st->nbatch == 0U) {
            st->batch.mode = (uint8_t)(t->mode & 7U);
            st->batch.fault = (uint8_t)(fault & 31U);
            st->batch.tick = (uint8_t)(t->tick & 0xffU);
        }
        svc_tlm_fd_sample(t, &st->batch.s[st->nbatch]);
        if (fault != 0U) {
            st->batch.fault = (uint8_t)(fault & 31U);
        }
        if (++st->nbatch == SMA_TLM_FD_NSAMPLES) {
            st->batch.seq = st->seq[SMA_STREAM_TLM_FD]++;
            s_frame(&out[n], SMA_FUNC_TLM_FD, st->node, 1U);
            out[n].len = sma_pack_tlm_fd(&st->batch, out[n].data);
            ++n;
            st->nbatch = 0U;
        }
    }
    /* Classic streams: the force frame last, so a receiver that completes
     * a sample on it has this tick's power and angle frames already. */
    if (s_due(st, SMA_STREAM_TLM_POWER)) {
        sma_tlm_power_msg_t m;
        m.seq = (uint8_t)st->seq[SMA_STREAM_TLM_POWER]++;
        m.p_l = (uint16_t)s_rs(t->p_q22[0], 14u, 0, 16383);
        m.p_r = (uint16_t)s_rs(t->p_q22[1], 14u, 0, 16383);
        m.p_diff = (int16_t)s_rs(t->p_diff_q22, 15u, -8192, 8191);
        m.mode = (uint8_t)(t->mode & 7U);
        m.fault = (uint8_t)(fault & 31U);
        m.pad = 0U;
        s_frame(&out[n], SMA_FUNC_TLM_POWER, st->node, 0U);
        out[n].len = sma_pack_tlm_power(&m, out[n].data);
        ++n;
    }
    if (s_due(st, SMA_STREAM_TLM_POS)) {
        sma_tlm_pos_msg_t m;
        m.seq = (uint8_t)st->seq[SMA_STREAM_TLM_POS]++;
        m.theta = (int16_t)s_rs(t->theta_q22, 15u, -32768, 32767);
        m.theta_ref = (int16_t)s_rs(t->theta_ref_q22, 15u, -32768, 32767);
        m.r_l = t->r_q16[0] < 0 ? (uint16_t)SMA_TLM_POS_R_L_NONE
                                : (uint16_t)s_rs(t->r_q16[0], 12u, 0, 4094);
        m.r_r = t->r_q16[1] < 0 ? (uint16_t)SMA_TLM_POS_R_R_NONE
                                : (uint16_t)s_rs(t->r_q16[1], 12u, 0, 4094);
        s_frame(&out[n], SMA_FUNC_TLM_POS, st->node, 0U);
        out[n].len = sma_pack_tlm_pos(&m, out[n].data);
        ++n;
    }
    if (s_due(st, SMA_STREAM_TLM_FORCE)) {
        sma_tlm_force_msg_t m;
        m.seq = (uint8_t)st->seq[SMA_STREAM_TLM_FORCE]++;
        m.f_ref = (int16_t)s_rs(t->f_ref_q22, 11u, -32768, 32767);
        m.fm_l = (int16_t)s_rs(t->fm_q22[0], 11u, -32768, 32767);
        m.fm_r = (int16_t)s_rs(t->fm_q22[1], 11u, -32768, 32767);
        m.limits = t->limits;
        s_frame(&out[n], SMA_FUNC_TLM_FORCE, st->node, 0U);
        out[n].len = sma_pack_tlm_force(&m, out[n].data);
        ++n;
    }
    return n;
}

static void s_refuse(sma_ack_msg_t *ack, uint8_t func, sma_proto_err_t e, uint16_t detail)
{
    ack->req_func = func;
    ack->err = (uint8_t)e;
    ack->detail = detail;
}

svc_rx_result_t svc_rx_decode(uint8_t node, const svc_frame_t *f, svc_rx_t *rx,
                              sma_ack_msg_t *ack)
{
    uint8_t to = 0U;
    const uint8_t func = (uint8_t)((f->id >> SMA_NODE_BITS) & 0x3fU);
    const int i = sma_msg_lookup(f->id, &to);
    if (i < 0) {
        /* Unknown: answer only what is addressed to us (or is broadcast). */
        if (f->id > 0x7ffU || (f->id & SMA_NODE_MAX) != node) {
            return SVC_RX_IGNORE;
        }
        s_refuse(ack, func, SMA_PROTO_ERR_UNKNOWN_ID, (uint16_t)f->id);
        return SVC_RX_REFUSED;
    }
    if (!sma_msg_info[i].broadcast && to != node) {
        return SVC_RX_IGNORE;
    }
    if (!sma_msg_info[i].to_board) {
        return SVC_RX_IGNORE;   /* another board's telemetry */
    }
    uint16_t detail = 0U;
    sma_proto_err_t e = SMA_PROTO_ERR_OK;
    svc_rx_t t;
    t.msg = (sma_msg_t)i;
    switch (t.msg) {
    case SMA_MSG_BCAST:
        e = sma_unpack_bcast(&t.u.bcast, f->data, f->len, &detail);
        break;
    case SMA_MSG_COMMAND:
        e = sma_unpack_command(&t.u.command, f->data, f->len, &detail);
        break;
    case SMA_MSG_SET_MODE:
        e = sma_unpack_set_mode(&t.u.set_mode, f->data, f->len, &detail);
        break;
    case SMA_MSG_SETPOINT:
        e = sma_unpack_setpoint(&t.u.setpoint, f->data, f->len, &detail);
        break;
    case SMA_MSG_WAVEFORM:
        e = sma_unpack_waveform(&t.u.waveform, f->data, f->len, &detail);
        break;
    case SMA_MSG_PARAM_REQ:
        e = sma_unpack_param_req(&t.u.param_req, f->data, f->len, &detail);
        break;
    case SMA_MSG_STREAM_RATE:
        e = sma_unpack_stream_rate(&t.u.stream_rate, f->data, f->len, &detail);
        break;
    case SMA_MSG_CONFIG_REQ:
        e = sma_unpack_config_req(&t.u.config_req, f->data, f->len, &detail);
        break;
    case SMA_MSG_SWEEP:
        e = sma_unpack_sweep(&t.u.sweep, f->data, f->len, &detail);
        break;
    case SMA_MSG_CAPTURE_CFG:
        e = sma_unpack_capture_cfg(&t.u.capture_cfg, f->data, f->len, &detail);
        break;
    default:
        e = SMA_PROTO_ERR_UNKNOWN_ID;
        detail = (uint16_t)f->id;
        break;
    }
    if (e == SMA_PROTO_ERR_OK && t.msg == SMA_MSG_BCAST && t.u.bcast.cmd != SMA_COMMAND_KEEPALIVE &&
        t.u.bcast.cmd != SMA_COMMAND_DISARM && t.u.bcast.cmd != SMA_COMMAND_ESTOP &&
        t.u.bcast.cmd != SMA_COMMAND_IDENTIFY) {
        e = SMA_PROTO_ERR_ENUM;   /* only these may be broadcast */
        detail = 0U;
    }
    if (e != SMA_PROTO_ERR_OK) {
        s_refuse(ack, func, e, detail);
        return SVC_RX_REFUSED;
    }
    s_refuse(ack, func, SMA_PROTO_ERR_OK, 0U);
    *rx = t;
    return SVC_RX_OK;
}

void svc_frame_ack(uint8_t node, const sma_ack_msg_t *a, svc_frame_t *f)
{
    s_frame(f, SMA_FUNC_ACK, node, 0U);
    f->len = sma_pack_ack(a, f->data);
}

void svc_frame_param_rsp(uint8_t node, const sma_param_rsp_msg_t *r, svc_frame_t *f)
{
    s_frame(f, SMA_FUNC_PARAM_RSP, node, 0U);
    f->len = sma_pack_param_rsp(r, f->data);
}

void svc_param_handle(const sma_param_req_msg_t *req, ctl_params_t *live,
                      ctl_cfgbuf_t *cb, sma_param_rsp_msg_t *rsp)
{
    rsp->key = req->key;
    rsp->op = req->op;
    rsp->pad = 0U;
    rsp->err = (uint8_t)PRM_OK;
    rsp->bad_key = 255U;
    rsp->key_hash8 = (uint8_t)(req->key_hash & 0xffU);
    rsp->value = 0.0f;
    if (req->op == SMA_PARAM_OP_LOAD_DEFAULTS) {
        ctl_params_t d;
        int bad = -1;
        ctl_params_defaults(&d);
        const prm_err_t e = ctl_cfgbuf_apply(cb, &d, &bad);
        if (e == PRM_OK) {
            *live = d;
        }
        rsp->err = (uint8_t)e;
        rsp->bad_key = (bad >= 0 && bad < 255) ? (uint8_t)bad : 255U;
        return;
    }
    if (req->op == SMA_PARAM_OP_SAVE) {
        return;
    }
    if (req->key >= CTL_P_COUNT || svc_key_hash16(ctl_param_defs[req->key].key) != req->key_hash) {
        rsp->err = (uint8_t)PRM_E_UNKNOWN_KEY;
        return;
    }
    if (req->op == SMA_PARAM_OP_SET) {
        ctl_params_t next = *live;
        prm_err_t e = ctl_params_set(&next, ctl_param_defs[req->key].key, req->value);
        int bad = -1;
        if (e == PRM_OK) {
            e = ctl_cfgbuf_apply(cb, &next, &bad);
        }
        if (e == PRM_OK) {
            *live = next;
        }
        rsp->err = (uint8_t)e;
        rsp->bad_key = (bad >= 0 && bad < 255) ? (uint8_t)bad : 255U;
    }
    rsp->value = live->v[req->key];
}
