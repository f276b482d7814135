/* Processor in the loop: the emulated board's image against host_sim's
 * bed (bed.h), commanded over CAN like a real board, and the same
 * scenario on host_sim's own virtual board with the same frames at the
 * same ticks; the two boards' telemetry compared tick for tick
 * (docs/firmware.md "Processor in the loop"). */
#ifndef EMU_PIL_H
#define EMU_PIL_H

#include <stdint.h>

#include "emu.h"
#include "sim.h"
#include "sma_proto.h"

/* A frame the laptop sends, delivered after tick `after` (the board acts
 * on it from the next tick). */
typedef struct {
    uint32_t after;
    svc_frame_t f;
} pil_frame_t;

typedef struct {
    const char *elf, *bin;
    const char *candump;      /* the emulated board's frames (NULL: a temporary file) */
    const char *host_candump; /* host_sim's, likewise */
    /* Both logs' stamp of time 0, epoch microseconds (set: given;
     * otherwise the wall clock at the start, as sma_sim run's). */
    int64_t candump_start_us;
    int candump_start_set;
    int idle_shortcut;
    int compare;              /* also run host_sim and compare */
    int quiet;
    const char *host_set;     /* KEY=VALUE for host_sim's run only (the comparison's self-test) */
    /* Extra frames (a script or a candump file) on top of the scenario's
     * own commands, and faults on the emulated board (emu_periph.h). */
    const pil_frame_t *extra;
    uint32_t nextra;
    emu_knobs_t knob;
    /* One fault through the firmware's own paths (pil_faults below) at
     * fault_s into the scenario; NULL: none. */
    const char *fault;
    double fault_s;
    /* A CAN RX flood at the nominal bit rate from flood_from_s to
     * flood_to_s (scenario time; equal: none): back-to-back 2-byte classic
     * frames, three of four for other nodes (the filter drops them), one
     * of four to this board with a wrong length (refused and answered). */
    double flood_from_s, flood_to_s;
    /* A live SocketCAN bus (NULL: none): every frame the board sends goes
     * out on it and every frame on it for this board arrives in RX FIFO 0;
     * the run is paced to real time. */
    const char *can_iface;
    int can_classic;
} pil_opts_t;

/* A growing list of frames (malloc'd). */
typedef struct {
    pil_frame_t *f;
    uint32_t n, cap;
} pil_script_t;
/* Appends a frame of function func for node 1 (its payload; the id set by
 * the caller when func is 0). 0, or -1 when out of memory. */
int pil_script_push(pil_script_t *s, uint32_t after, uint8_t func, const uint8_t *data, uint8_t len);

/* One tick of a board's tlm_fd stream. */
typedef struct {
    sma_tlm_fd_sample_t s;
    uint8_t mode, fault, have;
} pil_tlm_t;
/* The tlm_fd samples of a candump log by tick, [0, nticks) (2 a frame, the
 * frame's sequence number placing it, unwrapped; gaps counted). NULL if
 * the log cannot be read. */
pil_tlm_t *pil_read_tlm(const char *path, uint32_t nticks, uint64_t *frames, uint32_t *gaps);
/* The first field in which two ticks differ (NULL: none), both values. */
const char *pil_first_field(const pil_tlm_t *a, const pil_tlm_t *b, long *va, long *vb);

/* The frames of a candump log (candump -l, -L or sma_sim's) as frames
 * after the tick of their time, counted from the log's first frame (the
 * stamps are epoch time in all three). 0, or -1 with err (a missing file,
 * a line that is not a frame: its number). *out is malloc'd. */
int pil_read_candump(const char *path, double rate_hz, pil_frame_t **out, uint32_t *n, char *err,
                     unsigned errlen);

/* A fault the emulated board can be given, what must follow, and why the
 * bound is what it is (docs/safety.md "On the emulated board"). */
typedef struct {
    const char *name;
    uint8_t code;        /* the heartbeat's fault code afterwards (sma_fault_t) */
    double bound_ms;     /* heaters at 0 within this of the fault */
    uint8_t resets;      /* 1: the board must reset (and report it after the reboot) */
    const char *why;
} pil_fault_t;

extern const pil_fault_t pil_faults[];
extern const unsigned pil_nfaults;

typedef struct {
    uint64_t ticks;          /* ticks the emulated board ran */
    uint64_t compared;       /* telemetry ticks compared */
    uint64_t differ;         /* of those, ticks with any field different */
    uint64_t missing;        /* ticks of the run not in both streams */
    uint64_t host_frames, emu_frames;
    uint32_t gaps_host, gaps_emu;
    double wall_s, sim_s;
    char first_diff[256];
    /* With a fault: */
    int heating_at_fault;    /* the heaters were on when it struck */
    double safe_after_ms;    /* from the fault to heaters at 0 for good (-1: never) */
    int last_fault, last_state; /* the last heartbeat's (-1: none after the fault) */
    uint32_t hb_after;       /* heartbeats after the fault */
    uint64_t resets, iwdg_resets;
    /* With a flood: frames sent, dropped by the filter, lost in a full RX
     * FIFO, taken; the board's own count of refused frames (status). */
    uint64_t flood_sent;
    uint32_t rx_filtered, rx_lost, rx_taken, script_taken;
    int status_refused, status_dropped; /* -1: no status frame */
} pil_result_t;

/* The configuration store's two pages holding p, saved `saves` times
 * (1: slot 0 live; 2: both slots written, slot 1 live) by the firmware's
 * cfg_save over the host's flash port. 0, or -1 (err says). */
int pil_store_image(const ctl_params_t *p, unsigned saves, uint8_t *img, char *err, unsigned errlen);

/* Runs su's scenario (its settle folded into the run: the board boots,
 * is armed, set to the scenario's mode and given its reference over
 * CAN). 0 when it ran (and, with compare, matched), 1 when the telemetry
 * differs or the board trapped, -1 on bad input (err says). */
int pil_run(sim_setup_t *su, const pil_opts_t *o, pil_result_t *r, char *err, unsigned errlen);

#endif
