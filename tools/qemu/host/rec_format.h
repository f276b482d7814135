/* Recording shared by sma_record (host) and the QEMU harness (target).
 * Little-endian, native struct layouts (identical on x86-64 SysV and
 * ARM AAPCS for these types; the header carries the sizes and the harness
 * refuses a mismatch). Padding is zeroed before each step on both sides. */
#ifndef REC_FORMAT_H
#define REC_FORMAT_H

#include <stdint.h>

#define REC_MAGIC 0x52414D53UL /* "SMAR" */
#define REC_VERSION 3UL
/* Points a recorded sweep holds: CTL_SWEEP_POINTS (ctl_sweep.h; sma_record
 * and the harness check that they agree). */
#define REC_SWEEP_POINTS 16U

typedef struct {
    uint32_t magic, version;
    uint32_t sz_cfg, sz_cmd, sz_raw, sz_out, sz_tlm;
    uint32_t n_ticks;
    /* The scenario's board_wave (host_sim/sim.h sim_bwave_t): the harness
     * loads the same one-segment program into its own board, so the tick
     * it times runs the generator as the firmware does. shape 0 = none. */
    uint32_t wave_shape;
    int32_t wave_amp_q22, wave_off_q22;
    uint32_t wave_ticks;
    /* sma_record --sweep: the board's sweep (ctl_sweep.h), as the `sweep`
     * frames that carried it (bus units: sma_sweep_msg_t, points
     * 0..sweep_n-1, then the end frame at sweep_n), handed to the board's
     * handler svc_sweep_rx with the control rate sweep_rate_hz and the mean
     * sweep_off_q22 just before recorded tick sweep_tick (the main loop's
     * part between two ticks), so the harness's tick plays it as the
     * host's did. sweep_n 0 = none. */
    uint32_t sweep_n, sweep_tick, sweep_rate_hz;
    int32_t sweep_off_q22;
    uint16_t sweep_settle[REC_SWEEP_POINTS], sweep_freq[REC_SWEEP_POINTS];
    uint16_t sweep_amp[REC_SWEEP_POINTS], sweep_record[REC_SWEEP_POINTS];
} rec_header_t;
/* Then: ctl_cfg_t; then n_ticks x { ctl_cmd_t, ctl_raw_t, ctl_out_t, tlm_snapshot_t }. */

#endif
