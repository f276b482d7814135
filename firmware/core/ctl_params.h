/* The parameter table: every tunable of the controller, keyed by dotted
 * names after the thesis's symbols (`sma_sim params` lists them), with
 * unit, range and meaning. Defaults are the thesis's values. The same table is what host_sim's --set, the
 * firmware's parameter store and the CAN parameter protocol use.
 *
 * Values are float: they arrive as text (CLI) or float32 (CAN) and are
 * checked here, then compiled to integer coefficients by ctl_config.c in
 * the main loop; the 5 kHz tick never sees a float.
 */
#ifndef CTL_PARAMS_H
#define CTL_PARAMS_H

#include <stddef.h>
#include <stdint.h>

/* X(id, key, unit, default, min, max, integer, meaning) */
#define CTL_PARAM_TABLE(X)                                                     \
    X(RATE, "ctl.rate_hz", "Hz", 5000.0f, 1000.0f, 20000.0f, 1,                 \
      "control tick rate (thesis: 5 kHz)")                                     \
    X(FILTER_WC, "filter.wc", "rad/s", 600.0f, 10.0f, 5000.0f, 0,               \
      "force filter cut-off, 4th-order Butterworth (eq. B.4)")                 \
    X(FORCE_KP, "force.kp", "W/N", 70.0f, 0.0f, 1000.0f, 0,                    \
      "force PID proportional gain Kp (5.1.3)")                                \
    X(FORCE_TI, "force.ti", "s", 0.0115f, 0.0f, 100.0f, 0,                      \
      "force PID integral time Ti; 0 disables integral action")                \
    X(FORCE_TD, "force.td", "s", 0.003f, 0.0f, 1.0f, 0,                         \
      "force PID derivative time Td; 0 disables derivative action")            \
    X(FORCE_TF, "force.tf", "s", 0.0f, 0.0f, 1.0f, 0,                           \
      "force PID derivative filter time constant (0 = one-tick difference)")   \
    X(FORCE_DW, "force.dw", "-", 1.0f, 0.0f, 1.0f, 0,                          \
      "force PID derivative set-point weight (1 = D on error, as eq. 5.1)")    \
    X(SINGLE_PMAX, "single.pmax", "W", 5.0f, 0.0f, 57.6f, 0,                    \
      "single-wire mode power ceiling (5.1.3)")                                \
    X(SOFTSAT_A, "softsat.a", "W", 0.3f, 0.032f, 2.5f, 0,                       \
      "soft-saturation boundary layer a (eq. 6.2)")                            \
    X(ANTISLACK_EN, "antislack.enable", "-", 1.0f, 0.0f, 1.0f, 1,              \
      "anti-slack mechanism on (1) or off (0) (fig. 6.7)")                     \
    X(ANTISLACK_FMIN, "antislack.fmin", "N", 0.2f, 0.0f, 5.0f, 0,               \
      "anti-slack lower force threshold Fmin")                                 \
    X(ANTISLACK_KS, "antislack.ks", "W/N", 20.0f, 0.0f, 1000.0f, 0,             \
      "anti-slack proportional gain Ks")                                       \
    X(RAPID_PLO, "rapid.plo", "W", 2.92f, 0.0f, 57.6f, 0,                       \
      "rapid heating: safe power Plo (0.18 A) (eq. 6.3)")                      \
    X(RAPID_PHI, "rapid.phi", "W", 14.4f, 0.0f, 57.6f, 0,                       \
      "rapid heating: high power Phi (0.4 A); = plo turns it off")             \
    X(RAPID_RT, "rapid.rt", "ohm", 85.0f, 1.0f, 1000.0f, 0,                     \
      "rapid heating: threshold resistance Rt")                                \
    X(RAPID_RRAMP, "rapid.rramp", "ohm", 90.0f, 1.0f, 1000.0f, 0,               \
      "rapid heating: top of the ramp Rramp (> Rt)")                           \
    X(RAPID_PTRUST, "rapid.ptrust", "W", 0.1f, 0.0f, 5.0f, 0,                   \
      "below this power R = V/I is not trusted and Pmax = Plo (6.3.2)")        \
    X(AO_MODE, "antioverload.mode", "-", 2.0f, 0.0f, 2.0f, 1,                  \
      "anti-overload: 0 off, 1 thesis (outside saturation), 2 inside (8.2.2)") \
    X(AO_FMAX, "antioverload.fmax", "N", 3.3f, 0.1f, 9.0f, 0,                   \
      "anti-overload upper force threshold Fmax (6.3.3, 6.4)")                 \
    X(AO_KO, "antioverload.ko", "W/N", 80.0f, 0.0f, 1000.0f, 0,                 \
      "anti-overload proportional gain Ko")                                    \
    X(POS_KP, "pos.kp", "N/deg", 0.5f, 0.0f, 100.0f, 0,                         \
      "position PID proportional gain (7.2)")                                  \
    X(POS_TI, "pos.ti", "s", 0.1f, 0.0f, 100.0f, 0,                             \
      "position PID integral time; 0 disables integral action")                \
    X(POS_TD, "pos.td", "s", 0.06f, 0.0f, 10.0f, 0,                             \
      "position PID derivative time; 0 disables derivative action")            \
    X(POS_TF, "pos.tf", "s", 0.02f, 0.0f, 1.0f, 0,                             \
      "position PID derivative filter time constant")                         \
    X(POS_FORCE_DW, "pos.force_dw", "-", 0.0f, 0.0f, 1.0f, 0,                  \
      "inner force loop's derivative weight on the position loop's output")   \
    X(POS_REFTF, "pos.reftf", "s", 0.02f, 0.0f, 1.0f, 0,                         \
      "low-pass time constant on the position loop's force reference")        \
    X(POS_FMAX, "pos.fmax", "N", 3.0f, 0.0f, 9.0f, 0,                           \
      "position loop output (differential force reference) limit")            \
    X(DRIVE_RNOM, "drive.rnom", "ohm", 90.0f, 10.0f, 1000.0f, 0,                \
      "nominal resistance for power -> current, P = I^2 Rnom (5.1.3)")         \
    X(SUP_FOVER, "sup.fover", "N", 9.0f, 0.5f, 9.0f, 0,                         \
      "load-cell overload trip: heaters off above this (4.1, B.2)")            \
    X(CAL_LC_L_OFF, "cal.lc_l_offset", "code", 32768.0f, 0.0f, 65535.0f, 0,     \
      "left load cell: ADC code at zero force")                               \
    X(CAL_LC_L_GAIN, "cal.lc_l_gain", "N/code", 2.74658e-4f, -0.01f, 0.01f, 0,  \
      "left load cell: newtons per ADC code (18 N / 2^16)")                    \
    X(CAL_LC_R_OFF, "cal.lc_r_offset", "code", 32768.0f, 0.0f, 65535.0f, 0,     \
      "right load cell: ADC code at zero force")                              \
    X(CAL_LC_R_GAIN, "cal.lc_r_gain", "N/code", 2.74658e-4f, -0.01f, 0.01f, 0,  \
      "right load cell: newtons per ADC code")                                 \
    X(CAL_V_L_GAIN, "cal.v_l_gain", "V/code", 1.52588e-3f, 1e-5f, 0.01f, 0,     \
      "left wire voltage sense: volts per ADC code (100 V / 2^16)")            \
    X(CAL_V_R_GAIN, "cal.v_r_gain", "V/code", 1.52588e-3f, 1e-5f, 0.01f, 0,     \
      "right wire voltage sense: volts per ADC code")                          \
    X(CAL_DAC_FS, "cal.dac_fs_a", "A", 0.8f, 0.1f, 2.0f, 0,                     \
      "amplifier current at DAC full scale (code 4095)")                       \
    X(CAL_ENC_ZERO, "cal.enc_zero", "count", 0.0f, -1.0e6f, 1.0e6f, 1,          \
      "encoder count at the pendulum's rest position")                         \
    X(CAL_ENC_CPR, "cal.enc_cpr", "count/rev", 8192.0f, 256.0f, 1.0e6f, 1,        \
      "encoder counts per pulley revolution")                                   \
    X(SUP_LC_JUMP, "sup.lc_jump", "N", 1.0f, 0.05f, 9.0f, 0,                    \
      "a rail code reached from more than this below sup.fover is an open")     \
    X(SUP_STALE, "sup.stale_ticks", "tick", 3.0f, 1.0f, 1000.0f, 1,             \
      "consecutive stale-ADC ticks before the adc_stale fault")                 \
    X(SUP_STUCK, "sup.stuck_ticks", "tick", 500.0f, 0.0f, 60000.0f, 1,          \
      "ticks of frozen ADC codes while the DAC moves (0 disables)")             \
    X(SUP_ENC_STEP, "sup.enc_max_step", "count", 40.0f, 1.0f, 10000.0f, 1,      \
      "largest plausible encoder step per tick (40: 8800 deg/s)")              \
    X(SUP_WIRE_TICKS, "sup.wire_ticks", "tick", 5.0f, 1.0f, 1000.0f, 1,         \
      "debounce of the wire open/short and supply checks")                      \
    X(SUP_R_OPEN, "sup.r_open", "ohm", 360.0f, 10.0f, 30000.0f, 0,              \
      "R = V/I above this is an open wire (4 x Rnom)")                          \
    X(SUP_R_SHORT, "sup.r_short", "ohm", 22.5f, 0.1f, 1000.0f, 0,               \
      "R = V/I below this is a shorted wire (Rnom / 4)")                        \
    X(SUP_P_HOT, "sup.p_hot", "W", 2.92f, 0.1f, 57.6f, 0,                       \
      "over-temperature: power held while R < rapid.rt (0.18 A, table 6.1)")    \
    X(SUP_HOT_S, "sup.hot_s", "s", 0.5f, 0.001f, 60.0f, 0,                      \
      "over-temperature: how long R < rapid.rt at >= sup.p_hot")                \
    X(SUP_P_RESP, "sup.p_resp", "W", 2.92f, 0.01f, 57.6f, 0,                    \
      "no-response check: heating power that must produce force (0.18 A)")     \
    X(SUP_F_RESP, "sup.f_resp", "N", 0.05f, 0.0f, 5.0f, 0,                      \
      "no-response check: force below which a heated wire is broken")          \
    X(SUP_RESP_S, "sup.resp_s", "s", 2.0f, 0.01f, 60.0f, 0,                     \
      "no-response check: heating time at >= sup.p_resp (2 x table 6.1's 1 s)") \
    X(SUP_KEEPALIVE_S, "sup.keepalive_s", "s", 0.0f, 0.0f, 600.0f, 0,           \
      "keepalive timeout, latched until cleared (0 disables)")                  \
    X(SUP_VSUP_MIN, "sup.vsup_min", "V", 0.0f, 0.0f, 100.0f, 0,                 \
      "supply window low end (min = max = 0: supply not measured)")            \
    X(SUP_VSUP_MAX, "sup.vsup_max", "V", 0.0f, 0.0f, 100.0f, 0,                 \
      "supply window high end")                                                 \
    X(CAL_VSUP_GAIN, "cal.vsup_gain", "V/code", 1.0e-3f, 1e-6f, 0.01f, 0,       \
      "supply sense: volts per ADC code")                                       \
    X(SUP_BOOT_TICKS, "sup.boot_ticks", "tick", 50.0f, 1.0f, 10000.0f, 1,       \
      "ticks in boot (filters priming) before requests are taken")             \
    X(CAN_NODE, "can.node", "-", 1.0f, 0.0f, 31.0f, 1,                          \
      "CAN node id (id = func << 5 | node); read at boot, as ctl.rate_hz")

