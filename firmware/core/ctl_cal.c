/* Calibration and drive conversions; see ctl_cal.h. */
#include "ctl_cal.h"

#include "q.h"

int32_t ctl_cal_force(const ctl_cal_coef_t *c, unsigned ch, uint16_t code)
{
    const int64_t d = (int64_t)code - (int64_t)c->lc_off[ch];
    /* |d| < 2^17, |gain| < 2^31: product < 2^48; Q38 -> Q22. */
    return q_sat32(q_rshift64(d * (int64_t)c->lc_gain_q38[ch], 16U));
}

int32_t ctl_cal_voltage(const ctl_cal_coef_t *c, unsigned ch, uint16_t code)
{
    return q_sat32(q_rshift64((int64_t)code * (int64_t)c->v_gain_q32[ch], 16U));
}

int32_t ctl_cal_angle(const ctl_cal_coef_t *c, int32_t count)
{
    const int64_t d = (int64_t)count - (int64_t)c->enc_zero;
    /* |d| < 2^33, deg/count < 2 (Q30 < 2^31): product < 2^64 only if the
     * count runs 2^32 beyond zero; clip d first to keep it defined. */
    const int64_t dc = q_clamp64(d, -((int64_t)1 << 31), (int64_t)1 << 31);
    return q_sat32(q_rshift64(dc * (int64_t)c->deg_per_count_q30, 8U));
}

uint16_t ctl_cal_dac_code(const ctl_cal_coef_t *c, int32_t p_q22)
{
    if (p_q22 <= 0) {
        return 0U;
    }
    /* I^2 = P / Rnom: Q22 * Q32 = Q54, >> 6 -> Q48; sqrt -> Q24 A. */
    const int64_t i2_q48 = q_rshift64((int64_t)p_q22 * c->inv_rnom_q32, 6U);
    const int64_t i_q24 = (int64_t)q_isqrt64((uint64_t)i2_q48);
    /* code = I * codes/A: Q24 * Q12 = Q36; |I| < 2^8 A keeps it < 2^63. */
    const int64_t code = q_rshift64(i_q24 * (int64_t)c->code_per_a_q12, 36U);
    return (uint16_t)q_clamp64(code, 0, 4095);
}

int32_t ctl_cal_code_current(const ctl_cal_coef_t *c, uint16_t code)
{
    return q_sat32(q_rshift64((int64_t)code * (int64_t)c->a_per_code_q32, 8U));
}
