/* The replay stream, laptop side (svc_rawtx.h is the board's): frames of
 * stream TLM_RAW in, the board's tick snapshots out, computed by rerunning
 * the board's own core (isr_ctl_tick) on the inputs the frames carry.
 *
 * It starts at a keyframe (the core's state before a tick) and from there
 * runs every tick whose samples, command and parameter set it holds. A lost
 * tlm_raw frame (a gap in its sequence) stops the replay until the next
 * keyframe; samples wait in a queue while a keyframe or a parameter set
 * they need is still arriving in parts. Every later keyframe the replay
 * reaches is compared with its own state, byte for byte: a mismatch (which
 * would mean the laptop's core is not the board's) is counted and the
 * board's state is taken.
 */
#ifndef REPLAY_RX_H
#define REPLAY_RX_H

#include <stdint.h>

#include "svc_rawtx.h"

/* 1.6 s at 5 kHz: longer than the 1 s between keyframes. */
#define RRX_QUEUE 8192U
/* The replay's state before each of its last ticks, for the keyframes
 * that arrive after the replay has passed their tick (a keyframe takes
 * 11 parts x SVC_RAWTX_PART_PACE ticks to arrive). */
#define RRX_HIST 64U
#define RRX_KEYS 4U
#define RRX_CFGS 4U
#define RRX_CMDS 64U

typedef void (*rrx_emit_fn)(void *ctx, const tlm_snapshot_t *tlm, const ctl_out_t *out);

typedef struct {
    int64_t u;        /* tick, unwrapped from the frames' 16 bits */
    ctl_raw_t raw;
    int32_t ref_q22;
    uint8_t cfg_gen;
    uint8_t ka;       /* the keepalive count is one more than the tick before's */
} rrx_sample_t;

typedef struct {
    int64_t u;
    ctl_core_t st;
    ctl_cfg_t cfg;
    uint8_t cfg_gen;
    ctl_cmd_t cmd;
} rrx_key_t;

typedef struct {
    uint64_t frames;        /* frames of this node's replay stream */
    uint64_t ticks;         /* ticks replayed (snapshots emitted) */
    uint64_t unreplayed;    /* samples dropped: before the first keyframe or after a loss */
    uint64_t seq_gaps;      /* tlm_raw frames missing (sequence gaps) */
    uint64_t keys;          /* keyframes received whole */
    uint64_t keys_loaded;   /* keyframes the replay started from */
    uint64_t keys_checked;  /* keyframes compared with the replay's own state */
    uint64_t keys_mismatch; /* of those, not byte-identical */
    uint64_t cfgs;          /* parameter sets received whole */
    uint64_t sets_refused;  /* parameter values that do not compile here (sets and keyframes) */
    uint64_t keys_refused;  /* keyframes whose state the core could not have produced */
    uint64_t bad;           /* frames that do not decode, or a blob out of order */
} rrx_stats_t;

typedef struct {
    uint8_t node;
    rrx_emit_fn emit;
    void *ctx;
    /* blob being reassembled */
    uint8_t blob[SVC_RAWTX_BLOB_MAX + SMA_REPLAY_BLOB_NSAMPLES];
    int assembling;
    uint8_t blob_id, next_part, nparts, kind;
    /* tick unwrapping: the last tick seen, in the unwrapped count */
    int64_t last_u;
    int have_u;
    uint16_t next_seq;
    int have_seq;
    rrx_key_t key[RRX_KEYS];
    uint8_t key_used[RRX_KEYS];
    struct {
        uint8_t gen;
        uint8_t valid;
        ctl_cfg_t cfg;
    } cfg[RRX_CFGS];
    unsigned cfg_next;
    struct {
        int64_t u;
        ctl_cmd_t cmd;
    } cmdq[RRX_CMDS];
    unsigned ncmd;
    rrx_sample_t q[RRX_QUEUE];
    unsigned qhead, qlen;
    /* the replay */
    int valid;
    int64_t next_u;
    ctl_core_t st;
    ctl_cfg_t run_cfg;
    uint8_t run_cfg_gen;
    ctl_cmd_t cmd;
    struct {
        int64_t u;
        ctl_core_t st;
    } hist[RRX_HIST];
    unsigned nhist;
    rrx_stats_t stats;
    char err[200];          /* set on a fatal error (another build's layout) */
} rrx_t;

/* r is large (about 300 kB): allocate it. */
void rrx_init(rrx_t *r, uint8_t node, rrx_emit_fn emit, void *ctx);

/* One received frame (any id: others are ignored). Returns 0, or -1 on a
 * fatal error (r->err says why; nothing more is replayed). */
int rrx_frame(rrx_t *r, const svc_frame_t *f);

/* End of input: replay what still can be, drop the rest (counted). */
void rrx_finish(rrx_t *r);

#endif
