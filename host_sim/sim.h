/* host_sim's closed loop: the control core (the same object code as the
 * firmware) against the simulated bed, one control tick at a time. */
#ifndef SIM_H
#define SIM_H

#include <stddef.h>
#include <stdint.h>

#include "ctl_params.h"
#include "ctl_step.h"
#include "ctl_tick.h"
#include "fault.h"
#include "plant.h"
#include "plant_params.h"
#include "scenario.h"
#include "svc_loop.h"

struct sim_tick;

typedef enum { SIM_PLANT_THESIS = 0, SIM_PLANT_THERMAL = 1 } sim_plant_kind_t;

typedef struct {
    scenario_t scn;
    ctl_params_t ctl;
    plant_params_t plant;
    sim_plant_kind_t plant_kind;
    double duration;   /* s; defaults to the scenario's */
    uint64_t seed;
    flt_plan_t faults; /* --fault NAME@SECONDS[:ARG] (fault.h) */
    /* A bus (sma_sim run --can) drives the board: no virtual operator (it
     * boots disarmed, arming and keepalives come over CAN). */
    uint8_t bus;
    uint8_t node;      /* CAN node id 0..31 */
    uint8_t canfd;     /* the bus carries CAN FD frames */
    int uncalibrated;  /* no stored calibration (--flash): SUP_LINK_UNCAL */
    /* The board as it boots and nothing else: mode off and reference 0
     * until frames set them; the scenario drives neither (the emulated
     * board's comparison run, host_sim/emu/emu_pil.c). */
    uint8_t board_boot;
    cfg_info_t cfg_info; /* what the store held at boot (--flash) */
    /* After each logged tick's main-loop pass: the frames the board sent
     * are in the simulated controller's TX queue (hal_can_sim_take). */
    void (*after_pass)(void *ctx, const struct sim_tick *tk);
    void *after_ctx;
} sim_setup_t;

/* What one tick exposes to a sink (CSV writer, tests, metrics). */
typedef struct sim_tick {
    double t_s;
    double ref;        /* the scenario's reference (N, deg or W) */
    double slide_m;
    const plant_out_t *plant;
    const tlm_snapshot_t *tlm;
    const ctl_out_t *out;
    const ctl_raw_t *raw;     /* this tick's samples, as the board read them */
    const ctl_core_t *core;  /* the core's whole state (soak checks, tests) */
    const ctl_cmd_t *cmd;     /* the command the tick ran (the generator's reference in) */
    const ctl_cfg_t *cfg;     /* the parameter set the tick ran */
    uint32_t cfg_gen;         /* its generation (ctl_cfgbuf_t.generation) */
    /* The board service (firmware/service/svc_loop.h) the run drives; a
     * sink that is a CAN link delivers received frames to the simulated
     * controller (hal_can_sim.h) before the pass that takes them. */
    svc_t *svc;
} sim_tick_t;

typedef void (*sim_sink_fn)(void *ctx, const sim_tick_t *tk);

/* Defaults, then the scenario's 'set' lines. Returns 0, or -1 with one line
 * in err naming the key and its valid range. */
int sim_setup_init(sim_setup_t *su, const char *scenario, char *err, size_t errlen);

/* Apply one key=value (controller or plant key). Same error contract. */
int sim_setup_set(sim_setup_t *su, const char *key, const char *value,
                  char *err, size_t errlen);

/* Validate the whole set (consistency included). */
int sim_setup_validate(const sim_setup_t *su, char *err, size_t errlen);

/* The scenario's board_wave line as the generator's integers (Q22 in the
 * mode's unit, period in ticks at rate_hz). Returns 0 (shape 0 when the
 * scenario has none), or -1 when the values do not fit the generator. */
typedef struct {
    uint8_t shape;
    int32_t amp_q22, off_q22;
    uint32_t len_ticks;
} sim_bwave_t;
int sim_board_wave(const scenario_t *scn, double rate_hz, sim_bwave_t *w);

/* Run; sink may be NULL. Returns the number of logged ticks, or -1. */
long sim_run(const sim_setup_t *su, sim_sink_fn sink, void *ctx, char *err,
             size_t errlen);

#endif
