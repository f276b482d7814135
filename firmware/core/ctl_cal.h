/* Raw codes <-> physical units through the per-channel calibration, and
 * power -> current -> DAC code (thesis 5.1.3: P = I^2 Rnom, then the
 * amplifier's transconductance). All integer; see ctl_config.h for the
 * coefficient formats.
 *
 * static inline: the tick calls each of these once or twice per channel,
 * and a call costs more than most of the bodies (docs/firmware.md, "ISR
 * cost").
 */
#ifndef CTL_CAL_H
#define CTL_CAL_H

#include <stdint.h>

#include "ctl_config.h"
#include "q.h"

/* Load cell: (code - offset) * gain -> Q22 N. */
static inline int32_t ctl_cal_force(const ctl_cal_coef_t *c, unsigned ch, uint16_t code)
{
    const int32_t d = (int32_t)code - (int32_t)c->lc_off[ch];
    /* |d| <= 65535 (code and offset are both in [0, 65535], the offset by
     * cal.lc_*_offset's range) and |gain| < 2^31 (it fits Q38:
     * ctl_config_compile): |product| <= 2^47 - 2^31 - 65535, so the rounded
     * Q22 value is below 2^31 - 2^15 and needs no saturation. The bounds
     * here and below keep every product inside q_rshift64_sym_fast's
     * precondition (q_rshift64_sym's values, branch-free); q_mul64_sym is that
     * rounding for two int32 factors, one SMLAL. */
    return (int32_t)q_mul64_sym(d, c->lc_gain_q38[ch], 16U);
}

/* Wire voltage: code * gain -> Q16 V. */
static inline int32_t ctl_cal_voltage(const ctl_cal_coef_t *c, unsigned ch, uint16_t code)
{
    /* code < 2^16 and 0 < gain <= 0.01 V/code (cal.v_*_gain's range,
     * Q32 < 2^26): a positive product below 2^42, result below 2^26. */
    return q_mul_pos((int32_t)code, c->v_gain_q32[ch], 16U);
}

/* ctl_cal_angle's accumulator start, worked out at configuration time:
 * 2^63 + 127 - zero deg mod 2^64 (the product's two's complement, taken
 * as uint64: no signed overflow; |zero deg| < 2^62). */
static inline uint64_t ctl_cal_angle_bias(int32_t zero, int32_t deg_per_count_q30)
{
    const int64_t zd = (int64_t)zero * (int64_t)deg_per_count_q30;
    return (((uint64_t)1 << 63U) + 127U) - (uint64_t)zd;
}

/* Encoder: (count - zero) * 360 / cpr -> Q22 degrees. */
static inline int32_t ctl_cal_angle(const ctl_cal_coef_t *c, int32_t count)
{
    /* Both int32: |d| < 2^32. 0 < deg/count <= 360/256 (cal.enc_cpr's
     * range, Q30 < 2^31): |product| < 2^63 - 2^32, inside
     * q_rshift64_sym_fast's precondition. (Where |d| >= 2^31 the result
     * saturates: deg/count >= 360/1e6, Q30 > 2^18, puts it above 2^41.) */
    /* The product d * deg/count formed as count * deg - zero * deg: two
     * int32 x int32 products (each below 2^62 in magnitude, two SMULLs)
     * whose exact difference is the same integer; the 33-bit d would take
     * a 64 x 32-bit multiply (three multiplies and the widening). */
    /* The zero's product and the offset come precomputed (angle_bias =
     * 2^63 + 127 - zero deg, ctl_cal_angle_bias), so the sum is one SMLAL:
     * acc = x + 2^63 + 127 exactly, in [2^32, 2^64 - 2^32) as |x| <
     * 2^63 - 2^32. q_rshift64_sym_fast(x, 8) is floor((x + 2^63 + 128 -
     * [x < 0]) / 2^8) - 2^55. acc's top bit is 1 - [x < 0] except for
     * x in [-127, -1], where it is 1; there floor((x + 128) / 2^8) and
     * floor((x + 127) / 2^8) are both 0. So the biased sum is
     * acc + (acc >> 63) (no wrap: acc < 2^64 - 2^32); tests/core/test_cal.c
     * checks x around 0 and the rest against the widened form. */
    const int64_t prod = (int64_t)count * (int64_t)c->deg_per_count_q30;
    const uint64_t acc = c->angle_bias + (uint64_t)prod;
    const uint64_t u = acc + (acc >> 63U);
    const uint64_t floor_biased = u >> 8U;
    const int64_t bias_out = INT64_C(36028797018963968); /* 2^63 >> 8 = 2^55 */
    return q_sat32((int64_t)floor_biased - bias_out);
}

/* Power (Q22 W, >= 0) -> DAC code for I = sqrt(P / Rnom), rounded (the
 * square root is taken in Q4, so the code is within 0.5 + 1/16 of exact)
 * and clipped to the 12-bit range. */
static inline uint16_t ctl_cal_dac_code(const ctl_cal_coef_t *c, int32_t p_q22)
{
    if (p_q22 <= 0) {
        return 0U;
    }
    if (p_q22 >= c->p_fs_q22) {
        return 4095U;
    }
    /* code = sqrt(P / Rnom) * 4095 / I_fs, i.e. code^2 = P * (4095/I_fs)^2
     * / Rnom. Below full scale code^2 < 4095^2 < 2^24, so code^2 in Q8
     * fits 32 bits and a 32-bit square root gives the code in Q4:
     * P (Q22) * C (Q16) = Q38, >> 30 -> Q8, rounded half up (for this
     * positive value the same as ties away from zero). P_fs * C =
     * 4095^2 * 2^38 < 2^62 and both factors are positive (P > 0 here, C > 0
     * by construction), so the product and its rounding are taken
     * unsigned: one UMULL and one MLA for C's high word, without the
     * signed form's sign extension of P (an ASR and an MLA more), and the
     * same bits as q_rshift64_half_up_fast of the signed product. */
    const uint64_t code2_q38 = (uint64_t)(uint32_t)p_q22 * (uint64_t)c->code2_per_w_q16;
    const uint32_t code2_q8 = (uint32_t)((code2_q38 + ((uint64_t)1 << 29)) >> 30);
    /* No clip at 4095 is needed: P <= P_fs - 1 with P_fs = round(Pw 2^22)
     * and C = round(4095^2 2^16 / Pw) (ctl_config_compile; Pw the full-scale
     * power in W, below 512 where it fits Q22) give P C <= (Pw 2^22 - 1/2)
     * (4095^2 2^16 / Pw + 1/2) < 4095^2 2^38 + 2^30; where P_fs does not
     * fit (INT32_MAX), Pw >= 512 and P < 2^31 give the same bound. So
     * code2_q8 <= 4095^2 2^8 + 1, its root in Q4 is at most 65520 and the
     * rounded code at most (65520 + 8) >> 4 = 4095 (tests/core/test_cal.c
     * checks it against the clipped form). */
    const uint32_t code_q4 = q_isqrt32(code2_q8);
    return (uint16_t)((code_q4 + 8U) >> 4);
}

/* DAC code -> the current the amplifier delivers, Q24 A. */
static inline int32_t ctl_cal_code_current(const ctl_cal_coef_t *c, uint16_t code)
{
    /* code < 2^12 and 0 < A/code <= 2 A / 4095 (cal.dac_fs_a's range,
     * Q32 < 2^22): a positive product below 2^34, result below 2^26. */
    return q_mul_pos((int32_t)code, c->a_per_code_q32, 8U);
}

#endif
