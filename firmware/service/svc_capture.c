/* The capture buffer; see svc_capture.h. */
#include "svc_capture.h"

#include <string.h>

/* round(q / 2^sh), half away from zero, saturated to int16. */
static int16_t s_w(int32_t q, unsigned sh)
{
    const int64_t half = (int64_t)1 << (sh - 1U);
    const int64_t d = (int64_t)1 << sh;
    const int64_t x = q >= 0 ? ((int64_t)q + half) / d : -((-(int64_t)q + half) / d);
    if (x < INT16_MIN) {
        return INT16_MIN;
    }
    if (x > INT16_MAX) {
        return INT16_MAX;
    }
    return (int16_t)x;
}

int16_t svc_capture_value(const tlm_snapshot_t *t, uint8_t sig)
{
    /* Shifts from the core's Q formats to the tlm_fd scales (protocol.yaml):
     * N Q22 -> 2^-10 N (12), deg Q22 -> 2^-7 deg (15), W Q22 -> 2^-7 W (15),
     * A Q24 -> 2^-10 A (14), ohm Q16 -> 2^-5 ohm (11). */
    switch (sig) {
    case SMA_CAP_SIG_F_REF: return s_w(t->f_ref_q22, 12U);
    case SMA_CAP_SIG_FM_L: return s_w(t->fm_q22[0], 12U);
    case SMA_CAP_SIG_FM_R: return s_w(t->fm_q22[1], 12U);
    case SMA_CAP_SIG_FRAW_L: return s_w(t->fraw_q22[0], 12U);
    case SMA_CAP_SIG_FRAW_R: return s_w(t->fraw_q22[1], 12U);
    case SMA_CAP_SIG_THETA: return s_w(t->theta_q22, 15U);
    case SMA_CAP_SIG_THETA_REF: return s_w(t->theta_ref_q22, 15U);
    case SMA_CAP_SIG_P_L: return s_w(t->p_q22[0], 15U);
    case SMA_CAP_SIG_P_R: return s_w(t->p_q22[1], 15U);
    case SMA_CAP_SIG_P_DIFF: return s_w(t->p_diff_q22, 15U);
    case SMA_CAP_SIG_I_L: return s_w(t->i_q24[0], 14U);
    case SMA_CAP_SIG_I_R: return s_w(t->i_q24[1], 14U);
    case SMA_CAP_SIG_R_L: return t->r_q16[0] < 0 ? INT16_MIN : s_w(t->r_q16[0], 11U);
    case SMA_CAP_SIG_R_R: return t->r_q16[1] < 0 ? INT16_MIN : s_w(t->r_q16[1], 11U);
    default: return 0;
    }
}

void svc_capture_init(svc_capture_t *c)
{
    memset(c, 0, sizeof *c);
    c->cfg.sig0 = (uint8_t)SMA_CAP_SIG_FM_L;
    c->cfg.sig1 = (uint8_t)SMA_CAP_SIG_FM_R;
    c->cfg.sig2 = (uint8_t)SMA_CAP_SIG_F_REF;
    c->cfg.trigger = (uint8_t)SMA_CAP_TRIG_IMMEDIATE;
    c->cfg.div = 1U;
    c->cfg.pace = 2U;
    c->state = (uint8_t)SMA_CAP_STATE_IDLE;
}

/* The signal list of a setup: count, or 0 when malformed. */
static uint8_t s_sigs(const sma_capture_cfg_msg_t *m, uint8_t sig[SVC_CAP_MAX_CH])
{
    const uint8_t in[SVC_CAP_MAX_CH] = {m->sig0, m->sig1, m->sig2};
    uint8_t n = 0U;
    for (unsigned k = 0U; k < SVC_CAP_MAX_CH; ++k) {
        if (in[k] == (uint8_t)SMA_CAP_SIG_NONE) {
            continue;
        }
        if (n != k) {
            return 0U; /* NONE only at the end */
        }
        sig[n++] = in[k];
    }
    return n;
}

sma_proto_err_t svc_capture_config(svc_capture_t *c, const sma_capture_cfg_msg_t *m)
{
    if (c->state == (uint8_t)SMA_CAP_STATE_ARMED || c->state == (uint8_t)SMA_CAP_STATE_TRIGGERED ||
        c->state == (uint8_t)SMA_CAP_STATE_READING) {
        return SMA_PROTO_ERR_STATE;
    }
    uint8_t sig[SVC_CAP_MAX_CH];
    if (s_sigs(m, sig) == 0U) {
        return SMA_PROTO_ERR_ENUM;
    }
    if (m->div == 0U || m->pace == 0U || m->pre_pct > 100U) {
        return SMA_PROTO_ERR_RANGE; /* the decoder refuses these first */
    }
    c->cfg = *m;
    return SMA_PROTO_ERR_OK;
}

sma_proto_err_t svc_capture_arm(svc_capture_t *c)
{
    if (c->state == (uint8_t)SMA_CAP_STATE_READING) {
        return SMA_PROTO_ERR_STATE;
    }
    c->nch = s_sigs(&c->cfg, c->sig);
    c->depth = SVC_CAP_WORDS / c->nch;
    if (c->depth > 65535U) {
        c->depth = 65535U; /* capture_info's n_samples is 16 bits */
    }
    c->pre = (uint32_t)(((uint64_t)c->depth * c->cfg.pre_pct) / 100U);
    if (c->pre >= c->depth) {
        c->pre = c->depth - 1U; /* the trigger sample itself is kept */
    }
    c->written = 0U;
    c->stop_at = 0U;
    c->prev_ok = 0U;
    c->div_cnt = 0U;
    c->state = (uint8_t)SMA_CAP_STATE_ARMED;
    c->info_due = 1U;
    return SMA_PROTO_ERR_OK;
}

