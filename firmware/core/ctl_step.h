/* The control tick: raw samples in; DAC codes, amplifier enable and a
 * telemetry snapshot out. The firmware's ADC-complete ISR and host_sim call
 * this same function; it does no I/O, no allocation and keeps all of its
 * state in the caller's ctl_state_t.
 *
 * Data flows one way (docs/architecture.md): raw codes -> calibration ->
 * force filter ->
 * supervisor and controllers -> power limits -> current -> DAC codes.
 */
#ifndef CTL_STEP_H
#define CTL_STEP_H

#include <stdint.h>

#include "ctl_config.h"
#include "ctl_io.h"
#include "ctl_filter.h"
#include "ctl_pid.h"
#include "q.h"

typedef enum {
    CTL_MODE_OFF = 0,
    CTL_MODE_SINGLE = 1,   /* single-wire force, fig. 5.2 (left channel) */
    CTL_MODE_DIFF = 2,     /* differential force, fig. 6.1/6.3 */
    CTL_MODE_POS = 3,      /* two-loop position, fig. 7.3 */
    CTL_MODE_OPENLOOP = 4  /* power command on the left wire, for sysid */
} ctl_mode_t;

/* Fault codes (latched; heater output is zero while any is set). */
#define CTL_FAULT_NONE 0U
#define CTL_FAULT_OVERFORCE 1U   /* a load cell read above sup.fover */

/* Limit flags (reported while limiting; not faults). */
#define CTL_LIM_PID_SAT 0x01U      /* controller output at its ceiling */
#define CTL_LIM_RAPID_L 0x02U      /* left ceiling below Phi (R rule) */
#define CTL_LIM_RAPID_R 0x04U
#define CTL_LIM_ANTIOVERLOAD 0x08U /* anti-overload cutting power */
#define CTL_LIM_ANTISLACK 0x10U    /* anti-slack adding power */
#define CTL_LIM_POS_SAT 0x20U      /* position loop at +-pos.fmax */
/* Not a limit on output: the board runs on compiled defaults (no stored
 * calibration) and refuses to arm (SUP_LINK_UNCAL). */
#define CTL_LIM_UNCAL 0x80U

typedef struct {
    ctl_filter_state_t filt[2];
    ctl_pid_state_t force_pid;
    ctl_pid_state_t pos_pid;
    int32_t i_prev_q24[2]; /* current flowing while V was sampled */
    int32_t r_held_q16[2]; /* last trusted R = V / I, -1 = none yet */
    int32_t pos_ref_q22;   /* low-passed position-loop output, N */
    uint8_t mode;
    uint8_t fault;
    uint8_t started;
    uint32_t tick;
} ctl_state_t;

void ctl_init(ctl_state_t *s);

/* Clear a latched fault (the caller checks the cause has gone). */
static inline void ctl_clear_fault(ctl_state_t *s)
{
    s->fault = CTL_FAULT_NONE;
}

/* The position loop's reference low-pass (fig. 7.3's outer output,
 * ctl_step): ref + round(alpha (u - ref) / 2^30), alpha = Ts / (tf + Ts)
 * in Q30, in [0, 2^30] (pos.reftf >= 0). dref = u - ref has |dref| < 2^32,
 * so |dref alpha| < 2^62, inside q_rshift64_sym_fast's precondition; the
 * product is formed as u alpha - ref alpha, two SMULLs whose exact
 * difference is the same integer, instead of widening dref to 64 bits (a
 * 64 x 32-bit multiply). The step q = round(dref alpha / 2^30) has
 * |q| <= |dref| (a value of magnitude at most the integer |dref|, rounded)
 * and dref's sign, so ref + q lies between ref and u: an int32, so the
 * saturation q_sat32(ref + q) is the identity, and the sum is the low
 * words' sum (taken as uint32, no signed overflow). tests/core/test_step.c
 * checks it against the widened, saturated form. */
static inline int32_t ctl_pos_ref_lowpass(int32_t ref_q22, int32_t u_q22,
                                          int32_t alpha_q30)
{
    const int64_t dref_alpha = ((int64_t)u_q22 * (int64_t)alpha_q30) -
                               ((int64_t)ref_q22 * (int64_t)alpha_q30);
    const uint32_t step = (uint32_t)(uint64_t)q_rshift64_sym_fast(dref_alpha, 30U);
    const uint32_t sum = (uint32_t)ref_q22 + step;
    return (int32_t)sum;
}

/* The derivative set-point weight's product w r (ctl_pid_step_2dof's
 * ed = w r - y): q_mul(w, r, 16)'s value without its saturation. w is
 * force.dw or pos.force_dw, both in [0, 1] (ctl_params.h), so
 * 0 <= w_q16 <= 2^16: |w r| <= 2^47, inside q_mul64_sym's bound, and the
 * rounded quotient has magnitude at most |r| (a value of magnitude at most
 * the integer |r|, rounded to nearest), so it is an int32 and q_sat32
 * would be the identity. tests/core/test_step.c checks it against q_mul. */
static inline int32_t ctl_dw_ref(int32_t w_q16, int32_t ref_q22)
{
    return (int32_t)q_mul64_sym(w_q16, ref_q22, 16U);
}

/* The control law for one tick. Its own 9 N trip (fault latched in s) is a
 * last line of defence under the supervisor (ctl_tick.h), which the
 * firmware ISR and host_sim call instead of this directly. It writes every
 * field of the snapshot but the supervisor's (sup_state, faults, fault),
 * which isr_ctl_tick writes; the law's own trip is s->fault. */
void ctl_step(ctl_state_t *s, const ctl_cfg_t *cfg, const ctl_cmd_t *cmd,
              const ctl_raw_t *raw, ctl_out_t *out, tlm_snapshot_t *tlm);

/* Zero this tick's output (DAC 0, amplifiers disabled) and what the next
 * tick will assume flowed (the current used for R = V / I). */
void ctl_cut_output(ctl_state_t *s, ctl_out_t *out, tlm_snapshot_t *tlm);

#endif
