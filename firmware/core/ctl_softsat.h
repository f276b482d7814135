/* Soft saturation, thesis eq. 6.2 (fig. 6.4): a quadratic spline that
 * splits the signed differential power into a non-negative wire power with
 * a continuous slope:
 *   S(p) = 0                     p <= -4a
 *        = (p + 4a)^2 / (16 a)   -4a < p <= 4a
 *        = p                     p > 4a
 * Value and slope match at both breakpoints (S(-4a) = 0, S'(-4a) = 0,
 * S(4a) = 4a, S'(4a) = 1). Powers in Q22 W.
 */
#ifndef CTL_SOFTSAT_H
#define CTL_SOFTSAT_H

#include <stdint.h>

#include "q.h"

typedef struct {
    int32_t four_a_q22;    /* 4a, W */
    int32_t inv_16a_q30;   /* 1 / (16 a), 1/W */
} ctl_softsat_coef_t;

/* a_w > 0; returns -1 when a is out of the representable range. */
int ctl_softsat_design(ctl_softsat_coef_t *c, double a_w);

static inline int32_t ctl_softsat(const ctl_softsat_coef_t *c, int32_t p_q22)
{
    if (p_q22 <= -c->four_a_q22) {
        return 0;
    }
    if (p_q22 > c->four_a_q22) {
        return p_q22;
    }
    /* t in (0, 8a]. Both products are of positive values below 2^62 with
     * results below 2^31 (a <= 2.5 W: t^2 < 2^52.7, t2 < 2^30.7; 1/(16a)
     * < 2^31 in Q30 for a >= 0.032 W, ctl_softsat_design; s <= 4a):
     * q_mul_pos. */
    const int32_t t = p_q22 + c->four_a_q22;
    const int32_t t2 = q_mul_pos(t, t, 22U);
    const int32_t s = q_mul_pos(t2, c->inv_16a_q30, 30U);
    /* Rounding can put s a hair above p near p = 4a or below 0 near -4a;
     * keep the spline inside its bounds so S stays monotone. The upper
     * bound max(p, 4a) is 4a here (p <= 4a on this path), so it is 4a
     * itself, without the max. */
    return q_clamp(s, 0, c->four_a_q22);
}

/* S(p) for one wire and S(-p) for the other (fig. 6.3's split of the
 * differential power). The two halves of the spline are mirror images:
 * (4a + p)^2 - (4a - p)^2 = 16 a p, so S(p) - S(-p) = p for every p (and
 * outside (-4a, 4a] one side is p or -p, the other 0), and S(-p) =
 * S(p) - p carries exactly S(p)'s rounding: one spline evaluation for
 * both wires. The clamp at 0 keeps a
 * rounding of S(p) just below p (near p = 4a) from giving a negative
 * power. */
static inline int32_t ctl_softsat_pair(const ctl_softsat_coef_t *c, int32_t p_q22,
                                       int32_t *sat_neg_q22)
{
    const int32_t sat_pos = ctl_softsat(c, p_q22);
    *sat_neg_q22 = q_max(q_sub(sat_pos, p_q22), 0);
    return sat_pos;
}

#endif
