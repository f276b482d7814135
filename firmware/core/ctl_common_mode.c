/* Anti-slack and anti-overload common-mode terms; see ctl_common_mode.h. */
#include "ctl_common_mode.h"

#include "q.h"

int32_t ctl_antislack(const ctl_antislack_coef_t *c,
                      const ctl_softsat_coef_t *ss, int32_t fl_q22,
                      int32_t fr_q22)
{
    const int32_t deficit = q_sub(c->fmin_q22, q_min(fl_q22, fr_q22));
    return ctl_softsat(ss, q_mul(c->ks_q16, deficit, 16U));
}

int32_t ctl_antioverload(const ctl_antioverload_coef_t *c, int32_t fl_q22,
                         int32_t fr_q22)
{
    const int32_t margin = q_sub(c->fmax_q22, q_max(fl_q22, fr_q22));
    return q_min(0, q_mul(c->ko_q16, margin, 16U));
}
