/* Parameter set -> integer coefficients (main loop, configuration time). */
#include "ctl_config.h"

#include "ctl_cal.h"

#include <math.h>
#include <string.h>

static int32_t s_q(double v, unsigned q)
{
    return (int32_t)lround(v * ldexp(1.0, (int)q));
}

/* A load-cell code whose force is below fover in magnitude (ctl_step's
 * trip, without the rails). */
static int s_lc_in_range(const ctl_cal_coef_t *cal, unsigned ch, int32_t fover_q22,
                         uint32_t code)
{
    const int32_t f = ctl_cal_force(cal, ch, (uint16_t)code);
    return (f < fover_q22) && (f > -fover_q22);
}

/* ctl_step's overforce trip (|F| >= fover, or the code at either rail) as
 * one window on the code, [lo, lo + span]: F = round((code - off) gain /
 * 2^16) is monotone in code (a rounding to nearest of a linear function),
 * so the codes in range form an interval, and it holds code = off (F = 0,
 * fover > 0). Its ends are found by bisection on either side of off, then
 * the rails 0 and 65535 are cut off; with nothing left (an offset at a
 * rail and a range of one code), lo = 2^16 and span 0, so every code
 * trips. tests/core/test_step.c checks the window against the force test
 * it stands for, for every code. */
static void s_lc_ok_window(const ctl_cal_coef_t *cal, unsigned ch, int32_t fover_q22,
                           uint32_t *lo, uint32_t *span)
{
    const uint32_t off = (uint32_t)cal->lc_off[ch];
    uint32_t a = 0U;
    uint32_t b = off;
    while (a < b) {
        const uint32_t mid = (a + b) / 2U;
        if (s_lc_in_range(cal, ch, fover_q22, mid) != 0) {
            b = mid;
        } else {
            a = mid + 1U;
        }
    }
    uint32_t first = a;
    a = off;
    b = 65535U;
    while (a < b) {
        const uint32_t mid = (a + b + 1U) / 2U;
        if (s_lc_in_range(cal, ch, fover_q22, mid) != 0) {
            a = mid;
        } else {
            b = mid - 1U;
        }
    }
    uint32_t last = a;
    first = (first < 1U) ? 1U : first;
    last = (last > 65534U) ? 65534U : last;
    if (first <= last) {
        *lo = first;
        *span = last - first;
    } else {
        *lo = 65536U;
        *span = 0U;
    }
}

static int s_fits(double v, unsigned q)
{
    return fabs(v * ldexp(1.0, (int)q)) < 2147483647.0;
}

#define P(id) ((double)p->v[CTL_P_##id])
#define FAIL(id)                    \
    do {                            \
        *bad_key = (int)CTL_P_##id; \
        return PRM_E_INCONSISTENT;  \
    } while (0)

