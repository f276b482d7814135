/* sma_sim run's CAN options; see can_cli.h. */
#include "can_cli.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cal_proc.h"
#include "svc_tare.h"
#include "sup_supervisor.h"


int can_cli_opt(can_cli_t *c, const char *a, const char *v)
{
    if (strcmp(a, "--candump") == 0) {
        c->candump = v;
        return 1;
    }
    if (strcmp(a, "--can") == 0) {
        c->iface = v;
        return 1;
    }
    if (strcmp(a, "--node") == 0) {
        char *end = NULL;
        errno = 0;
        const long n = strtol(v, &end, 10);
        if (end == v || *end != '\0' || errno != 0 || n < 0 || n > (long)SMA_NODE_MAX) {
            fprintf(stderr, "error: --node '%s': expected a whole number in [0, %u]\n", v,
                    (unsigned)SMA_NODE_MAX);
            return -1;
        }
        c->node = n;
        c->node_set = 1;
        return 1;
    }
    if (strcmp(a, "--stream") == 0) {
        c->streams = v;
        return 1;
    }
    if (strcmp(a, "--can-mode") == 0) {
        if (strcmp(v, "fd") == 0) {
            c->classic = 0;
        } else if (strcmp(v, "classic") == 0) {
            c->classic = 1;
        } else {
            fprintf(stderr, "error: --can-mode '%s': expected fd or classic\n", v);
            return -1;
        }
        return 1;
    }
    return 0;
}

/* --stream NAME=DIV,...: names as stream_rate's enum (lower case), each
 * divider checked by the streamer of the bus the run simulates. */
static int s_parse_streams(can_cli_t *c)
{
    static const char *const names[SMA_STREAM__COUNT] = {
        "tlm_force", "tlm_power", "tlm_pos", "tlm_fd", "heartbeat", "status", "tlm_raw"};
    sma_streamer_t probe;
    sma_streamer_init(&probe, 0U, c->classic ? 0U : 1U, 5000U);
    char buf[256];
    if (strlen(c->streams) >= sizeof buf) {
        fprintf(stderr, "error: --stream '%s': too long\n", c->streams);
        return -1;
    }
    strcpy(buf, c->streams);
    char *save = NULL;
    for (char *it = strtok_r(buf, ",", &save); it != NULL; it = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(it, '=');
        int k = -1;
        if (eq != NULL) {
            *eq = '\0';
            for (int i = 0; i < (int)SMA_STREAM__COUNT; ++i) {
                if (strcmp(it, names[i]) == 0) {
                    k = i;
                }
            }
        }
        char *end = NULL;
        const long d = (eq != NULL) ? strtol(eq + 1, &end, 10) : -1;
        if (k < 0 || end == eq + 1 || *end != '\0' || d < 0 || d > 65535) {
            fprintf(stderr, "error: --stream '%s': expected NAME=DIV with NAME one of "
                    "tlm_force, tlm_power, tlm_pos, tlm_fd, heartbeat, status, tlm_raw "
                    "and DIV in [0, 65535]\n", c->streams);
            return -1;
        }
        const sma_proto_err_t e = sma_streamer_set_div(&probe, (uint8_t)k, (uint16_t)d);
        if (e != SMA_PROTO_ERR_OK) {
            fprintf(stderr, "error: --stream %s=%ld: %s\n", names[k], d,
                    e == SMA_PROTO_ERR_ENUM ? "not on a classic CAN bus (--can-mode fd)"
                                            : "tlm_raw is 0 (off) or 1 (every tick)");
            return -1;
        }
        c->stream_div[k] = (uint16_t)d;
        c->stream_given[k] = 1U;
    }
    return 0;
}

