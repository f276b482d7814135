/* The control tick; see ctl_step.h. */
#include "ctl_step.h"

#include <string.h>

#include "ctl_cal.h"
#include "ctl_common_mode.h"
#include "ctl_rapid.h"
#include "ctl_softsat.h"
#include "q.h"

void ctl_init(ctl_state_t *s)
{
    memset(s, 0, sizeof *s);
    s->r_held_q16[0] = -1;
    s->r_held_q16[1] = -1;
    ctl_pid_reset(&s->force_pid);
    ctl_pid_reset(&s->pos_pid);
}

void ctl_cut_output(ctl_state_t *s, ctl_out_t *out, tlm_snapshot_t *tlm)
{
    out->dac_code[0] = 0U;
    out->dac_code[1] = 0U;
    out->amp_enable = 0U;
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        s->i_prev_q24[ch] = 0;
        tlm->i_q24[ch] = 0;
        tlm->p_q22[ch] = 0;
    }
}

typedef struct {
    int32_t p_l, p_r;
} power_pair_t;

/* Differential force controller with its common-mode terms (thesis fig.
 * 6.1, 6.3, C.4, C.5). Ceilings are the rapid-heating limits net of the
 * anti-slack power; in mode 2 the anti-overload term shrinks the ceilings
 * (inside the dynamic-saturation loop, as the thesis proposes in 8.2.2) so
 * the PID's anti-windup sees it; in mode 1 it is added after saturation as
 * in the thesis's implementation (fig. C.4). */
static power_pair_t s_diff_force(ctl_state_t *s, const ctl_cfg_t *cfg,
                                   int32_t f_ref, int32_t dw_q16,
                                   tlm_snapshot_t *tlm)
{
    const int32_t fl = tlm->fm_q22[0];
    const int32_t fr = tlm->fm_q22[1];
    const int32_t pmax_l = tlm->pmax_q22[0];
    const int32_t pmax_r = tlm->pmax_q22[1];

    const int32_t p_as = (cfg->antislack_on != 0U)
                             ? ctl_antislack(&cfg->antislack, &cfg->softsat,
                                             fl, fr)
                             : 0;
    const int32_t p_ao = (cfg->ao_mode != 0U)
                             ? ctl_antioverload(&cfg->antioverload, fl, fr)
                             : 0;

    int32_t hi = q_sub(pmax_l, p_as);
    int32_t lo = q_neg(q_sub(pmax_r, p_as));
    if (cfg->ao_mode == 2U) {
        hi = q_add(hi, p_ao);
        lo = q_sub(lo, p_ao);
    }
    hi = q_max(hi, 0);
    lo = q_min(lo, 0);

    ctl_pid_out_t po;
    const int32_t f_diff = q_sub(fl, fr);
    /* Derivative on dw * ref - measurement (ctl_pid_step_2dof). */
    const int32_t ed = q_sub(ctl_dw_ref(dw_q16, f_ref), f_diff);
    ctl_pid_step_2dof(&s->force_pid, &cfg->force_pid, q_sub(f_ref, f_diff), ed,
                      lo, hi, &po);

    int32_t sat_r;
    const int32_t sat_l = ctl_softsat_pair(&cfg->softsat, po.u_q22, &sat_r);
    int32_t p_l = q_add(sat_l, p_as);
    int32_t p_r = q_add(sat_r, p_as);
    if (cfg->ao_mode == 1U) {
        p_l = q_add(p_l, p_ao);
        p_r = q_add(p_r, p_ao);
    }
    /* Final ceilings. In mode 2 the anti-overload also lowers them, so a
     * severe overload can cut a wire to zero (the soft saturation alone
     * would still give S(0) = a to both); the anti-slack power stays
     * allowed so a slack passive wire is still taken up, but never beyond
     * the rapid-heating ceiling (a slipped wire reads no force, and its
     * anti-slack demand of up to Ks Fmin = 4 W must not override eq. 6.3). */
    int32_t ceil_l = pmax_l, ceil_r = pmax_r;
    if (cfg->ao_mode == 2U) {
        ceil_l = q_min(pmax_l, q_max(q_add(pmax_l, p_ao), p_as));
        ceil_r = q_min(pmax_r, q_max(q_add(pmax_r, p_ao), p_as));
    }
    power_pair_t out = {q_clamp(p_l, 0, ceil_l), q_clamp(p_r, 0, ceil_r)};

    tlm->p_diff_q22 = po.u_q22;
    tlm->p_as_q22 = p_as;
    tlm->p_ao_q22 = p_ao;
    if (po.saturated != 0U) {
        tlm->limits |= CTL_LIM_PID_SAT;
    }
    if (p_ao < 0) {
        tlm->limits |= CTL_LIM_ANTIOVERLOAD;
    }
    if (p_as > 0) {
        tlm->limits |= CTL_LIM_ANTISLACK;
    }
    return out;
}