#define CTL_PARAM_ENUM(id, key, unit, def, lo, hi, integer, help) CTL_P_##id,
typedef enum { CTL_PARAM_TABLE(CTL_PARAM_ENUM) CTL_P_COUNT } ctl_param_id_t;
#undef CTL_PARAM_ENUM

/* Error codes shared by validation, host_sim and the CAN protocol. */
typedef enum {
    PRM_OK = 0,
    PRM_E_UNKNOWN_KEY = 1,
    PRM_E_NOT_FINITE = 2,
    PRM_E_RANGE = 3,
    PRM_E_NOT_INTEGER = 4,
    PRM_E_INCONSISTENT = 5,
    PRM_E_PARSE = 6
} prm_err_t;

/* One row of a parameter table (the controller's here, the plant's in
 * host_sim use the same type and the same checks). */
typedef struct {
    const char *key;
    const char *unit;
    float def;
    float min;
    float max;
    uint8_t integer;
    const char *help;
} prm_def_t;

typedef struct {
    float v[CTL_P_COUNT];
} ctl_params_t;

extern const prm_def_t ctl_param_defs[CTL_P_COUNT];

/* Index of key in a table, or -1. */
int prm_find(const prm_def_t *defs, size_t n, const char *key);

/* Check one value against its row: finite, in range, integral if needed. */
prm_err_t prm_check(const prm_def_t *def, float v);

/* Human-readable name of an error code. */
const char *prm_strerror(prm_err_t e);

void ctl_params_defaults(ctl_params_t *p);

/* Set one key after checking the value alone (consistency is checked when
 * the whole set is compiled). On error nothing changes. */
prm_err_t ctl_params_set(ctl_params_t *p, const char *key, float v);

#endif
