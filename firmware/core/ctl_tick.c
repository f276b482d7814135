/* The supervised control tick; see ctl_tick.h. */
#include "ctl_tick.h"

#include <string.h>

#include "ctl_compiler.h"

void ctl_core_init(ctl_core_t *b, uint8_t boot_flags)
{
    memset(b, 0, sizeof *b);
    ctl_init(&b->ctl);
    sup_init(&b->sup, boot_flags);
}

int ctl_core_valid(const ctl_core_t *b)
{
    return (ctl_pid_state_valid(&b->ctl.force_pid) != 0) &&
           (ctl_pid_state_valid(&b->ctl.pos_pid) != 0) &&
           (b->ctl.mode <= (uint8_t)CTL_MODE_OPENLOOP) && (b->ctl.started <= 1U) &&
           (b->sup.state <= (uint8_t)SUP_ESTOP) && (b->allowed <= 1U);
}

void isr_ctl_tick(ctl_core_t *b, const ctl_cfg_t *cfg, const ctl_cmd_t *cmd,
                  const ctl_raw_t *raw, ctl_out_t *out, tlm_snapshot_t *tlm)
{
    /* The law runs the command as it is while the supervisor allows
     * output, else a copy with the mode off: the copy (16 bytes) is made
     * only on the ticks that heat nothing (docs/firmware.md, "ISR cost").
     * The copy is declared at function scope, not in its branch, so that
     * it has a stack slot of its own. The allowed case is laid out in line
     * (the expectation), the copy's branch is the taken one. */
    ctl_cmd_t c;
    if (CTL_LIKELY(b->allowed != 0U)) {
        ctl_step(&b->ctl, cfg, cmd, raw, out, tlm);
    } else {
        c = *cmd;
        c.mode = (uint8_t)CTL_MODE_OFF;
        ctl_step(&b->ctl, cfg, &c, raw, out, tlm);
    }

    /* The supervisor reads this tick's data where it lies (no copy). */
    const sup_in_t in = {raw, cmd, tlm, b->p_prev_q22, b->dac_prev};
    b->allowed = isr_sup_step(&b->sup, &cfg->sup, &in);
    /* The control law's own trip (ctl_step) is cleared with the
     * supervisor's faults, and keeps the output off on its own. */
    if (b->sup.latched == 0U) {
        ctl_clear_fault(&b->ctl);
    }
    if (b->allowed == 0U || b->ctl.fault != CTL_FAULT_NONE) {
        ctl_cut_output(&b->ctl, out, tlm);
        b->allowed = 0U;
    }
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        b->p_prev_q22[ch] = tlm->p_q22[ch];
        b->dac_prev[ch] = out->dac_code[ch];
    }
    /* Uncalibrated is a bench state (the board refuses to arm): out of
     * line, so the common tick falls through (no taken branch). */
    if (CTL_UNLIKELY((cmd->link & SUP_LINK_UNCAL) != 0U)) {
        tlm->limits |= (uint8_t)CTL_LIM_UNCAL;
    }
    /* The snapshot's mode is the one the supervisor admits from here on,
     * so that a heartbeat saying RUNNING names the mode it runs: on the
     * arming tick the law still ran with its output held off (the power
     * and current fields are zero), and on a trip or disarm tick the
     * output was cut, so the mode is OFF. */
    tlm->mode = (b->allowed != 0U) ? cmd->mode : (uint8_t)CTL_MODE_OFF;
    tlm->sup_state = b->sup.state;
    tlm->faults = b->sup.latched;
    tlm->fault = b->sup.first_fault;
}
