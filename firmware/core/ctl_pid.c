/* PID controller, see ctl_pid.h for the equations. */
#include "ctl_pid.h"

#include <math.h>

#include "q.h"

static int s_fit(double v, unsigned q, int32_t *out)
{
    const double scaled = v * (double)Q_ONE(q);
    if (!(fabs(scaled) < 2147483647.0)) {
        return -1;
    }
    *out = (int32_t)lround(scaled);
    return 0;
}

int ctl_pid_design(ctl_pid_coef_t *c, double kp, double ti_s, double td_s,
                   double tf_s, double rate_hz)
{
    if (!(rate_hz > 0.0) || !(kp >= 0.0) || !(ti_s >= 0.0) ||
        !(td_s >= 0.0) || !(tf_s >= 0.0) || !isfinite(kp) || !isfinite(ti_s) ||
        !isfinite(td_s) || !isfinite(tf_s) || !isfinite(rate_hz)) {
        return CTL_PID_E_ARG;
    }
    const double ts = 1.0 / rate_hz;
    const double ki = (ti_s > 0.0) ? kp * ts / ti_s : 0.0;
    const double kd = (td_s > 0.0) ? kp * td_s / (tf_s + ts) : 0.0;
    const double ad = (td_s > 0.0) ? tf_s / (tf_s + ts) : 0.0;
    if (s_fit(kp, CTL_PID_KP_Q, &c->kp_q16) != 0) {
        return CTL_PID_E_KP;
    }
    if (s_fit(ki, CTL_PID_KI_Q, &c->ki_q28) != 0) {
        return CTL_PID_E_KI;
    }
    if (s_fit(kd, CTL_PID_KD_Q, &c->kd_q16) != 0 ||
        c->kd_q16 >= (int32_t)(1L << 30) || /* keeps de * kd < 2^63 */
        s_fit(ad, CTL_PID_AD_Q, &c->ad_q30) != 0) {
        return CTL_PID_E_KD;
    }
    return 0;
}

int ctl_pid_state_valid(const ctl_pid_state_t *s)
{
    const int64_t i_max = INT64_C(576460752303423488); /* 2^59 */
    return (s->i_acc >= -i_max) && (s->i_acc <= i_max) && (s->primed <= 1U);
}

void ctl_pid_reset(ctl_pid_state_t *s)
{
    s->i_acc = 0;
    s->d_q22 = 0;
    s->e_prev_q22 = 0;
    s->primed = 0U;
}

void ctl_pid_preload(ctl_pid_state_t *s, int32_t u0_q22)
{
    s->i_acc = q_lshift64(u0_q22, CTL_PID_KI_Q);
}

void ctl_pid_step(ctl_pid_state_t *s, const ctl_pid_coef_t *c, int32_t e_q22,
                  int32_t lo_q22, int32_t hi_q22, ctl_pid_out_t *out)
{
    ctl_pid_step_2dof(s, c, e_q22, e_q22, lo_q22, hi_q22, out);
}

void ctl_pid_step_2dof(ctl_pid_state_t *s, const ctl_pid_coef_t *c,
                       int32_t e_q22, int32_t ed_q22, int32_t lo_q22,
                       int32_t hi_q22, ctl_pid_out_t *out)
{
    /* Rounding is half up (q_rshift64_fast: one 64-bit add of a constant
     * and the shift, no sign test), 0.5 LSB at most as before; every
     * operand's bound below keeps it inside that function's precondition
     * (docs/firmware.md, ISR cost round 4). */
    /* P: |kp e| < 2^31 * 2^31 = 2^62. */
    const int32_t p = q_sat32(q_rshift64_fast((int64_t)c->kp_q16 * e_q22, CTL_PID_KP_Q));

    if (s->primed == 0U) {
        s->e_prev_q22 = ed_q22;
        s->primed = 1U;
    }
    /* D[n] = ad D[n-1] + kd de, held in int32 (the output's own range):
     * |D| <= 2^31 and ad < 2^30 (Q30 < 1), |de| <= 2^31 (saturated) and
     * kd < 2^30 (ctl_pid_design): both products below 2^61. */
    const int32_t de = q_sub(ed_q22, s->e_prev_q22);
    s->e_prev_q22 = ed_q22;
    const int32_t d = q_sat32(q_rshift64_fast((int64_t)s->d_q22 * c->ad_q30, CTL_PID_AD_Q) +
                              q_rshift64_fast((int64_t)de * c->kd_q16, CTL_PID_KD_Q));
    s->d_q22 = d;

    /* Conditional integration (ctl_pid.h): with room = (limit - pd) in
     * the integrator's Q50, an increment towards hi ends at
     * min(i + di, max(room, i)) -- the whole increment if it fits, else
     * exactly up to the limit, and never below what was held -- and one
     * towards lo at max(i + di, min(room, i)). The same min/max values as
     * testing whether the output would pass the limit, without the test.
     * |i| <= 2^59 (clamped below), |di| < 2^62, |hi - pd| < 2^33 (so
     * room < 2^61): no sum overflows. */
    const int64_t di = (int64_t)c->ki_q28 * e_q22;
    const int64_t i_held = s->i_acc;
    const int64_t i_try = i_held + di;
    const int64_t pd = (int64_t)p + d;
    int64_t i_acc = i_try;
    if (di > 0) {
        const int64_t room = ((int64_t)hi_q22 - pd) * Q_ONE(CTL_PID_KI_Q);
        i_acc = q_min64(i_try, q_max64(room, i_held));
    } else if (di < 0) {
        const int64_t room = ((int64_t)lo_q22 - pd) * Q_ONE(CTL_PID_KI_Q);
        i_acc = q_max64(i_try, q_min64(room, i_held));
    } else {
        /* no increment: i_acc = i_held */
    }
    /* Moving limits: the integral alone never exceeds what can be output
     * (an int32 limit times 2^28 is below 2^59). */
    i_acc = q_clamp64(i_acc, (int64_t)lo_q22 * Q_ONE(CTL_PID_KI_Q),
                      (int64_t)hi_q22 * Q_ONE(CTL_PID_KI_Q));
    s->i_acc = i_acc;

    /* i_acc in [lo 2^28, hi 2^28] rounds into [lo, hi]: no saturation. */
    const int32_t i = (int32_t)q_rshift64_fast(i_acc, CTL_PID_KI_Q);
    const int64_t u = pd + i;
    int32_t u_out;
    uint8_t sat = 0U;
    if (u >= hi_q22) {
        u_out = hi_q22;
        sat = (u > hi_q22) ? 1U : 0U;
    } else if (u <= lo_q22) {
        u_out = lo_q22;
        sat = (u < lo_q22) ? 2U : 0U;
    } else {
        u_out = (int32_t)u;
    }
    out->p_q22 = p;
    out->i_q22 = i;
    out->d_q22 = d;
    out->u_q22 = u_out;
    out->saturated = sat;
}
