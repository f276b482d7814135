/* One control tick of the board: the control law (ctl_step) under the
 * safety supervisor (sup_supervisor). This is the function the firmware's
 * ADC-complete interrupt and host_sim call, once per tick.
 *
 * Order within the tick: the control law runs on the fresh samples in the
 * mode the supervisor allowed at the end of the previous tick (OFF unless
 * RUNNING); the supervisor then checks this tick's measurements and, if
 * anything is wrong, cuts the output before it leaves the tick. A fault is
 * therefore acted on in the tick that detects it.
 */
#ifndef CTL_TICK_H
#define CTL_TICK_H

#include <stdint.h>

#include "ctl_config.h"
#include "ctl_step.h"
#include "sup_supervisor.h"

typedef struct {
    ctl_state_t ctl;
    sup_t sup;
    uint8_t allowed;       /* the supervisor's decision of the last tick */
    int32_t p_prev_q22[2]; /* power commanded (and delivered) last tick */
    uint16_t dac_prev[2];
} ctl_core_t;

/* boot_flags: SUP_BOOT_* (watchdog or hard-fault reset), from the HAL. */
void ctl_core_init(ctl_core_t *b, uint8_t boot_flags);

/* A state the tick could have produced, as far as its arithmetic relies
 * on it: both PIDs' bounds (ctl_pid_state_valid), the enumerations in
 * range. For states that arrive as bytes (the replay stream's keyframes,
 * host_sim/replay_rx.c), not the 5 kHz path; 1 = valid. */
int ctl_core_valid(const ctl_core_t *b);

void isr_ctl_tick(ctl_core_t *b, const ctl_cfg_t *cfg, const ctl_cmd_t *cmd,
                  const ctl_raw_t *raw, ctl_out_t *out, tlm_snapshot_t *tlm);

#endif
