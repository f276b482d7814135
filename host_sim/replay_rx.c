/* The replay stream, laptop side; see replay_rx.h. */
#include "replay_rx.h"

#include "ctl_config.h"

#include <stdio.h>
#include <string.h>

void rrx_init(rrx_t *r, uint8_t node, rrx_emit_fn emit, void *ctx)
{
    memset(r, 0, sizeof *r);
    r->node = (uint8_t)(node & SMA_NODE_MAX);
    r->emit = emit;
    r->ctx = ctx;
}

static uint32_t s_get16(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8);
}

static uint32_t s_get32(const uint8_t *p)
{
    return s_get16(p) | (s_get16(p + 2) << 16);
}

/* A tick given modulo 2^bits, placed nearest the last tick seen: the
 * board's frames are never more than half that range (6.5 s for 16 bits)
 * apart. Every tick is placed by its low 16 bits (keyframes and commands
 * carry 32), so all of them share one count, whichever frame came first. */
static int64_t s_unwrap(rrx_t *r, uint32_t t, unsigned bits)
{
    if (!r->have_u) {
        r->last_u = (int64_t)t;
        r->have_u = 1;
        return r->last_u;
    }
    const int64_t span = (int64_t)1 << bits;
    const int64_t mask = span - 1;
    int64_t d = ((int64_t)t - (r->last_u & mask)) & mask;
    if (d >= span / 2) {
        d -= span;
    }
    return r->last_u + d;
}

static const ctl_cfg_t *s_cfg(const rrx_t *r, uint8_t gen)
{
    for (unsigned i = 0U; i < RRX_CFGS; ++i) {
        if (r->cfg[i].valid && r->cfg[i].gen == gen) {
            return &r->cfg[i].cfg;
        }
    }
    return NULL;
}

static void s_add_cfg(rrx_t *r, uint8_t gen, const ctl_cfg_t *cfg)
{
    for (unsigned i = 0U; i < RRX_CFGS; ++i) {
        if (r->cfg[i].valid && r->cfg[i].gen == gen) {
            r->cfg[i].cfg = *cfg; /* a generation's 8 bits came round again */
            return;
        }
    }
    r->cfg[r->cfg_next].gen = gen;
    r->cfg[r->cfg_next].valid = 1U;
    r->cfg[r->cfg_next].cfg = *cfg;
    r->cfg_next = (r->cfg_next + 1U) % RRX_CFGS;
}

static int s_find_key(const rrx_t *r, int64_t u)
{
    for (unsigned i = 0U; i < RRX_KEYS; ++i) {
        if (r->key_used[i] && r->key[i].u == u) {
            return (int)i;
        }
    }
    return -1;
}

static int s_key_after(const rrx_t *r, int64_t u)
{
    for (unsigned i = 0U; i < RRX_KEYS; ++i) {
        if (r->key_used[i] && r->key[i].u > u) {
            return 1;
        }
    }
    return 0;
}

/* The board's parameter values compiled here, never its compiled bytes:
 * ctl_config_compile validates every value, and the result must hash like
 * the set the board runs. Returns 1 (cfg holds it), 0 (the values are
 * refused: counted, the ticks that ran it cannot be replayed) or -1 (the
 * board compiled them differently: fatal, r->err says so). */
static int s_compile(rrx_t *r, const uint8_t *params, uint32_t hash, uint8_t gen, ctl_cfg_t *cfg)
{
    ctl_params_t p;
    memcpy(&p, params, sizeof p);
    int bad = -1;
    if (ctl_config_compile(&p, cfg, &bad) != PRM_OK) {
        r->stats.sets_refused++;
        return 0;
    }
    if (svc_rawtx_cfg_hash(cfg) != hash) {
        snprintf(r->err, sizeof r->err,
                 "the board compiled parameter set %u differently (hash %08lx, here %08lx): "
                 "replay with the host build of the board's tree",
                 (unsigned)gen, (unsigned long)hash, (unsigned long)svc_rawtx_cfg_hash(cfg));
        return -1;
    }
    return 1;
}

