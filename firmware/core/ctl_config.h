/* A validated parameter set compiled to the integer coefficients the tick
 * uses. Compiling is the validation: a set that does not compile (a value
 * out of range, Rt >= Rramp, a gain that overflows its Q format) returns an
 * error naming the offending key and produces nothing, so the running
 * configuration is never touched by a bad set.
 */
#ifndef CTL_CONFIG_H
#define CTL_CONFIG_H

#include <stdint.h>

#include "ctl_common_mode.h"
#include "ctl_filter.h"
#include "ctl_params.h"
#include "ctl_pid.h"
#include "ctl_rapid.h"
#include "ctl_softsat.h"
#include "sup_supervisor.h"

typedef struct {
    int32_t lc_off[2];          /* load-cell zero, ADC code */
    int32_t lc_gain_q38[2];     /* N per code, Q38 */
    int32_t v_gain_q32[2];      /* V per code, Q32 */
    int32_t enc_zero;           /* count */
    int32_t deg_per_count_q30;  /* degrees per count, Q30 */
    /* 2^63 + 127 - enc_zero deg_per_count mod 2^64, ctl_cal_angle's accumulator
     * start (ctl_cal_angle_bias, at ctl_config_compile) */
    uint64_t angle_bias;
    int32_t a_per_code_q32;     /* A per DAC code, Q32 */
    int64_t code2_per_w_q16;    /* (4095 / I_fs)^2 / Rnom, codes^2 per W, Q16 */
    int32_t p_fs_q22;           /* power at DAC full scale, I_fs^2 Rnom, W */
} ctl_cal_coef_t;

typedef struct {
    ctl_filter_coef_t filter;
    ctl_pid_coef_t force_pid;
    ctl_pid_coef_t pos_pid;
    ctl_softsat_coef_t softsat;
    ctl_antislack_coef_t antislack;
    ctl_antioverload_coef_t antioverload;
    ctl_rapid_coef_t rapid;
    ctl_cal_coef_t cal;
    sup_cfg_t sup;
    int32_t single_pmax_q22;
    int32_t pos_fmax_q22;
    int32_t fover_q22;
    /* ctl_step's overforce trip as a window on the raw load-cell code:
     * code is in range (below fover in magnitude and off both rails) iff
     * (uint32)(code - lc_ok_lo) <= lc_ok_span (ctl_config_compile) */
    uint32_t lc_ok_lo[2];
    uint32_t lc_ok_span[2];
    int32_t force_dw_q16;       /* derivative set-point weight, force modes */
    int32_t pos_force_dw_q16;   /* the same for the inner loop in pos mode */
    int32_t pos_ref_alpha_q30;  /* Ts / (pos.reftf + Ts): reference low-pass */
    uint8_t antislack_on;
    uint8_t ao_mode;            /* 0 off, 1 thesis, 2 inside */
    uint32_t rate_hz;
} ctl_cfg_t;

/* Compile p into cfg (NULL: validate only). On error returns the code,
 * sets *bad_key to the index of the first offending parameter and leaves
 * cfg untouched. */
prm_err_t ctl_config_compile(const ctl_params_t *p, ctl_cfg_t *cfg,
                             int *bad_key);

#endif
