/* The replay stream, board side; see svc_rawtx.h. */
#include "svc_rawtx.h"

#include <string.h>

void svc_rawtx_init(svc_rawtx_t *t, uint8_t node)
{
    memset(t, 0, sizeof *t);
    t->node = (uint8_t)(node & SMA_NODE_MAX);
}

void svc_rawtx_restart(svc_rawtx_t *t)
{
    t->nbatch = 0U;
    t->cmd_valid = 0U;
    t->cfg_valid = 0U;
    t->blob_len = 0U;
    t->have_tick = 0U;
    t->want_key = 1U;
}

int svc_rawtx_wants_key(const svc_rawtx_t *t)
{
    return t->want_key != 0U;
}

void svc_rawtx_lost(svc_rawtx_t *t)
{
    t->nbatch = 0U;
    t->seq++;
    t->cmd_valid = 0U;
    t->cfg_valid = 0U;
    t->blob_len = 0U;
    t->want_key = 1U;
}

int svc_rawtx_cmd_same(const ctl_cmd_t *a, const ctl_cmd_t *b)
{
    return a->mode == b->mode && a->req == b->req && a->req_seq == b->req_seq &&
           a->link == b->link && a->keepalive_seq == b->keepalive_seq;
}

static void s_put16(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xffU);
    p[1] = (uint8_t)((v >> 8) & 0xffU);
}

static void s_put32(uint8_t *p, uint32_t v)
{
    s_put16(p, v & 0xffffU);
    s_put16(p + 2, v >> 16);
}

uint32_t svc_rawtx_cfg_hash(const ctl_cfg_t *cfg)
{
    /* FNV-1a 32-bit offset basis and prime, as svc_key_hash16. The compiler
     * zeroes the whole struct before it fills it (ctl_config_compile), so
     * the padding bytes hash alike on both ends. */
    const uint8_t *b = (const uint8_t *)cfg;
    uint32_t h = 2166136261U;
    for (size_t i = 0U; i < sizeof *cfg; ++i) {
        h ^= b[i];
        h *= 16777619U;
    }
    return h;
}

void svc_rawtx_params_as_run(const ctl_params_t *live, const ctl_cfg_t *cfg, ctl_params_t *out)
{
    *out = *live;
    out->v[CTL_P_RATE] = (float)cfg->rate_hz;
}

/* A blob's header; the payload follows at SVC_RAWTX_HDR. */
static void s_blob_begin(svc_rawtx_t *t, uint8_t kind, uint16_t len, uint32_t sz_board,
                         uint32_t sz_cmd, uint32_t cfg_gen, uint32_t word, uint32_t hash)
{
    uint8_t *h = t->blob;
    s_put16(h, SVC_RAWTX_MAGIC);
    h[2] = (uint8_t)SVC_RAWTX_VERSION;
    h[3] = kind;
    s_put16(h + 4, sz_board);
    s_put16(h + 6, (uint32_t)sizeof(ctl_params_t));
    s_put16(h + 8, sz_cmd);
    h[10] = (uint8_t)(cfg_gen & 0xffU);
    h[11] = 0U;
    s_put32(h + 12, word);
    s_put32(h + 16, hash);
    t->blob_len = len;
    t->blob_id++;
    t->part = 0U;
    t->nparts = (uint8_t)((len + SMA_REPLAY_BLOB_NSAMPLES - 1U) / SMA_REPLAY_BLOB_NSAMPLES);
    t->kind = kind;
    t->pace = 0U;
}

int svc_rawtx_idle(const svc_rawtx_t *t)
{
    return t->blob_len == 0U;
}

int svc_rawtx_key_due(const svc_rawtx_t *t, uint32_t tick, uint32_t rate_hz)
{
    return t->want_key != 0U || (int32_t)(tick - t->key_tick) >= (int32_t)rate_hz;
}

int svc_rawtx_keyframe(svc_rawtx_t *t, const ctl_core_t *pre, const ctl_cfg_t *cfg,
                       const ctl_params_t *params, uint32_t cfg_gen, const ctl_cmd_t *cmd)
{
    if (!svc_rawtx_idle(t)) {
        return -1;
    }
    s_blob_begin(t, (uint8_t)SMA_BLOB_KIND_KEYFRAME, (uint16_t)SVC_RAWTX_BLOB_MAX,
                 (uint32_t)sizeof *pre, (uint32_t)sizeof *cmd, cfg_gen, pre->ctl.tick,
                 svc_rawtx_cfg_hash(cfg));
    ctl_params_t run;
    svc_rawtx_params_as_run(params, cfg, &run);
    uint8_t *p = t->blob + SVC_RAWTX_HDR;
    memcpy(p, pre, sizeof *pre);
    memcpy(p + sizeof *pre, &run, sizeof run);
    memcpy(p + sizeof *pre + sizeof run, cmd, sizeof *cmd);
    t->want_key = 0U;
    t->key_tick = pre->ctl.tick;
    return 0;
}

