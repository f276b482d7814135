/* The board's command path, main-loop side: every frame that passed
 * svc_rx_decode becomes a change of what the next control tick gets (mode,
 * reference, supervisor requests, keepalives, parameters, the waveform
 * program, stream rates). The firmware's main loop and host_sim's virtual
 * board run this same code. Pure C11, no heap, no I/O.
 *
 * What a frame may change, and when:
 *   set_mode, setpoint    the next tick (setpoint also stops the generator)
 *   waveform              a program, published whole at its end segment
 *   command ARM/DISARM/CLEAR_FAULTS/ESTOP
 *                         one supervisor request per tick, in arrival
 *                         order (ESTOP jumps the queue and is never
 *                         dropped); a full queue answers BUSY
 *   command KEEPALIVE     the next tick (sup.keepalive_s)
 *   param_req             validated and compiled (svc_param_handle), then
 *                         published through the configuration double buffer
 *   stream_rate           the streamer's divider
 *   TARE, param SAVE, config_req
 *                         flagged for the application (they need sensors
 *                         over many ticks or storage); answered by it when
 *                         done (TARE: svc_cmd_tare_feed collects the
 *                         load-cell codes of SVC_TARE_TICKS ticks, the
 *                         application runs cal_tare and publishes the
 *                         result, then svc_cmd_answer_tare)
 *   command IDENTIFY (node-addressed or broadcast)
 *                         flagged; the application answers with
 *                         svc_cmd_answer_identify's three frames (no ACK:
 *                         they are the answer)
 *   capture_cfg, CAPTURE_ARM, CAPTURE_READ
 *                         the capture buffer (svc_capture.h) the
 *                         application attached (b->cap); refused (STATE)
 *                         without one
 * A refused frame (wrong length, unknown id, out-of-range value, wrong
 * state) changes nothing, is answered with its reason and counted.
 */
#ifndef SVC_CMD_H
#define SVC_CMD_H

#include <stddef.h>
#include <stdint.h>

#include "ctl_cfgbuf.h"
#include "ctl_compiler.h"
#include "ctl_step.h"
#include "ctl_sweep.h"
#include "ctl_wave.h"
#include "svc_capture.h"
#include "svc_stream.h"

#define SVC_CMD_REQ_QUEUE 4U


/* Work the application finishes (bits of svc_cmd_t.pending). */
#define SVC_CMD_PEND_SAVE 0x01U
#define SVC_CMD_PEND_TARE 0x02U
#define SVC_CMD_PEND_CONFIG 0x04U
#define SVC_CMD_PEND_IDENT 0x08U

/* The board's identity, as the answer to IDENTIFY carries it (svc_init
 * reads it once at boot: the HAL's UID and build id, the build's version). */
typedef struct {
    uint8_t ver[3];            /* major, minor, patch: the tree's VERSION */
    uint32_t build_id;         /* hal_build_id */
    uint32_t uid[3];           /* hal_uid: U_ID[31:0], [63:32], [95:64] */
} svc_ident_t;

/* Frames of the answer to IDENTIFY: identify, uid_lo, uid_hi. */
#define SVC_CMD_IDENT_FRAMES 3U

/* Ticks of load-cell codes a tare averages: 0.1 s at 5 kHz, twice
 * cal_proc.h's CAL_MIN_SAMPLES many times over (the mean of 500 codes with
 * 10 codes of noise is good to 0.45 code = 0.12 mN). */
#define SVC_TARE_TICKS 500U

/* TARE's sample buffer (main loop; 2 kB). */
typedef struct {
    uint16_t code[2][SVC_TARE_TICKS];
    uint16_t n;
} svc_tare_buf_t;

typedef struct {
    uint8_t node;
    uint32_t rate_hz;
    ctl_cmd_t cmd;             /* what the next tick is handed */
    ctl_params_t live;         /* the parameter set in force */
    ctl_cfgbuf_t *cfgbuf;      /* the only way parameters reach the tick */
    ctl_wave_t wave;           /* the generator's program (tick plays it) */
    ctl_sweep_t sweep;         /* the frequency-response sweep (tick plays it) */
    svc_streamer_t st;
    uint8_t mode_set;          /* the bus has set the mode */
    uint8_t ref_set;           /* the bus has set the reference */
    uint8_t req_q[SVC_CMD_REQ_QUEUE];
    uint8_t req_n;
    uint8_t pending;           /* SVC_CMD_PEND_* */
    uint8_t pend_key;          /* the SAVE request's key, for its answer */
    uint8_t pend_hash8;        /* its key_hash's low byte, echoed (param_rsp key_hash8) */
    uint8_t pend_cfg_op;       /* the config_req's op (sma_cfg_op_t) */
    uint8_t uncal;             /* no stored calibration: SUP_LINK_UNCAL */
    svc_capture_t *cap;        /* the capture buffer, NULL = none (CAPTURE_* refused) */
    uint32_t rx_ok;            /* frames obeyed */
    uint32_t rx_refused;       /* frames refused (answered with the reason) */
    uint32_t rx_ignored;       /* frames not for this board */
} svc_cmd_t;