/* A whole blob: check its header, keep what it carries. */
static int s_blob_done(rrx_t *r)
{
    const uint8_t *h = r->blob;
    const uint32_t kind = h[3];
    const uint32_t want_board = kind == SMA_BLOB_KIND_KEYFRAME ? (uint32_t)sizeof(ctl_core_t) : 0U;
    const uint32_t want_cmd = kind == SMA_BLOB_KIND_KEYFRAME ? (uint32_t)sizeof(ctl_cmd_t) : 0U;
    if (s_get16(h) != SVC_RAWTX_MAGIC || h[2] != SVC_RAWTX_VERSION || kind != r->kind) {
        r->stats.bad++;
        return 0;
    }
    if (s_get16(h + 4) != want_board || s_get16(h + 6) != sizeof(ctl_params_t) ||
        s_get16(h + 8) != want_cmd) {
        snprintf(r->err, sizeof r->err,
                 "the board's core has another layout (state %u, parameters %u, command %u "
                 "bytes; this build: %u, %u, %u): replay it with the host build of the same tree",
                 (unsigned)s_get16(h + 4), (unsigned)s_get16(h + 6), (unsigned)s_get16(h + 8),
                 (unsigned)want_board, (unsigned)sizeof(ctl_params_t), (unsigned)want_cmd);
        return -1;
    }
    /* The parts the length the header implies takes (every byte of the
     * payload came in this blob, none is left from an earlier one). */
    const uint32_t len = SVC_RAWTX_HDR + want_board + (uint32_t)sizeof(ctl_params_t) + want_cmd;
    if (r->nparts != (len + SMA_REPLAY_BLOB_NSAMPLES - 1U) / SMA_REPLAY_BLOB_NSAMPLES) {
        r->stats.bad++;
        return 0;
    }
    const uint8_t *p = h + SVC_RAWTX_HDR;
    const uint32_t hash = s_get32(h + 16);
    if (kind == SMA_BLOB_KIND_CONFIG) {
        static ctl_cfg_t cfg;
        const int c = s_compile(r, p, hash, h[10], &cfg);
        if (c == 1) {
            s_add_cfg(r, h[10], &cfg);
            r->stats.cfgs++;
        }
        return c < 0 ? -1 : 0;
    }
    /* A keyframe: into a free slot, else over the oldest (lowest tick) one;
     * built in a scratch first, so that one the replay has already passed
     * (checked against its history below) takes no slot. */
    static rrx_key_t k;
    const int c = s_compile(r, p + sizeof k.st, hash, h[10], &k.cfg);
    if (c <= 0) {
        return c;
    }
    memcpy(&k.st, p, sizeof k.st);
    /* The core's arithmetic is bounded only for states it produced: a
     * state outside those bounds (a PID integrator beyond its limits, an
     * enumeration out of range) is refused, not run. */
    if (!ctl_core_valid(&k.st)) {
        r->stats.keys_refused++;
        return 0;
    }
    k.u = s_unwrap(r, s_get32(h + 12) & 0xffffU, 16U);
    memcpy(&k.cmd, p + sizeof k.st + sizeof(ctl_params_t), sizeof k.cmd);
    k.cfg_gen = h[10];
    s_add_cfg(r, k.cfg_gen, &k.cfg);
    r->stats.keys++;
    /* A tick the replay has run already: compare with its state then. */
    for (unsigned i = 0U; i < RRX_HIST && i < r->nhist; ++i) {
        if (r->hist[i].u == k.u) {
            r->stats.keys_checked++;
            if (memcmp(&r->hist[i].st, &k.st, sizeof k.st) != 0) {
                r->stats.keys_mismatch++;
                r->valid = 0; /* restart from the board's state at the next keyframe */
            }
            return 0;
        }
    }
    unsigned slot = 0U;
    for (unsigned i = 0U; i < RRX_KEYS; ++i) {
        if (!r->key_used[i]) {
            slot = i;
            break;
        }
        if (r->key[i].u < r->key[slot].u) {
            slot = i;
        }
    }
    r->key[slot] = k;
    r->key_used[slot] = 1U;
    return 0;
}

static void s_drop_head(rrx_t *r)
{
    r->qhead = (r->qhead + 1U) % RRX_QUEUE;
    r->qlen--;
}

