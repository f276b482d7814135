/* SocketCAN link; see can_sock.h. */
#define _DEFAULT_SOURCE 1
#include "can_sock.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>

static double s_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

int can_sock_open(can_sock_t *c, const char *iface, unsigned node, int fd,
                  char *err, size_t errlen)
{
    memset(c, 0, sizeof *c);
    c->fd = -1;
    if (node > SMA_NODE_MAX) {
        snprintf(err, errlen, "--node %u: expected 0..%u", node, (unsigned)SMA_NODE_MAX);
        return -1;
    }
    const unsigned idx = if_nametoindex(iface);
    const int s = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK, CAN_RAW);
    if (s < 0) {
        snprintf(err, errlen, "--can %s: socket(AF_CAN): %s%s", iface, strerror(errno),
                 errno == EAFNOSUPPORT ? " (this kernel has no CAN support; "
                                         "modprobe can can-raw vcan)" : "");
        return -1;
    }
    if (idx == 0U) {
        snprintf(err, errlen, "--can %s: no such interface", iface);
        close(s);
        return -1;
    }
    if (fd) {
        const int on = 1;
        if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) != 0) {
            snprintf(err, errlen, "--can %s: CAN FD frames not supported: %s", iface,
                     strerror(errno));
            close(s);
            return -1;
        }
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)idx;
    if (bind(s, (const struct sockaddr *)&addr, sizeof addr) != 0) {
        snprintf(err, errlen, "--can %s: bind: %s", iface, strerror(errno));
        close(s);
        return -1;
    }
    c->fd = s;
    c->canfd = fd ? 1 : 0;
    return 0;
}

int can_sock_send(can_sock_t *c, const svc_frame_t *f)
{
    struct canfd_frame fr;
    memset(&fr, 0, sizeof fr);
    fr.can_id = f->id & CAN_SFF_MASK;
    fr.len = f->len;
    memcpy(fr.data, f->data, f->len);
    size_t n = CAN_MTU;
    if (f->fd) {
        if (!c->canfd) {
            return -1;
        }
        fr.flags = CANFD_BRS;
        n = CANFD_MTU;
    }
    const ssize_t w = write(c->fd, &fr, n);
    if (w != (ssize_t)n) {
        c->dropped++;
        return -1;
    }
    c->sent++;
    return 0;
}

int can_sock_recv(can_sock_t *c, svc_frame_t *f)
{
    struct canfd_frame fr;
    const ssize_t r = read(c->fd, &fr, sizeof fr);
    if (r < 0) {
        return (errno == EAGAIN || errno == EWOULDBLOCK) ? 0 : -1;
    }
    if (r != (ssize_t)CAN_MTU && r != (ssize_t)CANFD_MTU) {
        return -1;
    }
    if (fr.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) {
        return 0;   /* not ours: extended, remote or error frames */
    }
    f->id = fr.can_id & CAN_SFF_MASK;
    f->len = fr.len > 64U ? 64U : fr.len;
    f->fd = r == (ssize_t)CANFD_MTU ? 1U : 0U;
    memcpy(f->data, fr.data, f->len);
    return 1;
}

void can_sock_pace(can_sock_t *c, double t_s)
{
    if (!c->started) {
        c->t0_wall = s_now() - t_s;
        c->started = 1;
    }
    /* Sleep only when ahead by more than a millisecond. */
    const double ahead = c->t0_wall + t_s - s_now();
    if (ahead > 1e-3) {
        struct timespec ts;
        ts.tv_sec = (time_t)ahead;
        ts.tv_nsec = (long)((ahead - (double)ts.tv_sec) * 1e9);
        nanosleep(&ts, NULL);
    }
}

void can_sock_close(can_sock_t *c)
{
    if (c->fd >= 0) {
        close(c->fd);
    }
    c->fd = -1;
}
