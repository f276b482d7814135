/* Parameter-request checks shared by the fuzz targets; see fz_common.h. */
#include <string.h>

#include "ctl_config.h"
#include "fz_common.h"
#include "svc_stream.h"

static uint32_t s_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

uint16_t fz_key_hash16(const char *key)
{
    /* FNV-1a, 32 bit, folded to 16 by xor (protocol.yaml, param_req.key_hash) */
    uint32_t h = 2166136261U;
    for (const unsigned char *c = (const unsigned char *)key; *c != '\0'; ++c) {
        h = (h ^ *c) * 16777619U;
    }
    return (uint16_t)((h >> 16) ^ (h & 0xffffU));
}

void fz_params_init(fz_params_t *s)
{
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        FZ_CHECK(svc_key_hash16(ctl_param_defs[i].key) == fz_key_hash16(ctl_param_defs[i].key),
                 "svc_key_hash16(%s) is not folded FNV-1a", ctl_param_defs[i].key);
    }
    memset(s, 0, sizeof *s);
    ctl_params_defaults(&s->live);
    int bad = -1;
    FZ_CHECK(ctl_cfgbuf_init(&s->cb, &s->live, &bad) == PRM_OK, "defaults refused, key %d", bad);
}

/* Every live value within its table row. That the whole set compiles needs
 * no second compile: the set is either the one the previous request left
 * (valid by induction from the compiled defaults) or exactly w->live, which
 * fz_param_expect compiled with PRM_OK (checked byte for byte below). */
static void s_check_rows(const ctl_params_t *p)
{
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        FZ_CHECK(prm_check(&ctl_param_defs[i], p->v[i]) == PRM_OK, "live %s = %g outside its row",
                 ctl_param_defs[i].key, (double)p->v[i]);
    }
}

/* What the ISR is handed for an accepted set p: the set compiled at the
 * running rate (ctl.rate_hz takes effect at the next boot). */
static prm_err_t s_compile_running(const ctl_params_t *p, uint32_t run_hz, ctl_cfg_t *cfg,
                                   int *bad_key)
{
    ctl_params_t run = *p;
    run.v[CTL_P_RATE] = (float)run_hz;
    return ctl_config_compile(&run, cfg, bad_key);
}

void fz_param_expect(const ctl_params_t *live, uint32_t run_hz, const sma_param_req_msg_t *req,
                     fz_param_want_t *w)
{
    memset(w, 0, sizeof *w);
    w->err = PRM_OK;
    w->bad_key = -1;
    w->live = *live;
    if (req->op == SMA_PARAM_OP_LOAD_DEFAULTS) {
        ctl_params_defaults(&w->live);
        w->err = ctl_config_compile(&w->live, &w->cfg, &w->bad_key);
        if (w->err == PRM_OK) {
            w->err = s_compile_running(&w->live, run_hz, &w->cfg, &w->bad_key);
        }
        FZ_CHECK(w->err == PRM_OK, "the defaults do not compile (key %d)", w->bad_key);
        w->changes = 1;
    } else if (req->op == SMA_PARAM_OP_SAVE) {
        w->err = PRM_OK; /* storage is the application's; nothing changes here */
    } else if (req->key >= CTL_P_COUNT ||
               req->key_hash != fz_key_hash16(ctl_param_defs[req->key].key)) {
        /* an index past the table, or a laptop with another table */
        w->err = PRM_E_UNKNOWN_KEY;
    } else if (req->op == SMA_PARAM_OP_SET) {
        w->err = prm_check(&ctl_param_defs[req->key], req->value);
        if (w->err == PRM_OK) {
            w->live.v[req->key] = req->value;
            /* Valid at the rate it names (so that it boots after a SAVE),
             * published at the running rate. */
            w->err = ctl_config_compile(&w->live, &w->cfg, &w->bad_key);
            if (w->err == PRM_OK) {
                w->err = s_compile_running(&w->live, run_hz, &w->cfg, &w->bad_key);
            }
            w->changes = w->err == PRM_OK;
        }
        if (w->err != PRM_OK) {
            w->live = *live;
        }
    }
}

void fz_param_verify(const fz_param_want_t *w, const sma_param_req_msg_t *req,
                     const fz_params_t *before, const ctl_params_t *live,
                     const ctl_cfgbuf_t *cb, const sma_param_rsp_msg_t *rsp)
{
    FZ_CHECK(rsp->key == req->key && rsp->op == req->op &&
                 rsp->key_hash8 == (uint8_t)(req->key_hash & 0xffU),
             "answer names key %u op %u hash8 0x%02x, asked %u %u 0x%04x", rsp->key, rsp->op,
             rsp->key_hash8, req->key, req->op, req->key_hash);
    FZ_CHECK(rsp->err == (uint8_t)w->err, "key %u op %u value 0x%08x: err %u, expected %d",
             req->key, req->op, s_bits(req->value), rsp->err, (int)w->err);
    if (w->err == PRM_E_INCONSISTENT) {
        FZ_CHECK(w->bad_key >= 0 && w->bad_key < (int)CTL_P_COUNT &&
                     rsp->bad_key == (uint8_t)w->bad_key,
                 "INCONSISTENT blames %u, the compiler %d", rsp->bad_key, w->bad_key);
    } else {
        FZ_CHECK(rsp->bad_key == 255U, "bad_key %u without INCONSISTENT", rsp->bad_key);
    }
    if (w->changes) {
        FZ_CHECK(memcmp(live, &w->live, sizeof w->live) == 0,
                 "accepted request left live other than expected");
        FZ_CHECK(cb->generation == before->cb.generation + 1U, "generation %u -> %u",
                 before->cb.generation, cb->generation);
        const unsigned old = atomic_load(&before->cb.active);
        FZ_CHECK(atomic_load(&cb->active) == (old ^ 1U), "publish did not swap slots");
        FZ_CHECK(memcmp(&cb->slot[old ^ 1U], &w->cfg, sizeof w->cfg) == 0,
                 "published configuration is not the compiled new set");
        FZ_CHECK(memcmp(&cb->slot[old], &before->cb.slot[old], sizeof cb->slot[old]) == 0,
                 "publish wrote into the slot in use");
    } else {
        /* Refused, GET, SAVE: nothing may change, byte for byte. */
        FZ_CHECK(memcmp(live, &before->live, sizeof *live) == 0 &&
                     memcmp(cb, &before->cb, sizeof *cb) == 0,
                 "key %u op %u err %u changed the parameter state", req->key, req->op, rsp->err);
    }
    if ((req->op == SMA_PARAM_OP_GET || req->op == SMA_PARAM_OP_SET) && w->err != PRM_E_UNKNOWN_KEY) {
        FZ_CHECK(s_bits(rsp->value) == s_bits(live->v[req->key]),
                 "answered value is not the value in force");
    }
    s_check_rows(live);
}

prm_err_t fz_param_request(fz_params_t *s, const sma_param_req_msg_t *req)
{
    static fz_params_t before;
    static fz_param_want_t want;
    memcpy(&before, s, sizeof before);
    fz_param_expect(&s->live, s->cb.slot[atomic_load(&s->cb.active)].rate_hz, req, &want);
    sma_param_rsp_msg_t rsp;
    memset(&rsp, 0xA5, sizeof rsp);
    svc_param_handle(req, &s->live, &s->cb, &rsp);
    fz_param_verify(&want, req, &before, &s->live, &s->cb, &rsp);
    return want.err;
}