int can_cli_open(can_cli_t *c, sim_setup_t *su)
{
    const unsigned node = c->node_set ? (unsigned)c->node : 1U;
    if (c->streams != NULL && c->candump == NULL && c->iface == NULL) {
        fprintf(stderr, "error: --stream sets what the board sends: give --candump FILE or --can IFACE\n");
        return -1;
    }
    if (c->streams != NULL && s_parse_streams(c) != 0) {
        return -1;
    }
    sma_rawtx_init(&c->rtx, (uint8_t)node);
    /* The board the run simulates: its node, its bus, and on a live bus
     * no virtual operator (sim.h). */
    su->node = (uint8_t)node;
    su->canfd = c->classic ? 0U : 1U;
    su->bus = c->iface != NULL ? 1U : 0U;
    if (c->iface != NULL) {
        char err[256];
        if (can_sock_open(&c->sock, c->iface, node, !c->classic, err, sizeof err) != 0) {
            fprintf(stderr, "error: %s\n", err);
            return -1;
        }
        c->sock_open = 1;
    }
    c->cap = calloc(1, sizeof *c->cap);
    if (c->cap == NULL) {
        fprintf(stderr, "error: no memory for the capture buffer\n");
        if (c->sock_open) {
            can_sock_close(&c->sock);
            c->sock_open = 0;
        }
        return -1;
    }
    sma_capture_init(c->cap);
    if (c->candump != NULL) {
        if (can_dump_open(&c->dump, c->candump, c->iface != NULL ? c->iface : "can0") != 0) {
            fprintf(stderr, "error: --candump %s: cannot write: %s\n", c->candump,
                    strerror(errno));
            if (c->sock_open) {
                can_sock_close(&c->sock);
                c->sock_open = 0;
            }
            free(c->cap);
            c->cap = NULL;
            return -1;
        }
        c->dump_open = 1;
    }
    return 0;
}

int can_cli_active(const can_cli_t *c)
{
    return c->dump_open || c->sock_open;
}

/* What the heartbeat and the status stream say beside the snapshot. */
static void s_status(const sim_tick_t *tk, sma_status_t *bs)
{
    const svc_cmd_t *b = tk->io;
    bs->rx_ok = b->rx_ok;
    bs->rx_refused = b->rx_refused;
    bs->rx_ignored = b->rx_ignored;
    bs->tlm_dropped = 0U; /* the simulation hands every tick to the sink */
    bs->state = tk->tlm->sup_state;
    bs->fault = tk->tlm->fault;
    const double cs = tk->t_s * 100.0;
    bs->uptime_cs = cs > 0.0 ? (uint32_t)fmod(floor(cs + 0.5), 16777216.0) : 0U;
    bs->isr_load_hp = 0U; /* not measured on the host */
}

static void s_emit(can_cli_t *c, double t_s, const sma_frame_t *fr, int n)
{
    if (c->dump_open) {
        can_dump_write(&c->dump, t_s, fr, n);
    }
    if (c->sock_open) {
        for (int i = 0; i < n; ++i) {
            (void)can_sock_send(&c->sock, &fr[i]);
        }
    }
}

/* The main loop's storage work for the bus (svc_cmd.h: SAVE and
 * config_req), against the --flash store. Refused while the board may heat:
 * on the board a page erase stalls the CPU for up to 40 ms. */
