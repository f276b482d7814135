/* sma_sim sysid: a scenario's open-loop sine sweep played by the board's
 * own sweep generator (firmware/core/ctl_sweep.c) instead of the scenario's
 * reference, the program handed over as `sweep` frames through the board's
 * handler (firmware/service/svc_sweep_rx.c), no CAN bus needed. */
#ifndef SYSID_CMD_H
#define SYSID_CMD_H

#include <stddef.h>

#include "ctl_sweep.h"
#include "scenario.h"
#include "sma_proto.h"

/* The `ref` sine segments of an open-loop scenario as the board's sweep
 * frames (bus units), by sysid's rules: each segment is one point,
 * lasting until the next segment starts (the last until t_end_s) and
 * whole cycles from phase 0 (1..65535), all around one mean; points
 * 0..n-1 go to msg[0..n-1] and the end frame (all zero but its number n)
 * to msg[n]. Returns n (1..CTL_SWEEP_POINTS - 1) with the mean in *off_w,
 * or -1 with a one-line reason in err. Shared by sma_sim sysid and
 * tools/qemu's sma_record --sweep, so both play the same program. */
int sysid_sweep_frames(const scenario_t *scn, double t_end_s,
                       sma_sweep_msg_t msg[CTL_SWEEP_POINTS], double *off_w, char *err,
                       size_t errlen);

/* argv[0] is "sysid". Returns the exit status: 0, 1 run-time failure,
 * 2 bad input (one line on stderr). */
int sysid_cmd_main(int argc, char **argv);

#endif