sma_proto_err_t svc_capture_read(svc_capture_t *c)
{
    if (c->state != (uint8_t)SMA_CAP_STATE_DONE) {
        return SMA_PROTO_ERR_STATE;
    }
    c->rd_frame = 0U;
    c->rd_frames = (c->depth * c->nch + SVC_CAP_WORDS_PER_FRAME - 1U) / SVC_CAP_WORDS_PER_FRAME;
    c->pace_cnt = 0U;
    c->state = (uint8_t)SMA_CAP_STATE_READING;
    c->info_due = 1U;
    return SMA_PROTO_ERR_OK;
}

/* Whether this sample fires the trigger (prev/cur in the trigger signal). */
static int s_fires(const svc_capture_t *c, const tlm_snapshot_t *t, int16_t cur)
{
    switch (c->cfg.trigger) {
    case SMA_CAP_TRIG_IMMEDIATE:
        return 1;
    case SMA_CAP_TRIG_FAULT:
        return t->fault != 0U;
    case SMA_CAP_TRIG_RISING:
        return c->prev_ok != 0U && c->prev < c->cfg.level && cur >= c->cfg.level;
    case SMA_CAP_TRIG_FALLING:
        return c->prev_ok != 0U && c->prev > c->cfg.level && cur <= c->cfg.level;
    default:
        return 0;
    }
}

void svc_capture_tick(svc_capture_t *c, const tlm_snapshot_t *t)
{
    if (c->state != (uint8_t)SMA_CAP_STATE_ARMED && c->state != (uint8_t)SMA_CAP_STATE_TRIGGERED) {
        return;
    }
    if (c->div_cnt != 0U) {
        c->div_cnt--;
        return;
    }
    c->div_cnt = (uint16_t)(c->cfg.div - 1U);
    int16_t *slot = &c->pool[(c->written % c->depth) * c->nch];
    for (unsigned k = 0U; k < c->nch; ++k) {
        slot[k] = svc_capture_value(t, c->sig[k]);
    }
    c->tick_last = t->tick;
    if (c->state == (uint8_t)SMA_CAP_STATE_ARMED) {
        const int16_t cur = slot[0]; /* a level trigger watches the first signal */
        /* Only once the pre-trigger part is full, so sample `pre` is
         * always the trigger. */
        if (c->written >= c->pre && s_fires(c, t, cur)) {
            c->stop_at = c->written + (c->depth - c->pre);
            c->state = (uint8_t)SMA_CAP_STATE_TRIGGERED;
            c->info_due = 1U;
        }
        c->prev = cur;
        c->prev_ok = 1U;
    }
    c->written++;
    if (c->state == (uint8_t)SMA_CAP_STATE_TRIGGERED && c->written >= c->stop_at) {
        /* Oldest sample kept: written - depth (written >= depth here). */
        c->tick0 = c->tick_last - (c->depth - 1U) * c->cfg.div;
        c->state = (uint8_t)SMA_CAP_STATE_DONE;
        c->info_due = 1U;
    }
}

int svc_capture_poll(svc_capture_t *c, uint8_t node, svc_frame_t *out)
{
    memset(out, 0, sizeof *out);
    if (c->info_due != 0U) {
        c->info_due = 0U;
        sma_capture_info_msg_t m;
        memset(&m, 0, sizeof m);
        m.state = c->state;
        m.nch = c->nch;
        m.n_samples = (uint16_t)c->depth;
        m.pre = (uint16_t)c->pre;
        m.tick0 = c->tick0 & 0xffffffU;
        out->id = SMA_CAN_ID(SMA_FUNC_CAPTURE_INFO, node);
        out->len = sma_pack_capture_info(&m, out->data);
        return 1;
    }
    if (c->state != (uint8_t)SMA_CAP_STATE_READING) {
        return 0;
    }
    if (c->pace_cnt != 0U) {
        c->pace_cnt--;
        return 0;
    }
    c->pace_cnt = (uint16_t)(c->cfg.pace - 1U);
    /* Word w of the sample-major stream: sample w / nch (0 = oldest),
     * signal w % nch; the oldest sample sits at slot written % depth. */
    sma_capture_data_msg_t m;
    int16_t w[SVC_CAP_WORDS_PER_FRAME] = {0, 0, 0};
    const uint32_t total = c->depth * c->nch;
    for (unsigned k = 0U; k < SVC_CAP_WORDS_PER_FRAME; ++k) {
        const uint32_t wi = c->rd_frame * SVC_CAP_WORDS_PER_FRAME + k;
        if (wi < total) {
            const uint32_t smp = (c->written + wi / c->nch) % c->depth;
            w[k] = c->pool[smp * c->nch + wi % c->nch];
        }
    }
    m.seq = (uint16_t)c->rd_frame;
    m.w0 = w[0];
    m.w1 = w[1];
    m.w2 = w[2];
    out->id = SMA_CAN_ID(SMA_FUNC_CAPTURE_DATA, node);
    out->len = sma_pack_capture_data(&m, out->data);
    if (++c->rd_frame >= c->rd_frames) {
        c->state = (uint8_t)SMA_CAP_STATE_DONE; /* frozen: may be read again */
        c->info_due = 1U;
    }
    return 1;
}