static void s_store_work(can_cli_t *c, svc_cmd_t *b, const sim_tick_t *tk)
{
    const uint8_t st = tk->tlm->sup_state;
    const int busy = st == SUP_ARMED || st == SUP_RUNNING;
    char err[512];
    sma_frame_t out;
    if ((b->pending & SVC_CMD_PEND_SAVE) != 0U) {
        if (busy) {
            c->cfg_status = SMA_CFG_STATUS_BUSY;
        } else if (c->store == NULL) {
            fprintf(stderr, "sma_sim: save refused: no configuration flash (run with --flash FILE)\n");
            c->cfg_status = SMA_CFG_STATUS_REFUSED;
        } else if (board_store_save(c->store, &b->live, err, sizeof err) == 0) {
            c->cfg_status = SMA_CFG_STATUS_OK;
            b->uncal = 0U;
        } else {
            fprintf(stderr, "sma_sim: %s\n", err);
            c->cfg_status = c->store->last == CFG_E_FLASH     ? SMA_CFG_STATUS_FLASH
                            : c->store->last == CFG_E_INVALID ? SMA_CFG_STATUS_INVALID
                                                              : SMA_CFG_STATUS_REFUSED;
        }
        svc_cmd_answer_save(b, (uint8_t)PRM_OK, &out);
        s_emit(c, tk->t_s, &out, 1);
    }
    if ((b->pending & SVC_CMD_PEND_CONFIG) != 0U) {
        if (b->pend_cfg_op == SMA_CFG_OP_LOAD) {
            ctl_params_t p;
            int bad = -1;
            if (busy) {
                c->cfg_status = SMA_CFG_STATUS_BUSY;
            } else if (c->store == NULL || board_store_load(c->store, &p, err, sizeof err) != 0) {
                fprintf(stderr, "sma_sim: %s\n", c->store == NULL ? "load refused: no configuration flash" : err);
                c->cfg_status = SMA_CFG_STATUS_REFUSED;
            } else if (ctl_cfgbuf_apply(b->cfgbuf, &p, &bad) != PRM_OK) {
                c->cfg_status = SMA_CFG_STATUS_INVALID;
            } else {
                b->live = p;
                b->uncal = 0U;
                c->cfg_status = SMA_CFG_STATUS_OK;
            }
        }
        sma_config_rsp_msg_t r;
        memset(&r, 0, sizeof r);
        r.op = b->pend_cfg_op;
        r.status = c->cfg_status;
        r.live_slot = SMA_CONFIG_RSP_LIVE_SLOT_NONE;
        r.layout = (uint8_t)CFG_LAYOUT_VERSION;
        if (c->store != NULL) {
            board_store_info_t info;
            board_store_info(c->store, &info);
            r.live_slot = info.live_slot >= 0 ? (uint8_t)info.live_slot : SMA_CONFIG_RSP_LIVE_SLOT_NONE;
            r.layout = (uint8_t)info.layout;
            r.calibrated = info.calibrated ? 1U : 0U;
            const unsigned mig = (unsigned)info.n_defaulted + info.n_unknown;
            r.migrated = (uint8_t)(mig > 127U ? 127U : mig);
            r.seq = info.seq;
        }
        svc_cmd_answer_config(b, &r, &out);
        s_emit(c, tk->t_s, &out, 1);
    }
}

/* TARE with the firmware's own steps (svc_tare.c); a refused sample
 * set is also told on stderr, with the limits it missed. */
static void s_tare_work(can_cli_t *c, svc_cmd_t *b, const sim_tick_t *tk)
{
    sma_frame_t out;
    const uint16_t lc[2] = {tk->raw->lc_code[0], tk->raw->lc_code[1]};
    cal_tare_refusal_t why;
    if (svc_tare_step(b, &c->tare, tk->tlm->sup_state, lc, &out, &why) == 0) {
        return;
    }
    if (why.valid != 0U) {
        fprintf(stderr, "sma_sim: tare refused: load cell %u: mean %.1f code, std %.2f code "
                "(limits: within %.0f of %.0f, std <= %g)\n", why.ch, why.st.mean, why.st.std,
                CAL_TARE_MAX_DEV_CODES, CAL_LC_MID_CODE, CAL_TARE_STD_CODES);
    }
    s_emit(c, tk->t_s, &out, 1);
}

/* The replay stream of this tick (sma_rawtx.h): its frames, then a
 * keyframe (the state before this tick, the command of the one before)
 * when one is due; a keyframe that finds a blob still going out is taken
 * on a later tick. This runs before the bus's frames are handled
 * (can_cli_sink): the live values are still those of the set this tick
 * ran (tk->cfg), which the keyframe pairs them with. */