static void s_frame(const svc_rawtx_t *t, uint8_t func, svc_frame_t *f)
{
    f->id = SMA_CAN_ID(func, t->node);
    f->fd = 1U;
}

int svc_rawtx_tick(svc_rawtx_t *t, const svc_rawtx_tick_t *in, svc_frame_t *out)
{
    int n = 0;
    if (t->have_tick != 0U && in->tick != t->last_tick + 1U) {
        svc_rawtx_lost(t);
    }
    t->last_tick = in->tick;
    t->have_tick = 1U;
    /* A new parameter set goes out before anything else of the stream; it
     * abandons a blob in flight, and the laptop then needs a keyframe (the
     * ticks of an abandoned set cannot be replayed). */
    if (t->cfg_valid == 0U || in->cfg_new_gen != t->cfg_sent_gen) {
        if (t->blob_len != 0U) {
            t->want_key = 1U;
        }
        s_blob_begin(t, (uint8_t)SMA_BLOB_KIND_CONFIG,
                     (uint16_t)(SVC_RAWTX_HDR + sizeof(ctl_params_t)), 0U, 0U, in->cfg_new_gen,
                     in->cfg_new_gen, svc_rawtx_cfg_hash(in->cfg_new));
        ctl_params_t run;
        svc_rawtx_params_as_run(in->params_new, in->cfg_new, &run);
        memcpy(t->blob + SVC_RAWTX_HDR, &run, sizeof run);
        t->cfg_sent_gen = in->cfg_new_gen;
        t->cfg_valid = 1U;
    }
    /* A keepalive (one more on the count, nothing else changed) is a bit of
     * the sample, not a replay_cmd: host_sim's virtual operator sends one
     * every tick, a laptop ten a second. */
    ctl_cmd_t ka = t->cmd_sent;
    ka.keepalive_seq++;
    const uint8_t ka_bump = (uint8_t)(t->cmd_valid != 0U && svc_rawtx_cmd_same(in->cmd, &ka) != 0);
    if (ka_bump != 0U) {
        t->cmd_sent = *in->cmd;
    } else if (t->cmd_valid == 0U || svc_rawtx_cmd_same(in->cmd, &t->cmd_sent) == 0) {
        sma_replay_cmd_msg_t m;
        m.tick = in->tick;
        m.mode = in->cmd->mode;
        m.req = in->cmd->req;
        m.req_seq = in->cmd->req_seq;
        m.link = in->cmd->link;
        m.keepalive_seq = in->cmd->keepalive_seq;
        s_frame(t, SMA_FUNC_REPLAY_CMD, &out[n]);
        out[n].len = sma_pack_replay_cmd(&m, out[n].data);
        ++n;
        t->cmd_sent = *in->cmd;
        t->cmd_valid = 1U;
    }
    if (t->nbatch == 0U) {
        t->batch.tick = (uint16_t)(in->tick & 0xffffU);
    }
    sma_tlm_raw_sample_t *s = &t->batch.s[t->nbatch];
    const ctl_raw_t *r = in->raw;
    s->lc_l = r->lc_code[0];
    s->lc_r = r->lc_code[1];
    s->v_l = r->v_code[0];
    s->v_r = r->v_code[1];
    s->vsup = r->vsup_code;
    s->enc = r->enc_count;
    /* SUP_ST_* use the low 2 bits (the frame has 3), SUP_DIN_* 3 (4). */
    s->status = (uint8_t)(r->status & 0x07U);
    s->ka = ka_bump;
    s->din = (uint8_t)(r->din & 0x0fU);
    s->ref = in->cmd->ref_q22;
    s->cfg_gen = (uint8_t)(in->cfg_gen & 0xffU);
    if (++t->nbatch == SMA_TLM_RAW_NSAMPLES) {
        t->batch.seq = t->seq++;
        s_frame(t, SMA_FUNC_TLM_RAW, &out[n]);
        out[n].len = sma_pack_tlm_raw(&t->batch, out[n].data);
        ++n;
        t->nbatch = 0U;
    }
    if (t->blob_len != 0U && t->pace++ % SVC_RAWTX_PART_PACE == 0U) {
        sma_replay_blob_msg_t m;
        m.blob = t->blob_id;
        m.part = t->part;
        m.nparts = t->nparts;
        m.kind = t->kind;
        const uint32_t off = (uint32_t)t->part * SMA_REPLAY_BLOB_NSAMPLES;
        for (uint32_t i = 0U; i < SMA_REPLAY_BLOB_NSAMPLES; ++i) {
            m.s[i].b = (off + i < t->blob_len) ? t->blob[off + i] : 0U;
        }
        s_frame(t, SMA_FUNC_REPLAY_BLOB, &out[n]);
        out[n].len = sma_pack_replay_blob(&m, out[n].data);
        ++n;
        if (++t->part == t->nparts) {
            t->blob_len = 0U;
        }
    }
    return n;
}
