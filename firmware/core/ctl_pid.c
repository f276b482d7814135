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
    const int64_t d_max = INT64_C(4294967296);        /* 2^32 */
    return (s->i_acc >= -i_max) && (s->i_acc <= i_max) && (s->d_q22 >= -d_max) &&
           (s->d_q22 <= d_max) && (s->primed <= 1U);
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
    /* Every rounding shift below acts on a value below 2^62 in magnitude
     * (bounds at each line), inside q_rshift64_sym_fast's precondition: the
     * same values as q_rshift64, without its branches (docs/firmware.md). */
    const int32_t p = q_sat32(q_rshift64_sym_fast(
        (int64_t)c->kp_q16 * (int64_t)e_q22, CTL_PID_KP_Q)); /* < 2^62 */

    if (s->primed == 0U) {
        s->e_prev_q22 = ed_q22;
        s->primed = 1U;
    }
    const int64_t de = (int64_t)ed_q22 - (int64_t)s->e_prev_q22;
    s->e_prev_q22 = ed_q22;
    /* D[n] = ad D[n-1] + kd de; both products fit in int64 (< 2^62). */
    const int64_t d_decay = q_rshift64_sym_fast(s->d_q22 * c->ad_q30, CTL_PID_AD_Q);
    const int64_t d_new = q_rshift64_sym_fast(de * (int64_t)c->kd_q16, CTL_PID_KD_Q);
    /* +-2^32 in Q22 is +-1024 output units, far beyond any limit, and keeps
     * d * ad below 2^62 on the next tick. */
    s->d_q22 = q_clamp64(d_decay + d_new, -((int64_t)1 << 32),
                         (int64_t)1 << 32);

    /* The shifts below cannot saturate, so they are plain products (the
     * tick's cost, docs/firmware.md): an int32 limit times 2^28 is below
     * 2^59, and |hi - pd| <= 2^31 + 2^31 + 2^32 = 2^33 times 2^28 is below
     * 2^61 (|p| < 2^31, |d| <= 2^32). */
    const int64_t lo_acc = (int64_t)lo_q22 * Q_ONE(CTL_PID_KI_Q);
    const int64_t hi_acc = (int64_t)hi_q22 * Q_ONE(CTL_PID_KI_Q);

    /* Conditional integration: an increment that would push the unclipped
     * output beyond the limit it pushes towards is cut so the output lands
     * exactly on the limit (never further), and never undoes integral
     * already held. i_acc is within [lo_acc, hi_acc] (|.| < 2^59, also
     * after ctl_pid_preload) and |di| < 2^31 * 2^31: the sum cannot
     * overflow. */
    const int64_t di = (int64_t)c->ki_q28 * (int64_t)e_q22; /* Q50 */
    const int64_t i_try = s->i_acc + di;
    const int64_t pd = (int64_t)p + s->d_q22;
    const int64_t u_try = pd + q_rshift64_sym_fast(i_try, CTL_PID_KI_Q); /* < 2^63 - 2^27 */
    int64_t i_acc = i_try;
    if (di > 0 && u_try > hi_q22) {
        const int64_t i_room = (hi_q22 - pd) * Q_ONE(CTL_PID_KI_Q);
        i_acc = q_clamp64(i_room, s->i_acc, i_try);
    } else if (di < 0 && u_try < lo_q22) {
        const int64_t i_room = (lo_q22 - pd) * Q_ONE(CTL_PID_KI_Q);
        i_acc = q_clamp64(i_room, i_try, s->i_acc);
    }
    /* Moving limits: the integral alone never exceeds what can be output. */
    i_acc = q_clamp64(i_acc, lo_acc, hi_acc);
    s->i_acc = i_acc;

    /* i_acc in [lo 2^28, hi 2^28] rounds into [lo, hi]: no saturation. */
    const int32_t i = (int32_t)q_rshift64_sym_fast(i_acc, CTL_PID_KI_Q);
    const int64_t u = (int64_t)p + (int64_t)i + s->d_q22;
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
    out->d_q22 = q_sat32(s->d_q22);
    out->u_q22 = u_out;
    out->saturated = sat;
}
