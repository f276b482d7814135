/* Calibration procedures: each turns a batch of raw samples into
 * calibration parameters and refuses a result that is not plausible (out
 * of range, or not repeatable across the samples) before anything is
 * stored. Main loop only; doubles are fine here.
 *
 * The procedures (docs/calibration.md walks through them on the bed):
 *  - load-cell tare (no load) and span (a known mass hung on the cell);
 *  - amplifier transconductance against a known resistance;
 *  - cold wire resistance R0 at a low current, from which rapid heating's
 *    Rt and Rramp follow as the thesis chose them (6.3.2);
 *  - encoder zero at the pendulum's rest position.
 */
#ifndef CAL_PROC_H
#define CAL_PROC_H

#include <stddef.h>
#include <stdint.h>

#include "ctl_params.h"

/* The plausibility limits (their sources in docs/calibration.md), one
 * definition for the checks and for what the tools print. */
#define CAL_MIN_SAMPLES 50U
#define CAL_LC_MID_CODE 32768.0       /* zero force at mid-scale of +-9 N */
#define CAL_TARE_MAX_DEV_CODES 4096.0 /* 1.1 N of offset */
#define CAL_TARE_STD_CODES 10.0       /* default noise limit of a tare: 2.7 mN */
#define CAL_LC_GAIN_NOMINAL (18.0 / 65536.0) /* N/code: +-9 N over 16 bits */
#define CAL_GAIN_TOL 0.2              /* +-20 % of nominal, span and amplifier */
#define CAL_SPAN_MIN_CODES 100.0      /* the known mass must move the reading */
#define CAL_AMP_FS_NOMINAL_A 0.8      /* amplifier current at DAC code 4095 */
#define CAL_REPEAT_REL 0.005          /* voltage samples repeat to 0.5 % */
#define CAL_R0_MIN_OHM 30.0
#define CAL_R0_MAX_OHM 300.0
#define CAL_ENC_MAX_MOVE 2            /* counts: the pendulum is at rest */

typedef enum {
    CAL_OK = 0,
    CAL_E_SAMPLES = 1,   /* too few samples */
    CAL_E_NOISY = 2,     /* samples not repeatable enough */
    CAL_E_RANGE = 3,     /* result outside its plausible range */
    CAL_E_SPAN = 4       /* the span would put 9 N beyond the ADC range */
} cal_err_t;

typedef struct {
    double mean;
    double std;
    double min, max;
} cal_stats_t;

cal_stats_t cal_stats_u16(const uint16_t *x, size_t n);

/* Tare: the zero-load code of load cell ch (0 left, 1 right). Refused when
 * the spread exceeds max_std_codes or the offset is more than 4096 codes
 * (1.1 N) from mid-scale. On success sets cal.lc_?_offset in p. */
cal_err_t cal_tare(ctl_params_t *p, unsigned ch, const uint16_t *codes, size_t n,
                   double max_std_codes, cal_stats_t *st);

/* Span: codes read with a known mass hung on the tared cell. gain =
 * m g / (code - offset) N/code; refused beyond +-20 % of the nominal
 * 18 N / 2^16, or if +-fover would fall outside the 16-bit range. */
cal_err_t cal_span(ctl_params_t *p, unsigned ch, const uint16_t *codes, size_t n,
                   double mass_kg, double max_std_codes, cal_stats_t *st);

/* Amplifier: DAC code `dac` drives a known resistance r_known (ohm); v_codes
 * are the wire-voltage ADC codes. I = V / R, full scale = I * 4095 / dac,
 * refused beyond +-20 % of the nominal 0.8 A. */
cal_err_t cal_amp_gain(ctl_params_t *p, unsigned ch, uint16_t dac, double r_known,
                       const uint16_t *v_codes, size_t n, cal_stats_t *st);

/* Cold resistance from voltage codes at DAC code `dac` (a low current,
 * about 0.05 A, that does not heat the wire): R0 = V / I. Refused if not
 * repeatable to 0.5 % or outside 30-300 ohm. Sets rapid.rt and rapid.rramp
 * for the pair from the smaller R0 (the stricter):
 *   Rt = 1.05 * (81.4 / 94) * R0     the hot resistance plus 5 % (6.3.2)
 *   Rramp = Rt + (5 / 94) * R0       the thesis's 85 -> 90 ohm ramp, scaled
 * (for the thesis's R0 = 94 ohm: Rt = 85.5 ohm, Rramp = 90.5 ohm). */
cal_err_t cal_cold_resistance(ctl_params_t *p, uint16_t dac,
                              const uint16_t *v_left, const uint16_t *v_right,
                              size_t n, double r0_out[2]);

/* Encoder zero: counts at rest; refused if they move by more than 2. */
cal_err_t cal_encoder_zero(ctl_params_t *p, const int32_t *counts, size_t n);

const char *cal_strerror(cal_err_t e);

#endif
