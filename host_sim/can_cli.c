/* sma_sim run's CAN options; see can_cli.h. */
#include "can_cli.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

int can_cli_open(can_cli_t *c, const sim_setup_t *su)
{
    const unsigned node = c->node_set ? (unsigned)c->node : 1U;
    const double rate = (double)su->ctl.v[CTL_P_RATE];
    if (c->iface != NULL) {
        char err[256];
        if (can_sock_open(&c->sock, c->iface, node, !c->classic, rate, err, sizeof err) != 0) {
            fprintf(stderr, "error: %s\n", err);
            return -1;
        }
        c->sock_open = 1;
    }
    if (c->candump != NULL) {
        if (can_dump_open(&c->dump, c->candump, c->iface != NULL ? c->iface : "can0", node,
                          !c->classic, rate) != 0) {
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
    return 0;
}

int can_cli_active(const can_cli_t *c)
{
    return c->dump_open || c->sock_open;
}

void can_cli_sink(void *ctx, const sim_tick_t *tk)
{
    can_cli_t *c = ctx;
    if (c->dump_open) {
        can_dump_sink(&c->dump, tk);
    }
    if (c->sock_open) {
        can_sock_sink(&c->sock, tk);
    }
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
