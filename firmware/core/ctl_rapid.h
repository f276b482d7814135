/* Rapid heating, thesis eq. 6.3 (fig. 6.13): the power ceiling of a wire as
 * a function of its measured resistance R = V / I.
 *   Pmax = Plo                                   R < Rt
 *        = Plo + (Phi - Plo)(R - Rt)/(Rramp - Rt) Rt <= R < Rramp
 *        = Phi                                    R >= Rramp
 * Where R cannot be trusted (current too small to measure V/I, thesis
 * 6.3.2: below ~0.1 W; or a non-physical value) the answer is Plo, the
 * power that cannot overheat the wire even if applied indefinitely.
 */
#ifndef CTL_RAPID_H
#define CTL_RAPID_H

#include <stdint.h>

#include "q.h"

typedef struct {
    int32_t plo_q22, phi_q22;    /* W */
    int32_t rt_q16, rramp_q16;   /* ohm */
    int32_t slope_q22;           /* (Phi - Plo)/(Rramp - Rt), W/ohm */
    int32_t i_trust_q24;         /* smallest current for a valid R, A */
    int32_t r_lo_q16, r_hi_q16;  /* physically plausible R window, ohm */
} ctl_rapid_coef_t;

int ctl_rapid_design(ctl_rapid_coef_t *c, double plo_w, double phi_w,
                     double rt_ohm, double rramp_ohm, double p_trust_w,
                     double r_nom_ohm);

/* R in Q16 ohm from V (Q16 V) and the current that was flowing (Q24 A).
 * Returns -1 (untrusted) when I is below the trust level. */
static inline int32_t ctl_rapid_resistance(const ctl_rapid_coef_t *c, int32_t v_q16,
                             int32_t i_q24)
{
    if (i_q24 < c->i_trust_q24) {
        return -1;
    }
    /* R_q16 = V_q16 * 2^24 / I_q24, rounded half away from zero (as
     * q_div_round). The tick's case, V >= 0 and I < 1 A (I_q24 < 2^24),
     * is a long division of V by I in 32-bit words: V / I, then three
     * 8-bit digits of the 24 zero bits below V (each remainder < I < 2^24,
     * so remainder * 2^8 fits 32 bits). A first quotient >= 2^7 means
     * R >= 2^31: saturated, as q_div_round saturates. This is
     * q_div_round's four-UDIV path with the dividend's known zero bits and
     * signs folded in (no 64-bit shifts or magnitudes; docs/firmware.md,
     * ISR cost round 2); anything else takes q_div_round itself. */
    int32_t r_q16;
    if ((v_q16 < 0) || (i_q24 <= 0) || (i_q24 >= 0x01000000)) {
        r_q16 = q_div_round((int64_t)v_q16 * ((int64_t)1 << 24), i_q24);
    } else {
        const uint32_t d = (uint32_t)i_q24; /* >= 1 */
        uint32_t q = (uint32_t)v_q16 / d;
        if (q >= 128U) {
            r_q16 = INT32_MAX;
        } else {
            uint32_t r = (uint32_t)v_q16 - (q * d);
            for (unsigned k = 0U; k < 3U; ++k) {
                const uint32_t n = r << 8;
                const uint32_t qd = n / d;
                r = n - (qd * d);
                q = (q << 8) | qd;
            }
            /* q < 2^31 here, so q + 1 <= 2^31 cannot wrap. */
            if (r >= (d - r)) {
                ++q;
            }
            r_q16 = (q > (uint32_t)INT32_MAX) ? INT32_MAX : (int32_t)q;
        }
    }
    return r_q16;
}

/* Ceiling in Q22 W for a resistance (Q16 ohm, or -1 = untrusted). */
static inline int32_t ctl_rapid_pmax(const ctl_rapid_coef_t *c, int32_t r_q16)
{
    if (r_q16 < c->r_lo_q16 || r_q16 > c->r_hi_q16 || r_q16 < c->rt_q16) {
        return c->plo_q22;
    }
    if (r_q16 >= c->rramp_q16) {
        return c->phi_q22;
    }
    /* (R - Rt) in Q16 times slope in Q22 W/ohm -> Q22 W. Here
     * 0 <= R - Rt < Rramp - Rt and slope >= 0 (Plo <= Phi, Rt < Rramp:
     * ctl_config_compile), so ramp < Phi - Plo: q_mul_pos. */
    const int32_t ramp = q_mul_pos(r_q16 - c->rt_q16, c->slope_q22, 16U);
    return q_min(q_add(c->plo_q22, ramp), c->phi_q22);
}

#endif
