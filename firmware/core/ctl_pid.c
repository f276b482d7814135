/* PID controller, see ctl_pid.h for the equations. */
#include "ctl_pid.h"

#include <math.h>

#include "q.h"

_Static_assert(CTL_PID_KI_ONE == Q_ONE(CTL_PID_KI_Q), "CTL_PID_KI_ONE is 2^CTL_PID_KI_Q");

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
