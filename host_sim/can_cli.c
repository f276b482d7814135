/* sma_sim run's CAN options; see can_cli.h. */
#include "can_cli.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cal_proc.h"
#include "hal_can_sim.h"
#include "hal_id_sim.h"


int can_cli_opt(can_cli_t *c, const char *a, const char *v)
{
    if (strcmp(a, "--candump") == 0) {
        c->candump = v;
        return 1;
    }
    if (strcmp(a, "--candump-start") == 0) {
        if (can_dump_parse_start(v, &c->candump_start_us) != 0) {
            fprintf(stderr, "error: --candump-start '%s': expected epoch seconds with up to 6 "
                    "decimals in [0, %lld] (e.g. 1700000000.000000)\n", v,
                    (long long)CAN_DUMP_START_MAX_S);
            return -1;
        }
        c->candump_start_set = 1;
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
    if (strcmp(a, "--serial") == 0) {
        char *end = NULL;
        errno = 0;
        const unsigned long long n = strtoull(v, &end, 0);
        if (end == v || *end != '\0' || errno != 0 || v[0] == '-' || n > 0xFFFFFFFFULL) {
            fprintf(stderr, "error: --serial '%s': expected a whole number in [0, 4294967295]\n", v);
            return -1;
        }
        c->serial = (uint32_t)n;
        c->serial_set = 1;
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
    svc_streamer_t probe;
    svc_streamer_init(&probe, 0U, c->classic ? 0U : 1U, 5000U);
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
        const sma_proto_err_t e = svc_streamer_set_div(&probe, (uint8_t)k, (uint16_t)d);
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
    /* --node, else the board's own can.node: the stored set's (--flash),
     * the default (1) or a --set of it, as the firmware reads it at boot
     * (range-checked with the rest of the set by sim_setup_validate). */
    const unsigned node = c->node_set ? (unsigned)c->node : (unsigned)su->ctl.v[CTL_P_CAN_NODE];
    if (c->node_set) {
        su->ctl.v[CTL_P_CAN_NODE] = (float)node; /* the live set says where it answers */
    }
    /* The virtual board's UID (hal_id_sim.h): --serial, else the node it
     * boots at, so boards started at different nodes differ. */
    uint32_t uid[3];
    hal_id_sim_uid_of(c->serial_set ? c->serial : (uint32_t)node, uid);
    hal_id_sim_set_uid(uid);
    if (c->streams != NULL && c->candump == NULL && c->iface == NULL) {
        fprintf(stderr, "error: --stream sets what the board sends: give --candump FILE or --can IFACE\n");
        return -1;
    }
    if (c->candump_start_set && c->candump == NULL) {
        fprintf(stderr, "error: --candump-start stamps the candump log: give --candump FILE\n");
        return -1;
    }
    if (c->streams != NULL && s_parse_streams(c) != 0) {
        return -1;
    }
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
    if (c->candump != NULL) {
        const int64_t start = c->candump_start_set ? c->candump_start_us : can_dump_now_us();
        if (can_dump_open(&c->dump, c->candump, c->iface != NULL ? c->iface : "can0", start) != 0) {
            fprintf(stderr, "error: --candump %s: cannot write: %s\n", c->candump,
                    strerror(errno));
            if (c->sock_open) {
                can_sock_close(&c->sock);
                c->sock_open = 0;
            }
            return -1;
        }
        c->dump_open = 1;
    }
    su->after_pass = can_cli_after_pass;
    su->after_ctx = c;
    return 0;
}

int can_cli_active(const can_cli_t *c)
{
    return c->dump_open || c->sock_open;
}

void can_cli_sink(void *ctx, const sim_tick_t *tk)
{
    can_cli_t *c = ctx;
    svc_cmd_t *b = &tk->svc->cmd;
    if (c->sock_open) {
        can_sock_pace(&c->sock, tk->t_s);
    }
    if (!c->streams_applied) {
        for (unsigned k = 0U; k < (unsigned)SMA_STREAM__COUNT; ++k) {
            if (c->stream_given[k]) {
                (void)svc_streamer_set_div(&b->st, (uint8_t)k, c->stream_div[k]); /* checked by can_cli_open */
            }
        }
        c->streams_applied = 1;
    }
    if (!c->sock_open) {
        return;
    }
    /* Every waiting frame into the controller, for the pass after this tick. */
    svc_frame_t in;
    while (can_sock_recv(&c->sock, &in) == 1) {
        hal_can_frame_t h;
        svc_frame_to_hal(&in, (uint8_t)!c->classic, &h);
        (void)hal_can_sim_deliver(&h); /* a full queue counts the loss */
    }
}

void can_cli_after_pass(void *ctx, const sim_tick_t *tk)
{
    can_cli_t *c = ctx;
    hal_can_frame_t h;
    while (hal_can_sim_take(&h) == 1) {
        svc_frame_t f;
        svc_frame_from_hal(&h, &f);
        if (c->dump_open) {
            can_dump_write(&c->dump, tk->t_s, &f, 1);
        }
        if (c->sock_open) {
            (void)can_sock_send(&c->sock, &f);
        }
    }
    const svc_t *s = tk->svc;
    if (s->tare_refused != c->tare_refused_seen) {
        c->tare_refused_seen = s->tare_refused;
        const cal_tare_refusal_t *why = &s->tare_why;
        fprintf(stderr, "sma_sim: tare refused: load cell %u: mean %.1f code, std %.2f code "
                "(limits: within %.0f of %.0f, std <= %g)\n", why->ch, why->st.mean, why->st.std,
                CAL_TARE_MAX_DEV_CODES, CAL_LC_MID_CODE, CAL_TARE_STD_CODES);
    }
    c->sock.rx_ok = (long)s->cmd.rx_ok;
    c->sock.rx_refused = (long)s->cmd.rx_refused;
}

int can_cli_close(can_cli_t *c)
{
    int rc = 0;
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
