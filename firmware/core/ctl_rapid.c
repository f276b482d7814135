/* Rapid heating, thesis eq. 6.3; see ctl_rapid.h. */
#include "ctl_rapid.h"

#include <math.h>

#include "q.h"

int ctl_rapid_design(ctl_rapid_coef_t *c, double plo_w, double phi_w,
                     double rt_ohm, double rramp_ohm, double p_trust_w,
                     double r_nom_ohm)
{
    if (!(plo_w >= 0.0) || !(phi_w >= plo_w) || !(phi_w < 500.0) ||
        !(rt_ohm > 0.0) || !(rramp_ohm > rt_ohm) || !(rramp_ohm < 30000.0) ||
        !(p_trust_w >= 0.0) || !(r_nom_ohm > 0.0)) {
        return -1;
    }
    /* The ramp's slope must fit Q22 W/ohm (< 512 W/ohm): a ramp of 0.1 ohm
     * over 57.6 W is 576 W/ohm, a set to refuse, not to wrap. */
    const double slope = (phi_w - plo_w) / (rramp_ohm - rt_ohm);
    if (!(slope < 511.0)) {
        return -1;
    }
    c->plo_q22 = (int32_t)lround(plo_w * 4194304.0);
    c->phi_q22 = (int32_t)lround(phi_w * 4194304.0);
    c->rt_q16 = (int32_t)lround(rt_ohm * 65536.0);
    c->rramp_q16 = (int32_t)lround(rramp_ohm * 65536.0);
    c->slope_q22 = (int32_t)lround(slope * 4194304.0);
    c->plo_acc_q38 = ((uint64_t)(uint32_t)c->plo_q22 << 16U) + 32768U;
    /* I = sqrt(P / Rnom): the current at which the power reaches p_trust. */
    c->i_trust_q24 = (int32_t)lround(sqrt(p_trust_w / r_nom_ohm) * 16777216.0);
    if (c->i_trust_q24 < 1) {
        c->i_trust_q24 = 1;
    }
    /* Plausible window: a wire's R is within a factor 4 of nominal; beyond
     * it is an open or a short (the supervisor flags those), never a
     * licence to heat at Phi. Below Rt eq. 6.3 gives Plo anyway, so the
     * low end and Rt are one bound, r_floor: the tick compares once. */
    const int32_t r_lo_q16 = (int32_t)lround(r_nom_ohm / 4.0 * 65536.0);
    c->r_floor_q16 = (r_lo_q16 > c->rt_q16) ? r_lo_q16 : c->rt_q16;
    c->r_hi_q16 = (int32_t)lround(fmin(r_nom_ohm * 4.0, 32000.0) * 65536.0);
    return 0;
}

/* q_div_sym(V 2^24, I) for every input; the saturated case of the
 * tick's range (0 < I < 2^24, 0 <= V, V >= 128 I: R >= 2^31) without its
 * division. */
int32_t ctl_rapid_resistance_slow(int32_t v_q16, int32_t i_q24)
{
    int32_t r_q16;
    if ((v_q16 >= 0) && (i_q24 > 0) && (i_q24 < 0x01000000)
        && ((uint32_t)v_q16 >= ((uint32_t)i_q24 << 7))) {
        r_q16 = INT32_MAX;
    } else {
        r_q16 = q_div_sym((int64_t)v_q16 * (int64_t)0x01000000, i_q24);
    }
    return r_q16;
}
