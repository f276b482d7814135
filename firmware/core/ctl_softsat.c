/* Soft saturation, thesis eq. 6.2; see ctl_softsat.h. */
#include "ctl_softsat.h"

#include <math.h>

#include "q.h"

int ctl_softsat_design(ctl_softsat_coef_t *c, double a_w)
{
    /* 4a must fit Q22 with headroom for t^2 (8a)^2 < 2^9 W^2: a < 2.8 W.
     * 1/(16a) must fit Q30 (< 2): a > 1/32 W. */
    if (!(a_w >= 0.032) || !(a_w <= 2.5)) {
        return -1;
    }
    c->four_a_q22 = (int32_t)lround(4.0 * a_w * 4194304.0);
    c->inv_16a_q30 = (int32_t)lround(1073741824.0 / (16.0 * a_w));
    return 0;
}

int32_t ctl_softsat(const ctl_softsat_coef_t *c, int32_t p_q22)
{
    if (p_q22 <= -c->four_a_q22) {
        return 0;
    }
    if (p_q22 > c->four_a_q22) {
        return p_q22;
    }
    /* t in (0, 8a]; t^2 in Q22 stays below 2^31 for a <= 2.5 W. */
    const int32_t t = p_q22 + c->four_a_q22;
    const int32_t t2 = q_mul(t, t, 22U);
    const int32_t s = q_mul(t2, c->inv_16a_q30, 30U);
    /* Rounding can put s a hair above p near p = 4a or below 0 near -4a;
     * keep the spline inside its bounds so S stays monotone. */
    return q_clamp(s, 0, q_max(p_q22, c->four_a_q22));
}