prm_err_t ctl_config_compile(const ctl_params_t *p, ctl_cfg_t *cfg,
                             int *bad_key)
{
    ctl_cfg_t c;
    memset(&c, 0, sizeof c);

    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        const prm_err_t e = prm_check(&ctl_param_defs[i], p->v[i]);
        if (e != PRM_OK) {
            *bad_key = i;
            return e;
        }
    }
    const double rate = P(RATE);
    c.rate_hz = (uint32_t)rate;

    /* Filter: Nyquist and a margin so the pre-warp stays well-conditioned. */
    if (P(FILTER_WC) > 0.8 * 3.14159265358979 * rate ||
        ctl_filter_design(&c.filter, P(FILTER_WC), rate) != 0) {
        FAIL(FILTER_WC);
    }
    switch (ctl_pid_design(&c.force_pid, P(FORCE_KP), P(FORCE_TI),
                           P(FORCE_TD), P(FORCE_TF), rate)) {
    case 0:
        break;
    case CTL_PID_E_KI:
        FAIL(FORCE_TI);
    case CTL_PID_E_KD:
        FAIL(FORCE_TD);
    default:
        FAIL(FORCE_KP);
    }
    switch (ctl_pid_design(&c.pos_pid, P(POS_KP), P(POS_TI), P(POS_TD),
                           P(POS_TF), rate)) {
    case 0:
        break;
    case CTL_PID_E_KI:
        FAIL(POS_TI);
    case CTL_PID_E_KD:
        FAIL(POS_TD);
    default:
        FAIL(POS_KP);
    }
    if (ctl_softsat_design(&c.softsat, P(SOFTSAT_A)) != 0) {
        FAIL(SOFTSAT_A);
    }
    if (!(P(RAPID_RT) < P(RAPID_RRAMP))) {
        FAIL(RAPID_RT);
    }
    if (!(P(RAPID_PLO) <= P(RAPID_PHI))) {
        FAIL(RAPID_PLO);
    }
    if (ctl_rapid_design(&c.rapid, P(RAPID_PLO), P(RAPID_PHI), P(RAPID_RT),
                         P(RAPID_RRAMP), P(RAPID_PTRUST), P(DRIVE_RNOM)) != 0) {
        FAIL(RAPID_RRAMP); /* the ramp (Phi - Plo)/(Rramp - Rt) is too steep */
    }
    if (!(P(ANTISLACK_FMIN) < P(AO_FMAX))) {
        FAIL(ANTISLACK_FMIN);
    }
    if (!(P(AO_FMAX) < P(SUP_FOVER))) {
        FAIL(AO_FMAX);
    }
    c.antislack.fmin_q22 = s_q(P(ANTISLACK_FMIN), 22U);
    c.antislack.ks_q16 = s_q(P(ANTISLACK_KS), 16U);
    c.antislack_on = (uint8_t)P(ANTISLACK_EN);
    c.antioverload.fmax_q22 = s_q(P(AO_FMAX), 22U);
    c.antioverload.ko_q16 = s_q(P(AO_KO), 16U);
    c.ao_mode = (uint8_t)P(AO_MODE);
    c.single_pmax_q22 = s_q(P(SINGLE_PMAX), 22U);
    c.pos_fmax_q22 = s_q(P(POS_FMAX), 22U);
    c.fover_q22 = s_q(P(SUP_FOVER), 22U);
    c.force_dw_q16 = s_q(P(FORCE_DW), 16U);
    c.pos_force_dw_q16 = s_q(P(POS_FORCE_DW), 16U);
    c.pos_ref_alpha_q30 = s_q(1.0 / (1.0 + P(POS_REFTF) * rate), 30U);

    /* Calibration. */
    const double lc_gain[2] = {P(CAL_LC_L_GAIN), P(CAL_LC_R_GAIN)};
    const double lc_off[2] = {P(CAL_LC_L_OFF), P(CAL_LC_R_OFF)};
    const double v_gain[2] = {P(CAL_V_L_GAIN), P(CAL_V_R_GAIN)};
    for (int ch = 0; ch < 2; ++ch) {
        if (lc_gain[ch] == 0.0 || !s_fits(lc_gain[ch], 38U)) {
            *bad_key = (ch == 0) ? (int)CTL_P_CAL_LC_L_GAIN
                                 : (int)CTL_P_CAL_LC_R_GAIN;
            return PRM_E_INCONSISTENT;
        }
        c.cal.lc_gain_q38[ch] = s_q(lc_gain[ch], 38U);
        c.cal.lc_off[ch] = (int32_t)lround(lc_off[ch]);
        c.cal.v_gain_q32[ch] = s_q(v_gain[ch], 32U);
    }
    c.cal.enc_zero = (int32_t)P(CAL_ENC_ZERO);
    c.cal.deg_per_count_q30 = s_q(360.0 / P(CAL_ENC_CPR), 30U);
    c.cal.angle_bias = ctl_cal_angle_bias(c.cal.enc_zero, c.cal.deg_per_count_q30);
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        s_lc_ok_window(&c.cal, ch, c.fover_q22, &c.lc_ok_lo[ch], &c.lc_ok_span[ch]);
    }
    const double fs = P(CAL_DAC_FS);
    c.cal.a_per_code_q32 = s_q(fs / 4095.0, 32U);
    c.cal.code2_per_w_q16 =
        llround(4095.0 * 4095.0 / (fs * fs * P(DRIVE_RNOM)) * 65536.0);
    const double p_fs = fs * fs * P(DRIVE_RNOM);
    c.cal.p_fs_q22 = s_fits(p_fs, 22U) ? s_q(p_fs, 22U) : INT32_MAX;

    /* Supervisor (sup_supervisor.h); the durations become tick counts. */
    if (!(P(SUP_VSUP_MIN) <= P(SUP_VSUP_MAX))) {
        FAIL(SUP_VSUP_MIN);
    }
    if (!(P(SUP_R_SHORT) < P(SUP_R_OPEN))) {
        FAIL(SUP_R_SHORT);
    }
    c.sup.fover_q22 = c.fover_q22;
    c.sup.lc_jump_q22 = s_q(P(SUP_LC_JUMP), 22U);
    c.sup.stale_ticks = (uint16_t)P(SUP_STALE);
    c.sup.stuck_ticks = (uint16_t)P(SUP_STUCK);
    c.sup.enc_max_step = (int32_t)P(SUP_ENC_STEP);
    c.sup.wire_ticks = (uint16_t)P(SUP_WIRE_TICKS);
    c.sup.r_open_q16 = s_q(P(SUP_R_OPEN), 16U);
    c.sup.r_short_q16 = s_q(P(SUP_R_SHORT), 16U);
    c.sup.r_hot_q16 = c.rapid.rt_q16;
    c.sup.p_hot_q22 = s_q(P(SUP_P_HOT), 22U);
    c.sup.hot_ticks = (uint32_t)lround(P(SUP_HOT_S) * rate);
    c.sup.p_resp_q22 = s_q(P(SUP_P_RESP), 22U);
    c.sup.f_resp_q22 = s_q(P(SUP_F_RESP), 22U);
    c.sup.resp_ticks = (uint32_t)lround(P(SUP_RESP_S) * rate);
    c.sup.keepalive_ticks = (uint32_t)lround(P(SUP_KEEPALIVE_S) * rate);
    c.sup.vsup_min_q16 = s_q(P(SUP_VSUP_MIN), 16U);
    c.sup.vsup_max_q16 = s_q(P(SUP_VSUP_MAX), 16U);
    c.sup.vsup_gain_q32 = s_q(P(CAL_VSUP_GAIN), 32U);
    c.sup.boot_ticks = (uint16_t)P(SUP_BOOT_TICKS);
    /* The rotated checks count checks, one every SUP_ROT_TICKS ticks: their
     * counts from the tick parameters above, which keep their meaning. */
    sup_cfg_derive(&c.sup);

    if (cfg != NULL) {
        (void)memcpy(cfg, &c, sizeof c); /* padding too: zero, so the bytes hash alike */
    }
    return PRM_OK;
}
