/* The replay stream (stream TLM_RAW, CAN FD only), board side: instead of
 * the controller's signals, the inputs that determine them. Every signal
 * of the tick snapshot is a function of the tick's raw samples, the command
 * it was handed, the parameter set in force and the core's state; the core
 * is the same object code on the board and on the laptop (bit-identical:
 * tools/qemu), so the laptop reruns it (host_sim's `sma_sim replay`) and
 * gets every signal of every tick exactly, in 28.65 % of a 1/5 Mbit/s bus
 * where tlm_fd needs 42.5 % (docs/protocol.md "Replay stream").
 *
 * On the bus:
 *   tlm_raw       every tick's raw samples, reference and parameter-set
 *                 generation, 3 ticks per 64-byte frame
 *   replay_cmd    the command from a given tick on, when it changes (the
 *                 reference excepted; a keepalive alone is a bit of the
 *                 tick's sample)
 *   replay_blob   a keyframe (the core's whole state before a tick, with
 *                 the parameter set and the command of that tick) or a
 *                 new parameter set, in 60-byte parts, one every
 *                 SVC_RAWTX_PART_PACE ticks
 * The board's application takes a keyframe when the stream starts and
 * about once a second (a laptop joins, or resynchronises after a lost
 * frame, at the next one). Pure C11, no heap, no I/O; the main loop's side
 * (host_sim's CAN sink and firmware/app/main.c call it).
 */
#ifndef SVC_RAWTX_H
#define SVC_RAWTX_H

#include <stdint.h>

#include "ctl_tick.h"
#include "svc_stream.h"

/* Blob header (little-endian), then the payload:
 *   0  u16 magic SVC_RAWTX_MAGIC      2 u8 version     3 u8 kind (sma_blob_kind_t)
 *   4  u16 sizeof(ctl_core_t) (0 in CONFIG)   6 u16 sizeof(ctl_params_t)
 *   8  u16 sizeof(ctl_cmd_t) (0 in CONFIG)     10 u8 low 8 bits of the cfg generation
 *   11 u8 0                            12 u32 KEYFRAME: the tick the state
 *                                             precedes; CONFIG: the whole generation
 *   16 u32 FNV-1a of the compiled ctl_cfg_t the board runs (svc_rawtx_cfg_hash)
 * KEYFRAME payload: ctl_core_t, ctl_params_t, ctl_cmd_t (the previous
 * tick's) bytes; CONFIG: ctl_params_t.
 * The parameter set travels as its values, not compiled: the laptop
 * compiles them itself (ctl_config_compile validates every value) and
 * refuses to go on unless its compiled set hashes like the board's, so the
 * core never runs on coefficients from the bus (bytes it cannot check
 * could overflow its arithmetic: docs/fuzzing.md). The state and the
 * command travel as bytes: both ends are the same core built for Cortex-M4
 * and for the host, whose layouts the QEMU harness proves equal (it hands
 * the host's structs to the target build as bytes); the sizes in the
 * header let the laptop refuse another build's layout. A layout change
 * that keeps the sizes must bump the version (the sizes alone would let
 * it through): ctl_pid_state_t's int32 derivative, sup_t's last codes as
 * three words and its rotated detection state (a tick counter, the
 * keepalive's stamp, the stuck check's count in one word) are such
 * layouts (version 5). Version 6: ctl_params_t has can.node (224 bytes; a
 * parameter set is 5 parts). */
#define SVC_RAWTX_MAGIC 0x4b53U /* "SK" */
#define SVC_RAWTX_VERSION 6U
#define SVC_RAWTX_HDR 20U
#define SVC_RAWTX_BLOB_MAX \
    (SVC_RAWTX_HDR + sizeof(ctl_core_t) + sizeof(ctl_params_t) + sizeof(ctl_cmd_t))
/* A part every other tick: with tlm_raw every third tick the FD bus stays
 * below one 64-byte frame (170 us at 1/5 Mbit/s) per 200 us tick while a
 * blob goes out, so the controller's three TX buffers never fill. */
#define SVC_RAWTX_PART_PACE 2U
#define SVC_RAWTX_MAX_FRAMES 3