/* The board's command state for node, on a bus with (fd = 1) or without CAN
 * FD, with the parameter set p already published in cb. */
void svc_cmd_init(svc_cmd_t *b, uint8_t node, uint8_t fd, uint32_t rate_hz,
                    const ctl_params_t *p, ctl_cfgbuf_t *cb);

/* One received frame. Writes the answer (ACK or PARAM_RSP) to *out and
 * returns 1, or returns 0 when nothing is to be sent (not for us, a
 * broadcast, or a request the application answers). */
int svc_cmd_rx(svc_cmd_t *b, const svc_frame_t *in, svc_frame_t *out);

/* Queue a supervisor request (sup_req_t), as a command frame would: 0
 * (SMA_PROTO_ERR_OK) queued, or BUSY. An e-stop goes first and, with the
 * queue full, replaces the newest request: it is never dropped. */
sma_proto_err_t svc_cmd_request(svc_cmd_t *b, uint8_t req);

/* Before each control tick: hand the next queued request to the tick. */
void svc_cmd_pre_tick(svc_cmd_t *b);

/* In the tick, before the control step: the reference of the generator or
 * the sweep, if one plays. Returns 1 when it wrote *ref_q22 this tick, 0
 * when the reference is untouched.
 * Inline: the tick's call cost more than the two idle checks, one load and
 * one compare each (docs/firmware.md, "ISR cost"). The generator
 * runs first and the sweep's reference goes over its (the bus lets only
 * one of them play, but a publish of one and the stop of the other are two
 * main-loop steps a tick can fall between); the sweep's check is made
 * before the generator's so that, when the sweep is idle, nothing is left
 * to do after the generator's call (no pointer kept across it). Neither
 * touches the other's state, and the main loop cannot publish during the
 * tick, so the order of the two loads changes nothing. The sweep's point is
 * not wanted here (NULL). */
static inline uint8_t isr_svc_cmd_ref_q22(svc_cmd_t *b, int32_t *ref_q22)
{
    uint8_t r;
    const unsigned sweep_pub = ctl_sync_load_acquire(&b->sweep.published);
    if (CTL_UNLIKELY(sweep_pub != b->sweep.seen)) {
        const uint8_t wave = isr_ctl_wave_step(&b->wave, ref_q22);
        const uint8_t sweep = isr_ctl_sweep_run(&b->sweep, sweep_pub, ref_q22, NULL);
        r = ((wave != 0U) || (sweep != (uint8_t)CTL_SWEEP_IDLE)) ? 1U : 0U;
    } else {
        r = isr_ctl_wave_step(&b->wave, ref_q22);
    }
    return r;
}

/* The application's answer to a pending SAVE (err: prm_err_t; PRM_OK when
 * the request was carried out; its result is in config_rsp's status). */
void svc_cmd_answer_save(svc_cmd_t *b, uint8_t err, svc_frame_t *out);

/* TARE pending: one tick's load-cell codes (lc[0] left, lc[1] right).
 * Returns 1 when SVC_TARE_TICKS ticks are in buf (the application then
 * runs cal_tare on them and answers), else 0. */
int svc_cmd_tare_feed(svc_cmd_t *b, svc_tare_buf_t *buf, const uint16_t lc[2]);

/* The application's answer to a pending TARE: an ACK for the command
 * frame with err (sma_proto_err_t: OK, STATE when the board is armed or
 * running, RANGE when cal_tare refused the samples) and detail (RANGE:
 * cal_err_t << 8 | load-cell channel). Clears the pending flag. */
void svc_cmd_answer_tare(svc_cmd_t *b, uint8_t err, uint16_t detail, svc_frame_t *out);

/* The application's answer to a pending config_req. */
void svc_cmd_answer_config(svc_cmd_t *b, const sma_config_rsp_msg_t *rsp, svc_frame_t *out);

/* The answer to a pending IDENTIFY: the frames identify (version, protocol
 * version, build id), uid_lo and uid_hi into out[0..2], in the order they
 * are to be sent. Clears the pending flag; returns SVC_CMD_IDENT_FRAMES. */
int svc_cmd_answer_identify(svc_cmd_t *b, const svc_ident_t *id, svc_frame_t *out);

/* What the tick is handed, link flags included (SUP_LINK_UNCAL). */
void svc_cmd_link(const svc_cmd_t *b, ctl_cmd_t *cmd);

#endif
