/* host_sim's SocketCAN link (sma_sim run --can IFACE): raw CAN socket,
 * classic or FD frames, telemetry paced to real time, commands polled
 * without blocking. Linux only; on a kernel without CAN support
 * can_sock_open fails with a message saying so. */
#ifndef CAN_SOCK_H
#define CAN_SOCK_H

#include <stddef.h>

#include "sim.h"
#include "svc_stream.h"

typedef struct {
    int fd;                /* socket, -1 = closed */
    int canfd;             /* FD frames enabled */
    double t0_wall;        /* CLOCK_MONOTONIC at the first tick */
    long sent, dropped;    /* frames sent / refused by the socket (buffer full) */
    long rx_ok, rx_refused;
    int started;
} can_sock_t;

/* Open and bind a raw socket on iface; fd: request CAN FD frames.
 * Returns 0, or -1 with one line in err. */
int can_sock_open(can_sock_t *c, const char *iface, unsigned node, int fd,
                  char *err, size_t errlen);

/* Send one frame (non-blocking); 0, or -1 if the socket refused it. */
int can_sock_send(can_sock_t *c, const svc_frame_t *f);

/* Receive one frame if any is waiting: 1 got one, 0 none, -1 error. */
int can_sock_recv(can_sock_t *c, svc_frame_t *f);

/* Wait until simulated time t_s is due in real time (the first call sets
 * the origin). */
void can_sock_pace(can_sock_t *c, double t_s);


void can_sock_close(can_sock_t *c);

#endif
