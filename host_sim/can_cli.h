/* sma_sim run's CAN options, kept out of main.c:
 *   --candump FILE   write every frame the virtual board would send, in
 *                    candump -l's log format ("-" = stdout), stamped with
 *                    the start's epoch time plus the simulated time
 *   --candump-start EPOCH   the stamp of simulated time 0, epoch seconds
 *                    with up to 6 decimals (default: the wall clock when
 *                    the run starts, as a live candump -l would stamp it;
 *                    a fixed start makes the log reproducible)
 *   --can IFACE      stream on a SocketCAN interface, paced to real time,
 *                    and answer command frames
 *   --node N         node id 0..31 (default: the board's can.node, 1 unless
 *                    its --flash record or a --set says otherwise)
 *   --serial N       the virtual board's serial number, from which its
 *                    96-bit UID is made (hal_id_sim.h; default: the node)
 *   --can-mode fd|classic   CAN FD (default: full-rate tlm_fd) or classic
 *                    (decimated 8-byte streams, up to 1 kHz)
 *   --stream NAME=DIV[,NAME=DIV...]   stream dividers from the first tick
 *                    (as stream_rate frames would set them; 0 = off), e.g.
 *                    tlm_fd=0,tlm_raw=1 for the replay stream (svc_rawtx.h)
 */
#ifndef CAN_CLI_H
#define CAN_CLI_H

#include "can_dump.h"
#include "can_sock.h"
#include "sim.h"

typedef struct {
    const char *candump;
    int64_t candump_start_us;
    int candump_start_set;
    const char *iface;
    long node;
    int classic;
    int node_set;
    uint32_t serial;       /* --serial */
    int serial_set;
    const char *streams;   /* --stream, checked by can_cli_open */
    uint16_t stream_div[SMA_STREAM__COUNT];
    uint8_t stream_given[SMA_STREAM__COUNT];
    int streams_applied;
    uint32_t tare_refused_seen; /* refusals already told on stderr */
    can_dump_t dump;
    can_sock_t sock;
    int dump_open, sock_open;
} can_cli_t;

/* One option a with value v: 1 consumed, 0 not a CAN option, -1 bad value
 * (one line on stderr). The struct must start zeroed. */
int can_cli_opt(can_cli_t *c, const char *a, const char *v);

/* Before the run: open the outputs asked for and tell the run which board
 * it is (node, FD or classic, whether a live bus drives it) and where its
 * frames go (su->after_pass). 0, or -1 (one line on stderr). */
int can_cli_open(can_cli_t *c, sim_setup_t *su);

/* Whether any CAN output is open. */
int can_cli_active(const can_cli_t *c);

/* sim_sink_fn: per tick, pace to real time (--can) and deliver every
 * received frame to the simulated controller, which the board service's
 * pass after this tick takes (hal_can_sim.h). */
void can_cli_sink(void *ctx, const sim_tick_t *tk);

/* sim_setup_t.after_pass: the frames the pass sent, to the candump log
 * and the socket, stamped with the tick's time. */
void can_cli_after_pass(void *ctx, const sim_tick_t *tk);

/* After the run: 0, or -1 if writing failed (one line on stderr). */
int can_cli_close(can_cli_t *c);

#endif