/* What one tick hands the stream. */
typedef struct {
    uint32_t tick;            /* the tick's number (tlm_snapshot_t.tick) */
    const ctl_raw_t *raw;     /* its samples */
    const ctl_cmd_t *cmd;     /* the command it ran (the generator's reference in) */
    uint32_t cfg_gen;         /* generation of the parameter set it ran */
    /* The newest published parameter set, compiled and as values (the
     * live set it was compiled from): sent as a CONFIG blob when its
     * generation is not the last one sent. */
    const ctl_cfg_t *cfg_new;
    const ctl_params_t *params_new;
    uint32_t cfg_new_gen;
} svc_rawtx_tick_t;

typedef struct {
    uint8_t node;
    sma_tlm_raw_msg_t batch;
    uint8_t nbatch;
    uint16_t seq;
    ctl_cmd_t cmd_sent;   /* the last replay_cmd's command */
    uint8_t cmd_valid;
    uint32_t cfg_sent_gen;
    uint8_t cfg_valid;
    uint8_t blob[SVC_RAWTX_BLOB_MAX];
    uint16_t blob_len;    /* 0 = no blob being sent */
    uint8_t blob_id, part, nparts, kind, pace;
    uint32_t last_tick;   /* the last tick handed to svc_rawtx_tick */
    uint8_t have_tick;
    uint8_t want_key;     /* the laptop needs a keyframe to go on */
    uint32_t key_tick;    /* the tick the last keyframe preceded */
} svc_rawtx_t;

void svc_rawtx_init(svc_rawtx_t *t, uint8_t node);

/* The stream (re)starts: forget what the laptop was told, so the command
 * and the parameter set go out again. */
void svc_rawtx_restart(svc_rawtx_t *t);

/* Take a keyframe: the core's state before tick pre->ctl.tick, the
 * parameter set that tick runs and the command the tick before it ran
 * (that tick's own replay_cmd or keepalive bit then applies on top, as on
 * every tick). Copied now. Returns 0, or
 * -1 while another blob is still going out (the caller tries again on a
 * later tick). */
int svc_rawtx_keyframe(svc_rawtx_t *t, const ctl_core_t *pre, const ctl_cfg_t *cfg,
                       const ctl_params_t *params, uint32_t cfg_gen, const ctl_cmd_t *cmd);

/* FNV-1a (32 bits) of a compiled set's bytes: the laptop's check that its
 * own compile of the values is the set the board runs. */
uint32_t svc_rawtx_cfg_hash(const ctl_cfg_t *cfg);

/* The values as the board compiled them: the live set with ctl.rate_hz
 * the running rate (a new rate takes effect at boot, ctl_cfgbuf.h). */
void svc_rawtx_params_as_run(const ctl_params_t *live, const ctl_cfg_t *cfg, ctl_params_t *out);

/* No blob is going out: a keyframe taken now would be accepted. */
int svc_rawtx_idle(const svc_rawtx_t *t);

/* A keyframe is due at this tick: one is wanted (svc_rawtx_wants_key), or
 * rate_hz ticks (a second) have passed since the last one's tick. Signed:
 * on the board the record being drained may be older than that tick (the
 * main loop lags the ISR). */
int svc_rawtx_key_due(const svc_rawtx_t *t, uint32_t tick, uint32_t rate_hz);

/* The laptop cannot go on without a keyframe: the stream has just
 * started, ticks were missing (records the main loop lost), a frame of the
 * stream was not sent, or a blob was abandoned. The application takes one
 * as soon as it can (svc_rawtx_keyframe clears it). */
int svc_rawtx_wants_key(const svc_rawtx_t *t);

/* A frame svc_rawtx_tick returned could not be sent (TX queue full): the
 * stream skips a sequence number, so that the laptop sees a gap and
 * resynchronises at the next keyframe, and sends the command and the
 * parameter set again. */
void svc_rawtx_lost(svc_rawtx_t *t);

/* One tick: the frames to send now (at most SVC_RAWTX_MAX_FRAMES). A tick
 * that does not follow the last one (records lost between the ISR and the
 * main loop) ends the batch and counts as svc_rawtx_lost. */
int svc_rawtx_tick(svc_rawtx_t *t, const svc_rawtx_tick_t *in, svc_frame_t *out);

/* The command fields a replay_cmd carries are equal (the reference is not
 * one of them). */
int svc_rawtx_cmd_same(const ctl_cmd_t *a, const ctl_cmd_t *b);

#endif
