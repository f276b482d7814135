/* Raw codes <-> physical units through the per-channel calibration, and
 * power -> current -> DAC code (thesis 5.1.3: P = I^2 Rnom, then the
 * amplifier's transconductance). All integer; see ctl_config.h for the
 * coefficient formats.
 */
#ifndef CTL_CAL_H
#define CTL_CAL_H

#include <stdint.h>

#include "ctl_config.h"

/* Load cell: (code - offset) * gain -> Q22 N. */
int32_t ctl_cal_force(const ctl_cal_coef_t *c, unsigned ch, uint16_t code);

/* Wire voltage: code * gain -> Q16 V. */
int32_t ctl_cal_voltage(const ctl_cal_coef_t *c, unsigned ch, uint16_t code);

/* Encoder: (count - zero) * 360 / cpr -> Q22 degrees. */
int32_t ctl_cal_angle(const ctl_cal_coef_t *c, int32_t count);

/* Power (Q22 W, >= 0) -> DAC code for I = sqrt(P / Rnom), rounded (the
 * square root is taken in Q4, so the code is within 0.5 + 1/16 of exact)
 * and clipped to the 12-bit range. */
uint16_t ctl_cal_dac_code(const ctl_cal_coef_t *c, int32_t p_q22);

/* DAC code -> the current the amplifier delivers, Q24 A. */
int32_t ctl_cal_code_current(const ctl_cal_coef_t *c, uint16_t code);

#endif