static void s_raw_stream(can_cli_t *c, svc_cmd_t *b, const sim_tick_t *tk)
{
    const int on = b->st.div[SMA_STREAM_TLM_RAW] != 0U;
    if (on && !c->raw_on) {
        sma_rawtx_restart(&c->rtx); /* and a keyframe as soon as it can */
    }
    c->raw_on = on;
    if (on) {
        sma_frame_t fr[SMA_RAWTX_MAX_FRAMES];
        uint32_t gen;
        const ctl_cfg_t *cfg = isr_ctl_cfgbuf_current_gen(b->cfgbuf, &gen);
        const sma_rawtx_tick_t in = {tk->tlm->tick, tk->raw, tk->cmd, tk->cfg_gen, cfg, &b->live, gen};
        s_emit(c, tk->t_s, fr, sma_rawtx_tick(&c->rtx, &in, fr));
        if (c->have_prev && sma_rawtx_key_due(&c->rtx, tk->tlm->tick, b->rate_hz) != 0) {
            (void)sma_rawtx_keyframe(&c->rtx, &c->prev, tk->cfg, &b->live, tk->cfg_gen,
                                     &c->prev_cmd); /* busy: tried again next tick */
        }
    }
    c->prev = *tk->core;
    c->prev_cmd = *tk->cmd;
    c->have_prev = 1;
}

void can_cli_sink(void *ctx, const sim_tick_t *tk)
{
    can_cli_t *c = ctx;
    svc_cmd_t *b = tk->io;
    if (c->sock_open) {
        can_sock_pace(&c->sock, tk->t_s);
    }
    if (!c->streams_applied) {
        for (unsigned k = 0U; k < (unsigned)SMA_STREAM__COUNT; ++k) {
            if (c->stream_given[k]) {
                (void)sma_streamer_set_div(&b->st, (uint8_t)k, c->stream_div[k]); /* checked by can_cli_open */
            }
        }
        c->streams_applied = 1;
    }
    sma_frame_t fr[SMA_STREAM_MAX_FRAMES];
    sma_status_t bs;
    s_status(tk, &bs);
    s_emit(c, tk->t_s, fr, sma_stream_tick(&b->st, tk->tlm, &bs, fr));
    s_raw_stream(c, b, tk);
    /* The capture buffer records this tick and paces its readout. */
    b->cap = c->cap;
    if (c->cap != NULL) {
        sma_capture_tick(c->cap, tk->tlm);
        if (sma_capture_poll(c->cap, b->node, &fr[0]) == 1) {
            s_emit(c, tk->t_s, fr, 1);
        }
    }
    if (!c->sock_open) {
        return;
    }
    /* The main loop between two ticks: every waiting frame, answered. */
    sma_frame_t in;
    while (can_sock_recv(&c->sock, &in) == 1) {
        sma_frame_t out;
        if (svc_cmd_rx(b, &in, &out) == 1) {
            s_emit(c, tk->t_s, &out, 1);
        }
    }
    if ((b->pending & (SVC_CMD_PEND_SAVE | SVC_CMD_PEND_CONFIG)) != 0U) {
        s_store_work(c, b, tk);
    }
    if ((b->pending & SVC_CMD_PEND_TARE) != 0U) {
        s_tare_work(c, b, tk);
    }
    c->sock.rx_ok = (long)b->rx_ok;
    c->sock.rx_refused = (long)b->rx_refused;
}

int can_cli_close(can_cli_t *c)
{
    int rc = 0;
    free(c->cap);
    c->cap = NULL;
    if (c->dump_open) {
        c->dump_open = 0;
        if (can_dump_close(&c->dump) != 0) {
            fprintf(stderr, "error: writing %s failed\n", c->candump);
            rc = -1;
        }
    }
    if (c->sock_open) {
        c->sock_open = 0;
        if (c->sock.dropped > 0) {
            fprintf(stderr, "warning: --can %s: %ld of %ld frames refused by the socket\n",
                    c->iface, c->sock.dropped, c->sock.dropped + c->sock.sent);
        }
        can_sock_close(&c->sock);
    }
    return rc;
}