/* The snapshot's references and control-law terms in the modes that run
 * no force law (open loop, off). */
static void s_zero_law_terms(tlm_snapshot_t *tlm)
{
    tlm->f_ref_q22 = 0;
    tlm->theta_ref_q22 = 0;
    tlm->p_diff_q22 = 0;
    tlm->p_as_q22 = 0;
    tlm->p_ao_q22 = 0;
}

static void s_mode_change(ctl_state_t *s, const ctl_cfg_t *cfg, uint8_t mode,
                          const tlm_snapshot_t *tlm)
{
    (void)cfg;
    ctl_pid_reset(&s->force_pid);
    ctl_pid_reset(&s->pos_pid);
    if (mode == (uint8_t)CTL_MODE_POS) {
        /* Start the outer loop at the differential force already present
         * (the pendulum's gravity load), so arming does not drop it. */
        const int32_t f_diff = q_sub(tlm->fm_q22[0], tlm->fm_q22[1]);
        ctl_pid_preload(&s->pos_pid, f_diff);
        s->pos_ref_q22 = f_diff;
    }
    s->mode = mode;
}

void ctl_step(ctl_state_t *s, const ctl_cfg_t *cfg, const ctl_cmd_t *cmd,
              const ctl_raw_t *raw, ctl_out_t *out, tlm_snapshot_t *tlm)
{
    const ctl_cal_coef_t *cal = &cfg->cal;
    /* Every field of the snapshot is written in every tick (no memset of
     * the whole struct in the 5 kHz path); sup_state and faults belong to
     * ctl_tick, which writes both after the supervisor on every tick, so
     * they are not zeroed here first (two stores that the next ones would
     * overwrite; the supervisor reads neither). The references and the
     * law's terms are written by the mode that sets them and zeroed by the
     * others (section 4), once each. */
    /* The tick count is read nowhere else in the tick: advanced here, with
     * its value still in a register, instead of reloaded at the end. */
    const uint32_t tick = s->tick;
    tlm->tick = tick;
    s->tick = tick + 1U;

    /* 1. Calibrate and filter (both channels in one call). */
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        tlm->fraw_q22[ch] = ctl_cal_force(cal, ch, raw->lc_code[ch]);
    }
    /* The filters start at the first sample; started is stored on that
     * tick only (it never changes after). */
    if (s->started == 0U) {
        ctl_filter_reset(&s->filt[0], tlm->fraw_q22[0]);
        ctl_filter_reset(&s->filt[1], tlm->fraw_q22[1]);
        s->started = 1U;
    }
    ctl_filter_step2(s->filt, &cfg->filter, tlm->fraw_q22, tlm->fm_q22);
    tlm->theta_q22 = ctl_cal_angle(cal, raw->enc_count);

    /* 2. Resistance from the voltage and the current that was flowing
     *    while it was sampled (set by the previous tick), then the
     *    rapid-heating ceilings (eq. 6.3). While the current is too small
     *    for V/I to be trusted the last trusted R is held: the wire is then
     *    receiving less than rapid.ptrust and can only cool, so its R can
     *    only have risen, and the held value is the conservative one. With
     *    no trusted R yet the ceiling is Plo. (Without the hold, a wire cut
     *    to zero current by anti-overload reads as untrusted, drops to Plo,
     *    and the ceiling toggles tick by tick.) */
    int32_t pmax[2];
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        const int32_t v = ctl_cal_voltage(cal, ch, raw->v_code[ch]);
        const int32_t r = ctl_rapid_resistance(&cfg->rapid, v,
                                               s->i_prev_q24[ch]);
        tlm->r_fresh_q16[ch] = r;
        if (r >= 0) {
            s->r_held_q16[ch] = r;
        }
        tlm->r_q16[ch] = s->r_held_q16[ch];
        pmax[ch] = ctl_rapid_pmax(&cfg->rapid, s->r_held_q16[ch]);
        tlm->pmax_q22[ch] = pmax[ch];
    }
    /* The rapid-heating flags are the tick's first limits: the snapshot's
     * limits are stored here, once, from the ceilings still in registers
     * (not zeroed at the start and read back; the later flags OR into it). */
    uint32_t lim = 0U;
    if (pmax[0] < cfg->rapid.phi_q22) {
        lim |= CTL_LIM_RAPID_L;
    }
    if (pmax[1] < cfg->rapid.phi_q22) {
        lim |= CTL_LIM_RAPID_R;
    }
    tlm->limits = (uint8_t)lim;

    /* 3. Supervisor: the thesis's software overload trip (B.2, 9 N). It
     *    acts on the unfiltered force so the filter's lag cannot delay it.
     *    A code at either rail of the 16-bit ADC means the force is at or
     *    beyond the converter's span (+-9 N on the reference board), so it
     *    trips too: with the span equal to the trip level the largest
     *    in-range reading, 8.9997 N, could otherwise never reach 9 N.
     *    Both conditions are one window on the raw code, worked out at
     *    configuration time (the force is monotone in the code:
     *    ctl_config_compile's s_lc_ok_window): one compare a channel, no
     *    force reloaded. */
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        if (((uint32_t)raw->lc_code[ch] - cfg->lc_ok_lo[ch]) > cfg->lc_ok_span[ch]) {
            s->fault = CTL_FAULT_OVERFORCE;
        }
    }

    /* 4. Controllers. */
    const uint8_t mode = (s->fault != CTL_FAULT_NONE) ? (uint8_t)CTL_MODE_OFF
                                                      : cmd->mode;
    if (mode != s->mode) {
        s_mode_change(s, cfg, mode, tlm);
    }
    power_pair_t p = {0, 0};
    /* Both differential modes end in the one call of s_diff_force below
     * (one call site, so it is inlined). */
    uint8_t diff = 0U;
    int32_t diff_ref_q22 = 0;
    int32_t diff_dw_q16 = 0;
    switch (mode) {
    case CTL_MODE_SINGLE: {
        ctl_pid_out_t po;
        tlm->f_ref_q22 = cmd->ref_q22;
        tlm->theta_ref_q22 = 0;
        tlm->p_as_q22 = 0;
        tlm->p_ao_q22 = 0;
        /* Constant saturation [0, single.pmax] as in fig. 5.2: 5 W is
         * below what damages the wire (5.1.3 footnote), so no R rule. */
        const int32_t hi = cfg->single_pmax_q22;
        ctl_pid_step(&s->force_pid, &cfg->force_pid,
                     q_sub(cmd->ref_q22, tlm->fm_q22[0]), 0, hi, &po);
        p.p_l = po.u_q22;
        tlm->p_diff_q22 = po.u_q22;
        if (po.saturated != 0U) {
            tlm->limits |= CTL_LIM_PID_SAT;
        }
        break;
    }
    case CTL_MODE_DIFF:
        tlm->f_ref_q22 = cmd->ref_q22;
        tlm->theta_ref_q22 = 0;
        diff = 1U;
        diff_ref_q22 = cmd->ref_q22;
        diff_dw_q16 = cfg->force_dw_q16;
        break;
    case CTL_MODE_POS: {
        /* Outer loop (fig. 7.3): angle error in degrees -> differential
         * force reference, limited to +-pos.fmax. */
        ctl_pid_out_t po;
        tlm->theta_ref_q22 = cmd->ref_q22;
        ctl_pid_step(&s->pos_pid, &cfg->pos_pid,
                     q_sub(cmd->ref_q22, tlm->theta_q22), -cfg->pos_fmax_q22,
                     cfg->pos_fmax_q22, &po);
        if (po.saturated != 0U) {
            tlm->limits |= CTL_LIM_POS_SAT;
        }
        /* First-order low-pass on the force reference: each encoder count
         * (0.044 deg) steps the outer PID's output, and the inner loop's
         * 70 W/N would turn those steps into power spikes on alternate
         * wires (co-contraction through eq. 6.2). */
        s->pos_ref_q22 = ctl_pos_ref_lowpass(s->pos_ref_q22, po.u_q22,
                                             cfg->pos_ref_alpha_q30);
        tlm->f_ref_q22 = s->pos_ref_q22;
        diff = 1U;
        diff_ref_q22 = s->pos_ref_q22;
        diff_dw_q16 = cfg->pos_force_dw_q16;
        break;
    }
    case CTL_MODE_OPENLOOP:
        p.p_l = q_clamp(cmd->ref_q22, 0, tlm->pmax_q22[0]);
        s_zero_law_terms(tlm);
        break;
    default:
        s_zero_law_terms(tlm);
        break;
    }
    if (diff != 0U) {
        p = s_diff_force(s, cfg, diff_ref_q22, diff_dw_q16, tlm);
    }

    /* 5. Power -> current -> DAC code. The current actually delivered is
     *    the quantised code's, and it is what the next tick divides by. */
    out->dac_code[0] = ctl_cal_dac_code(cal, p.p_l);
    out->dac_code[1] = ctl_cal_dac_code(cal, p.p_r);
    out->amp_enable = (mode != (uint8_t)CTL_MODE_OFF) ? 1U : 0U;
    if (out->amp_enable == 0U) {
        out->dac_code[0] = 0U;
        out->dac_code[1] = 0U;
        p.p_l = 0;
        p.p_r = 0;
    }
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        s->i_prev_q24[ch] = ctl_cal_code_current(cal, out->dac_code[ch]);
        tlm->i_q24[ch] = s->i_prev_q24[ch];
    }
    tlm->p_q22[0] = p.p_l;
    tlm->p_q22[1] = p.p_r;
    tlm->mode = mode;
}
