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
int32_t ctl_rapid_resistance(const ctl_rapid_coef_t *c, int32_t v_q16,
                             int32_t i_q24);

/* Ceiling in Q22 W for a resistance (Q16 ohm, or -1 = untrusted). */
int32_t ctl_rapid_pmax(const ctl_rapid_coef_t *c, int32_t r_q16);

#endif
