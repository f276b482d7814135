/* The board's capture buffer (classic CAN, where the bus cannot carry every
 * signal at the control rate): up to 4 signals of the tick snapshot recorded
 * at full rate (or every div-th tick) into RAM, with a trigger (immediate,
 * on a fault, on a signal crossing a level up or down) and a pre-trigger
 * share, then read out over the bus as a paced stream of capture_data
 * frames with sequence numbers (docs/protocol.md "Capture buffer"). A level
 * trigger watches the first signal.
 *
 * Who calls what: svc_capture_tick once per control tick with that tick's
 * snapshot (firmware: the main loop as it drains the telemetry ring, so
 * the ISR pays nothing; host_sim: its per-tick sink); it only writes one
 * sample and checks the trigger, O(signals). svc_capture_poll in the main
 * loop yields the frames to send, one capture_data frame every `pace`
 * ticks, so a readout never floods the bus nor stalls anything. The
 * buffer is frozen from DONE until the next ARM, so it can be read again
 * (a laptop that counted a sequence gap simply reads again).
 *
 * Size: SVC_CAP_WORDS 16-bit words shared by the signals: 32768 words =
 * 64 kB of the STM32G474's 96 kB SRAM (the firmware uses 12 kB without
 * it, see the size report): 6.5 s of one signal, 3.3 s of two, 2.2 s of
 * three at 5 kHz. Pure C11, no heap, no I/O.
 */
#ifndef SVC_CAPTURE_H
#define SVC_CAPTURE_H

#include <stdint.h>

#include "ctl_step.h"
#include "sma_proto.h"
#include "svc_stream.h"

#define SVC_CAP_WORDS 32768U
#define SVC_CAP_MAX_CH 3U
#define SVC_CAP_WORDS_PER_FRAME 3U

typedef struct {
    int16_t pool[SVC_CAP_WORDS];
    sma_capture_cfg_msg_t cfg;  /* the setup the next ARM uses */
    uint8_t sig[SVC_CAP_MAX_CH];
    uint8_t nch;
    uint8_t state;              /* sma_cap_state_t */
    uint8_t info_due;           /* a capture_info frame is to be sent */
    uint8_t prev_ok;            /* prev holds the last trigger sample */
    int16_t prev;
    uint32_t depth;             /* samples per signal */
    uint32_t pre;               /* samples kept before the trigger */
    uint32_t written;           /* samples written since ARM */
    uint32_t stop_at;           /* written count that ends the capture */
    uint32_t tick_last;         /* tick of the last sample written */
    uint32_t tick0;             /* tick of sample 0 (DONE) */
    uint16_t div_cnt;
    /* readout */
    uint32_t rd_frame, rd_frames;
    uint16_t pace_cnt;
} svc_capture_t;

/* Idle, with the default setup: FM_L, FM_R, F_REF at full rate,
 * immediate trigger, no pre-trigger, one readout frame every 2 ticks. */
void svc_capture_init(svc_capture_t *c);

/* capture_cfg: checked (at least one signal, NONE only at the end) and
 * kept for the next ARM. STATE while
 * armed or reading, ENUM for a bad signal list; nothing changes then. */
sma_proto_err_t svc_capture_config(svc_capture_t *c, const sma_capture_cfg_msg_t *m);

/* CAPTURE_ARM: start recording (discards a previous capture). STATE while
 * a readout runs. */
sma_proto_err_t svc_capture_arm(svc_capture_t *c);

/* CAPTURE_READ: start a readout of a finished capture (again, if one ran
 * already). STATE unless DONE. */
sma_proto_err_t svc_capture_read(svc_capture_t *c);

/* One control tick's snapshot. */
void svc_capture_tick(svc_capture_t *c, const tlm_snapshot_t *t);

/* Main loop, once per tick: 1 and *out when a frame is to be sent. */
int svc_capture_poll(svc_capture_t *c, uint8_t node, svc_frame_t *out);

/* One snapshot signal as the capture stores it (the scale of its tlm_fd
 * signal, saturated to 16 bits; R without a value: INT16_MIN). */
int16_t svc_capture_value(const tlm_snapshot_t *t, uint8_t sig);

#endif
