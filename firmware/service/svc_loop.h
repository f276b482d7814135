/* The board service: everything the main loop does between two control
 * ticks, written once. The firmware's main loop (firmware/app/main.c) and
 * host_sim's virtual board (host_sim/sim.c) call it, each over its own HAL
 * port (hal/stm32g4, hal/sim) and the same tick wrapper (isr_app_tick,
 * firmware/app/app_tick.h). Per pass (docs/architecture.md, "Board
 * service"):
 *   svc_service:
 *     - the TX queue into the controller, in order;
 *     - the tick's watch (docs/safety.md "Tick stall");
 *     - every telemetry record the tick posted: the streamer's frames for
 *       that tick (heartbeat, status, tlm_fd or the classic streams), the
 *       replay stream and its keyframes (svc_rawtx.h), the capture
 *       buffer's sample and its paced readout, a TARE's load-cell codes;
 *     - every received frame through svc_cmd_rx, its answer sent;
 *     - a pending IDENTIFY's three frames (svc_cmd_answer_identify);
 *     - param SAVE and config_req on the configuration store (cfg_store.h);
 *   svc_publish:
 *     - one queued supervisor request per pass that drained a record;
 *     - the command with its link flags (bus-off, uncalibrated) published
 *       to the tick when it changed (app_set_cmd); a bus-off controller is
 *       told to recover.
 * A TX queue that is full drops the frame and counts it (status
 * tlm_dropped); telemetry never takes the last SVC_TXQ_RESERVE places.
 * No heap, no stdio; the state is the caller's svc_t. */
#ifndef SVC_LOOP_H
#define SVC_LOOP_H

#include <stdint.h>

#include "app_tick.h"
#include "cfg_store.h"
#include "hal_can.h"
#include "svc_capture.h"
#include "svc_rawtx.h"
#include "svc_cmd.h"
#include "svc_tare.h"

/* Frames waiting for the controller's TX buffers: the main loop drains
 * the ring in bursts after a long piece of work (a SAVE stalls it for up to
 * 45 ms on the board), and one burst of records is several frames at once
 * (tlm_fd every 2 records, tlm_raw every 3, a keyframe part every 2).
 * 32 frames hold 6 ms of the replay stream's worst case. */
#define SVC_TXQ_LEN 32U
/* The queue's last places are for the board's own voice: heartbeat,
 * status and answers. Telemetry (the tlm_* streams, the replay stream, a
 * capture's readout) may fill only the rest, so a stream faster than the
 * bus (full-rate tlm_fd at 20 kHz needs 1.8 s of bus a second) loses its
 * own frames, counted in status tlm_dropped, and never the status frame
 * that reports the loss. */
#define SVC_TXQ_RESERVE 4U
/* The tick stopped: no record for this long (ADC or timer stopped, so no
 * interrupt runs the supervisor) takes the heaters off from the main loop:
 * 25 ticks at 5 kHz. */
#define SVC_TICK_STALL_MS 5U
#define SVC_STALL_HB_MS 100U /* heartbeat period while stalled (the stream's 10 Hz) */

/* What bring-up hands the service: the board's node and bus, its store
 * and what boot found in it. */
typedef struct {
    uint8_t node;            /* 0..SMA_NODE_MAX */
    hal_can_mode_t can_mode;
    uint32_t rate_hz;        /* the running tick rate */
    const ctl_params_t *params; /* the set app_init published */
    cfg_store_t store;       /* the two configuration pages */
    cfg_info_t info;         /* what cfg_load found at boot */
    uint8_t uncal;           /* no stored calibration: SUP_LINK_UNCAL */
} svc_boot_t;

typedef struct {
    svc_cmd_t cmd;           /* the command path (svc_cmd.h) */
    svc_capture_t cap;       /* 64 kB (svc_capture.h) */
    svc_tare_buf_t tare;
    svc_ident_t ident;       /* what IDENTIFY answers (read at svc_init) */
    cal_tare_refusal_t tare_why; /* the last refused TARE, for a host's log */
    uint32_t tare_refused;   /* TAREs refused by cal_tare so far */
    /* The replay stream and its keyframe copy of the core's state. */
    svc_rawtx_t rtx;
    ctl_core_t key_state;
    uint8_t raw_on;
    /* Configuration store and what it holds. */
    cfg_store_t store;
    cfg_info_t info;
    uint8_t uncal;
    uint8_t cfg_status;      /* sma_cfg_status_t of the last save or load */
    hal_can_mode_t can_mode;
    /* TX queue (head - tail frames waiting). */
    hal_can_frame_t txq[SVC_TXQ_LEN];
    uint32_t txq_head, txq_tail;
    uint32_t tx_full;        /* frames the TX queue could not take */
    /* Frame buffers, here rather than on the main loop's stack: the stack
     * budget (fw_report: main + exception frame + ISR <= 4 kB) has no room
     * for eight 72-byte frames. */
    svc_frame_t fr[SVC_STREAM_MAX_FRAMES];
    svc_frame_t raw_fr[SVC_RAWTX_MAX_FRAMES];
    svc_frame_t in, out;
    hal_can_frame_t hw;
    app_tlm_t rec;           /* the record being handled */
    /* Publication: the command the tick runs, records drained since. */
    ctl_cmd_t pub;
    uint32_t drained;
    uint8_t sup_state;       /* of the last record */
    /* Tick-stall watch: the ISR's progress (ring head + records dropped)
     * when it last moved, the cycle counter then. */
    uint32_t tick_seen, tick_seen_at;
    uint8_t stalled;
    uint32_t stall_hb_at;
} svc_t;

/* After app_init: the command path, capture buffer, replay stream and
 * store, attached to the tick (app_attach_bus), the first command
 * published (mode off). */
void svc_init(svc_t *s, const svc_boot_t *b);

/* The first half of a pass: TX, the watch, the records, RX, the store. */
void svc_service(svc_t *s);

/* The second half: the request, the link flags, the publication. */
void svc_publish(svc_t *s);

/* Drain the ring without acting on the records, counted as drained (a
 * queued request still goes on at the next svc_publish): the ticks of
 * host_sim's settle time, before the board's log begins. */
void svc_discard(svc_t *s);

/* One whole pass of the main loop. */
static inline void svc_poll(svc_t *s)
{
    svc_service(s);
    svc_publish(s);
}

/* A protocol frame as the controller's (brs: bit-rate switch, FD only),
 * and back. */
void svc_frame_to_hal(const svc_frame_t *f, uint8_t brs, hal_can_frame_t *h);
void svc_frame_from_hal(const hal_can_frame_t *h, svc_frame_t *f);

/* Queue one frame: 0, or -1 when the queue (for telemetry: its share) is
 * full (dropped and counted). */
int svc_send(svc_t *s, const svc_frame_t *f);

#endif
