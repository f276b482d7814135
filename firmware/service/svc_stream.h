/* Telemetry streaming and command decoding on top of the generated frame
 * layouts (sma_proto.h): what a board (the firmware, or host_sim acting as
 * one) sends each control tick, and the checks every received frame goes
 * through before it may change anything. Pure C11, no heap, no I/O.
 */
#ifndef SVC_STREAM_H
#define SVC_STREAM_H

#include <stdint.h>

#include "ctl_cfgbuf.h"
#include "ctl_params.h"
#include "ctl_step.h"
#include "sma_proto.h"

/* One CAN frame (classic or FD), independent of any driver. */
typedef struct {
    uint32_t id;     /* 11-bit standard identifier */
    uint8_t len;     /* bytes */
    uint8_t fd;      /* FD format (BRS when the bus runs a fast data phase) */
    uint8_t data[64];
} svc_frame_t;

/* Board-level status the heartbeat carries (not in the tick snapshot). */
typedef struct {
    uint8_t state;        /* sma_state_t */
    uint8_t fault;        /* latched sma_fault_t (0 = none) */
    uint32_t uptime_cs;   /* centiseconds since boot */
    uint8_t isr_load_hp;  /* control ISR load in half percent */
    /* For the STATUS stream (1 Hz): the board's receive counters
     * (svc_cmd_t) and telemetry records lost between tick and main loop. */
    uint32_t rx_ok, rx_refused, rx_ignored, tlm_dropped;
} svc_status_t;

#define SVC_STREAM_MAX_FRAMES 6

typedef struct {
    uint8_t node;
    uint8_t fd;                      /* bus allows CAN FD frames */
    uint16_t div[SMA_STREAM__COUNT]; /* ticks between frames, 0 = off */
    uint16_t cnt[SMA_STREAM__COUNT]; /* ticks since the last frame */
    uint16_t seq[SMA_STREAM__COUNT]; /* next sequence number */
    sma_tlm_fd_msg_t batch;          /* FD frame being filled */
    uint8_t nbatch;                  /* ticks in batch */
} svc_streamer_t;

/* FNV-1a (the configuration store's key hash, cfg_key_hash) of a key
 * name, xor-folded to 16 bits: param_req's key_hash. Kept here so the
 * protocol layer does not depend on the configuration store. */
uint16_t svc_key_hash16(const char *key);

/* Defaults for a control rate: heartbeat at 10 Hz, status at 1 Hz; on FD every tick in
 * tlm_fd; on classic CAN the three 8-byte streams at up to 1 kHz. */
void svc_streamer_init(svc_streamer_t *st, uint8_t node, uint8_t fd, uint32_t rate_hz);

/* Set one stream's divider (0 = off). Returns OK, or ENUM for a stream the
 * bus cannot carry (tlm_fd, tlm_raw on classic CAN), RANGE for a TLM_RAW
 * divider other than 0 or 1 (svc_rawtx.h), and then changes nothing.
 * TLM_RAW's frames come from svc_rawtx_tick, which the application calls
 * while div[SMA_STREAM_TLM_RAW] is 1. */
sma_proto_err_t svc_streamer_set_div(svc_streamer_t *st, uint8_t stream, uint16_t div);

/* One control tick: the frames to send now (at most SVC_STREAM_MAX_FRAMES).
 * bs may be NULL (heartbeat then reports the snapshot's fault only, status
 * zero counters). */
int svc_stream_tick(svc_streamer_t *st, const tlm_snapshot_t *t,
                    const svc_status_t *bs, svc_frame_t *out);

/* Snapshot -> one tlm_fd sample, with rounding and saturation. */
void svc_tlm_fd_sample(const tlm_snapshot_t *t, sma_tlm_fd_sample_t *s);

/* A received frame, checked: every command the board obeys. */
typedef struct {
    sma_msg_t msg;
    union {
        sma_bcast_msg_t bcast;
        sma_command_msg_t command;
        sma_set_mode_msg_t set_mode;
        sma_setpoint_msg_t setpoint;
        sma_waveform_msg_t waveform;
        sma_param_req_msg_t param_req;
        sma_stream_rate_msg_t stream_rate;
        sma_config_req_msg_t config_req;
        sma_capture_cfg_msg_t capture_cfg;
        sma_sweep_msg_t sweep;
    } u;
} svc_rx_t;

typedef enum {
    SVC_RX_IGNORE = 0,   /* not for this node, or a board -> laptop frame */
    SVC_RX_OK = 1,       /* *rx holds a valid command */
    SVC_RX_REFUSED = 2   /* malformed: *ack says why; nothing may change */
} svc_rx_result_t;

/* Classify and check a received frame for this node. On SVC_RX_REFUSED
 * *ack is filled (the board sends it); on SVC_RX_OK *ack is an OK answer. */
svc_rx_result_t svc_rx_decode(uint8_t node, const svc_frame_t *f, svc_rx_t *rx,
                              sma_ack_msg_t *ack);

/* Frame builders. */
void svc_frame_ack(uint8_t node, const sma_ack_msg_t *a, svc_frame_t *f);

/* A parameter request, validated exactly like host_sim's --set. First the
 * key: an index outside the table, or a key_hash that is not
 * svc_key_hash16 of the table's name at that index (the laptop holds another
 * firmware's table), is UNKNOWN_KEY and changes nothing. Then the value
 * by the table row (ctl_params_set), then the whole set with it compiled
 * (ctl_cfgbuf_apply). On any error live and the published configuration
 * are unchanged and rsp->err is the prm_err_t code. SAVE and LOAD_DEFAULTS
 * are answered by the application (they need storage); here LOAD_DEFAULTS
 * applies the defaults and SAVE answers OK without storing. */
void svc_param_handle(const sma_param_req_msg_t *req, ctl_params_t *live,
                      ctl_cfgbuf_t *cb, sma_param_rsp_msg_t *rsp);
void svc_frame_param_rsp(uint8_t node, const sma_param_rsp_msg_t *r, svc_frame_t *f);

#endif