static void s_load_key(rrx_t *r, int i)
{
    const rrx_key_t *k = &r->key[i];
    r->st = k->st;
    r->run_cfg = k->cfg;
    r->run_cfg_gen = k->cfg_gen;
    r->cmd = k->cmd;
    r->valid = 1;
    r->next_u = k->u;
    r->key_used[i] = 0U;
    r->stats.keys_loaded++;
    /* Commands before the keyframe's tick are in its command already. */
    unsigned old = 0U;
    while (old < r->ncmd && r->cmdq[old].u < k->u) {
        ++old;
    }
    memmove(&r->cmdq[0], &r->cmdq[old], (r->ncmd - old) * sizeof r->cmdq[0]);
    r->ncmd -= old;
}

/* Replay every queued tick that can be; finishing: drop what cannot. */
static void s_pump(rrx_t *r, int finishing)
{
    while (r->qlen > 0U) {
        const rrx_sample_t *h = &r->q[r->qhead];
        const int full = r->qlen >= RRX_QUEUE - SMA_TLM_RAW_NSAMPLES;
        if (!r->valid) {
            const int i = s_find_key(r, h->u);
            if (i >= 0) {
                s_load_key(r, i);
            } else if (s_key_after(r, h->u) || finishing || full) {
                r->stats.unreplayed++;
                s_drop_head(r);
                continue;
            } else {
                return; /* a keyframe may still come for it */
            }
        }
        if (h->u != r->next_u) {
            r->valid = 0; /* a lost frame */
            continue;
        }
        const int i = s_find_key(r, h->u);
        if (i >= 0) {
            r->stats.keys_checked++;
            if (memcmp(&r->key[i].st, &r->st, sizeof r->st) != 0) {
                r->stats.keys_mismatch++;
                s_load_key(r, i); /* go on from the board's state, set and command */
                r->stats.keys_loaded--;
            } else {
                r->key_used[i] = 0U;
            }
        }
        if (h->cfg_gen != r->run_cfg_gen) {
            const ctl_cfg_t *c = s_cfg(r, h->cfg_gen);
            if (c != NULL) {
                r->run_cfg = *c;
                r->run_cfg_gen = h->cfg_gen;
            } else if (finishing || full || s_key_after(r, h->u)) {
                r->valid = 0; /* the set was lost: go on from the next keyframe */
                continue;
            } else {
                return; /* its parameter set is still arriving */
            }
        }
        /* Commands from this tick on, in order; older ones are spent. */
        unsigned used = 0U;
        while (used < r->ncmd && r->cmdq[used].u <= h->u) {
            r->cmd = r->cmdq[used].cmd;
            ++used;
        }
        if (used > 0U) {
            memmove(&r->cmdq[0], &r->cmdq[used], (r->ncmd - used) * sizeof r->cmdq[0]);
            r->ncmd -= used;
        }
        if (h->ka != 0U) {
            r->cmd.keepalive_seq++;
        }
        ctl_cmd_t cmd = r->cmd;
        cmd.ref_q22 = h->ref_q22;
        r->hist[r->nhist % RRX_HIST].u = h->u;
        r->hist[r->nhist % RRX_HIST].st = r->st;
        r->nhist++;
        ctl_out_t out;
        tlm_snapshot_t tlm;
        isr_ctl_tick(&r->st, &r->run_cfg, &cmd, &h->raw, &out, &tlm);
        r->stats.ticks++;
        r->next_u = h->u + 1;
        s_drop_head(r);
        if (r->emit != NULL) {
            r->emit(r->ctx, &tlm, &out);
        }
    }
}

static void s_samples(rrx_t *r, const sma_tlm_raw_msg_t *m)
{
    if (r->have_seq && m->seq != r->next_seq) {
        r->stats.seq_gaps += (uint16_t)(m->seq - r->next_seq);
    }
    r->next_seq = (uint16_t)(m->seq + 1U);
    r->have_seq = 1;
    const int64_t u0 = s_unwrap(r, m->tick, 16U);
    if (u0 <= r->last_u - (int64_t)SMA_TLM_RAW_NSAMPLES + 1 && r->nhist > 0U) {
        /* The ticks went back: the board restarted (or its stream did).
         * What was held for the old count would only get in the way. */
        memset(r->key_used, 0, sizeof r->key_used);
        r->ncmd = 0U;
        r->nhist = 0U;
        r->valid = 0;
    }
    for (unsigned i = 0U; i < SMA_TLM_RAW_NSAMPLES; ++i) {
        if (r->qlen == RRX_QUEUE) {
            r->stats.unreplayed++;
            s_drop_head(r);
        }
        const sma_tlm_raw_sample_t *s = &m->s[i];
        rrx_sample_t *q = &r->q[(r->qhead + r->qlen) % RRX_QUEUE];
        memset(q, 0, sizeof *q);
        q->u = u0 + (int64_t)i;
        q->raw.lc_code[0] = s->lc_l;
        q->raw.lc_code[1] = s->lc_r;
        q->raw.v_code[0] = s->v_l;
        q->raw.v_code[1] = s->v_r;
        q->raw.vsup_code = s->vsup;
        q->raw.enc_count = s->enc;
        q->raw.status = s->status;
        q->raw.din = s->din;
        q->ka = s->ka;
        q->ref_q22 = s->ref;
        q->cfg_gen = s->cfg_gen;
        r->qlen++;
    }
    r->last_u = u0 + (int64_t)SMA_TLM_RAW_NSAMPLES - 1;
}

static void s_command(rrx_t *r, const sma_replay_cmd_msg_t *m)
{
    if (r->ncmd == RRX_CMDS) {
        memmove(&r->cmdq[0], &r->cmdq[1], (RRX_CMDS - 1U) * sizeof r->cmdq[0]);
        r->ncmd--;
    }
    ctl_cmd_t c;
    memset(&c, 0, sizeof c);
    c.mode = m->mode;
    c.req = m->req;
    c.req_seq = m->req_seq;
    c.link = m->link;
    c.keepalive_seq = m->keepalive_seq;
    r->cmdq[r->ncmd].u = s_unwrap(r, m->tick & 0xffffU, 16U);
    r->cmdq[r->ncmd].cmd = c;
    r->ncmd++;
}

static int s_part(rrx_t *r, const sma_replay_blob_msg_t *m)
{
    if (m->part == 0U) {
        r->assembling = 1;
        r->blob_id = m->blob;
        r->nparts = m->nparts;
        r->kind = m->kind;
        r->next_part = 0U;
    }
    if (!r->assembling || m->blob != r->blob_id || m->part != r->next_part ||
        m->nparts != r->nparts || (uint32_t)m->nparts * SMA_REPLAY_BLOB_NSAMPLES > sizeof r->blob) {
        r->assembling = 0; /* a lost part: wait for the next blob */
        r->stats.bad++;
        return 0;
    }
    for (unsigned i = 0U; i < SMA_REPLAY_BLOB_NSAMPLES; ++i) {
        r->blob[(unsigned)m->part * SMA_REPLAY_BLOB_NSAMPLES + i] = m->s[i].b;
    }
    if (++r->next_part < r->nparts) {
        return 0;
    }
    r->assembling = 0;
    return s_blob_done(r);
}

int rrx_frame(rrx_t *r, const svc_frame_t *f)
{
    if (r->err[0] != '\0') {
        return -1;
    }
    if ((f->id & SMA_NODE_MAX) != r->node) {
        return 0;
    }
    const uint32_t func = (f->id >> SMA_NODE_BITS) & 0x3fU;
    uint16_t detail = 0U;
    int rc = 0;
    if (func == SMA_FUNC_TLM_RAW) {
        sma_tlm_raw_msg_t m;
        if (sma_unpack_tlm_raw(&m, f->data, f->len, &detail) != SMA_PROTO_ERR_OK) {
            r->stats.bad++;
            return 0;
        }
        s_samples(r, &m);
    } else if (func == SMA_FUNC_REPLAY_CMD) {
        sma_replay_cmd_msg_t m;
        if (sma_unpack_replay_cmd(&m, f->data, f->len, &detail) != SMA_PROTO_ERR_OK) {
            r->stats.bad++;
            return 0;
        }
        s_command(r, &m);
    } else if (func == SMA_FUNC_REPLAY_BLOB) {
        sma_replay_blob_msg_t m;
        if (sma_unpack_replay_blob(&m, f->data, f->len, &detail) != SMA_PROTO_ERR_OK) {
            r->stats.bad++;
            return 0;
        }
        rc = s_part(r, &m);
    } else {
        return 0;
    }
    r->stats.frames++;
    if (rc != 0) {
        return -1;
    }
    s_pump(r, 0);
    return 0;
}

void rrx_finish(rrx_t *r)
{
    if (r->err[0] == '\0') {
        s_pump(r, 1);
    }
}
