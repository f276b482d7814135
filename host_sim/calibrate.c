/* sma_sim calibrate; see calibrate.h. */
#include "calibrate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "board_store.h"
#include "cal_proc.h"
#include "ctl_params.h"
#include "bed_io.h"
#include "plant.h"
#include "plant_thermal.h"
#include "sensors.h"

#define S_G 9.80665 /* standard gravity, m/s^2 (as cal_proc.c) */
/* Samples dropped after a change before the batch: the load cell's
 * resonance (eq. B.1: wn 1760 rad/s, zeta 0.04) decays with 1/(zeta wn) =
 * 14 ms, the anti-alias filter faster; 0.2 s at 5 kHz is 14 of them. */
#define S_SETTLE_S 0.2

void sim_cal_defaults(sim_cal_opts_t *o)
{
    memset(o, 0, sizeof *o);
    plant_params_defaults(&o->plant);
    o->plant_kind = SIM_PLANT_THESIS;
    o->mass_kg = 0.2;
    o->r_known_ohm = 100.0;
    o->tare_std_codes = CAL_TARE_STD_CODES;
    o->amp_dac = 1024U;
    o->r0_dac = 256U;
    o->samples = 500;
}

typedef struct {
    sensors_t sens;
    plant_thesis_t *pl;
    plant_thermal_t *pt;
    const plant_out_t *po;
    double rate;
    size_t settle;
} bed_t;

static int s_bed_init(bed_t *b, const sim_cal_opts_t *o, double rate)
{
    memset(b, 0, sizeof *b);
    b->rate = rate;
    b->settle = (size_t)lround(S_SETTLE_S * rate);
    sensors_init(&b->sens, &o->plant, rate, o->seed);
    if (o->plant_kind == SIM_PLANT_THERMAL) {
        b->pt = malloc(sizeof *b->pt);
        if (b->pt == NULL) {
            return -1;
        }
        plant_thermal_init(b->pt, &o->plant, rate);
        b->po = &b->pt->out;
    } else {
        b->pl = malloc(sizeof *b->pl);
        if (b->pl == NULL) {
            return -1;
        }
        plant_thesis_init(b->pl, &o->plant, rate);
        b->po = &b->pl->out;
    }
    return 0;
}

static void s_bed_free(bed_t *b)
{
    free(b->pl);
    free(b->pt);
}

/* One tick of the bed with both amplifiers at DAC code dac: sample first
 * (V = I R with the current of the last tick, as hal_sim), then drive. */
static void s_bed_tick(bed_t *b, uint16_t dac, double i_a[2], ctl_raw_t *raw)
{
    bed_io_sample(&b->sens, b->po, i_a, raw);
    const ctl_out_t out = {{dac, dac}, (uint8_t)(dac != 0U)};
    bed_io_drive(&b->sens, &out, i_a);
    const plant_in_t in = {{i_a[0], i_a[1]}, 0.0};
    if (b->pt != NULL) {
        plant_thermal_step(b->pt, &in);
    } else {
        plant_thesis_step(b->pl, &in);
    }
}

/* A known force on load cell ch (0 = wires slack, m g = a hung mass). */
static void s_loadcell(bed_t *b, unsigned ch, double f_n, uint16_t *codes, size_t n)
{
    for (size_t i = 0U; i < b->settle; ++i) {
        (void)sensors_loadcell(&b->sens, ch, f_n);
    }
    for (size_t i = 0U; i < n; ++i) {
        codes[i] = sensors_loadcell(&b->sens, ch, f_n);
    }
}

static int s_refuse(const char *step, cal_err_t e, const char *detail, char *err,
                    size_t errlen)
{
    snprintf(err, errlen, "%s refused: %s (%s); nothing saved", step, cal_strerror(e),
             detail);
    return 1;
}

static int s_steps(const sim_cal_opts_t *o, bed_t *b, ctl_params_t *p, size_t n,
                   uint16_t *x, uint16_t *y, int32_t *cnt, FILE *out, char *err,
                   size_t errlen)
{
    static const char *const side[2] = {"left", "right"};
    static const int off_key[2] = {CTL_P_CAL_LC_L_OFF, CTL_P_CAL_LC_R_OFF};
    static const int gain_key[2] = {CTL_P_CAL_LC_L_GAIN, CTL_P_CAL_LC_R_GAIN};
    char d[256];
    cal_stats_t st;
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        s_loadcell(b, ch, 0.0, x, n);
        const cal_err_t e = cal_tare(p, ch, x, n, o->tare_std_codes, &st);
        snprintf(d, sizeof d, "mean %.2f code, std %.2f code over %zu samples; plausible "
                 "%.0f..%.0f code, std <= %g", st.mean, st.std, n,
                 CAL_LC_MID_CODE - CAL_TARE_MAX_DEV_CODES,
                 CAL_LC_MID_CODE + CAL_TARE_MAX_DEV_CODES, o->tare_std_codes);
        if (e != CAL_OK) {
            char step[32];
            snprintf(step, sizeof step, "tare %s", side[ch]);
            return s_refuse(step, e, d, err, errlen);
        }
        fprintf(out, "tare %-5s  %s = %.9g code  (%s)\n", side[ch],
                ctl_param_defs[off_key[ch]].key, (double)p->v[off_key[ch]], d);
    }
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        s_loadcell(b, ch, o->mass_kg * S_G, x, n);
        const cal_err_t e = cal_span(p, ch, x, n, o->mass_kg, o->tare_std_codes, &st);
        const double gmin = (1.0 - CAL_GAIN_TOL) * CAL_LC_GAIN_NOMINAL;
        const double gmax = (1.0 + CAL_GAIN_TOL) * CAL_LC_GAIN_NOMINAL;
        snprintf(d, sizeof d, "%g kg = %.4f N at mean %.2f code, std %.2f; plausible "
                 "%.4g..%.4g N/code with +-%g N inside the ADC", o->mass_kg,
                 o->mass_kg * S_G, st.mean, st.std, gmin, gmax,
                 (double)p->v[CTL_P_SUP_FOVER]);
        if (e != CAL_OK) {
            char step[32];
            snprintf(step, sizeof step, "span %s", side[ch]);
            return s_refuse(step, e, d, err, errlen);
        }
        fprintf(out, "span %-5s  %s = %.9g N/code  (%s)\n", side[ch],
                ctl_param_defs[gain_key[ch]].key, (double)p->v[gain_key[ch]], d);
    }
    /* Amplifier: the known resistor in the left wire's place. */
    const double i_amp = sensors_dac_current(&b->sens, o->amp_dac, 1);
    for (size_t i = 0U; i < n; ++i) {
        x[i] = sensors_voltage(&b->sens, i_amp * o->r_known_ohm);
    }
    cal_err_t e = cal_amp_gain(p, 0U, o->amp_dac, o->r_known_ohm, x, n, &st);
    snprintf(d, sizeof d, "DAC %u into %g ohm: mean %.2f code, std %.2f; plausible "
             "%.3g..%.3g A, repeatable to %g %%", (unsigned)o->amp_dac, o->r_known_ohm,
             st.mean, st.std, (1.0 - CAL_GAIN_TOL) * CAL_AMP_FS_NOMINAL_A,
             (1.0 + CAL_GAIN_TOL) * CAL_AMP_FS_NOMINAL_A, 100.0 * CAL_REPEAT_REL);
    if (e != CAL_OK) {
        return s_refuse("amplifier", e, d, err, errlen);
    }
    fprintf(out, "amplifier   cal.dac_fs_a = %.9g A  (%s)\n", (double)p->v[CTL_P_CAL_DAC_FS], d);
    /* Cold resistance: both wires at a low current, the plant stepping. */
    double i_a[2] = {0.0, 0.0};
    ctl_raw_t raw;
    for (size_t i = 0U; i < b->settle; ++i) {
        s_bed_tick(b, o->r0_dac, i_a, &raw);
    }
    for (size_t i = 0U; i < n; ++i) {
        s_bed_tick(b, o->r0_dac, i_a, &raw);
        x[i] = raw.v_code[0];
        y[i] = raw.v_code[1];
    }
    double r0[2] = {0.0, 0.0};
    e = cal_cold_resistance(p, o->r0_dac, x, y, n, r0);
    snprintf(d, sizeof d, "DAC %u = %.4f A: R0 left %.3f ohm, right %.3f ohm; plausible "
             "%g..%g ohm, repeatable to %g %%; Rt = 1.05 x 81.4/94 x R0, Rramp = Rt + "
             "5/94 x R0 (thesis 6.3.2)", (unsigned)o->r0_dac,
             o->r0_dac * (double)p->v[CTL_P_CAL_DAC_FS] / 4095.0, r0[0], r0[1],
             CAL_R0_MIN_OHM, CAL_R0_MAX_OHM, 100.0 * CAL_REPEAT_REL);
    if (e != CAL_OK) {
        return s_refuse("cold resistance", e, d, err, errlen);
    }
    fprintf(out, "R0          rapid.rt = %.9g ohm, rapid.rramp = %.9g ohm  (%s)\n",
            (double)p->v[CTL_P_RAPID_RT], (double)p->v[CTL_P_RAPID_RRAMP], d);
    /* Encoder zero: heaters off, the pendulum hanging at rest. */
    for (size_t i = 0U; i < b->settle; ++i) {
        s_bed_tick(b, 0U, i_a, &raw);
    }
    for (size_t i = 0U; i < n; ++i) {
        s_bed_tick(b, 0U, i_a, &raw);
        cnt[i] = raw.enc_count;
    }
    e = cal_encoder_zero(p, cnt, n);
    snprintf(d, sizeof d, "%zu samples at rest; plausible: counts move by <= %d",
             n, CAL_ENC_MAX_MOVE);
    if (e != CAL_OK) {
        return s_refuse("encoder zero", e, d, err, errlen);
    }
    fprintf(out, "encoder     cal.enc_zero = %.9g count  (%s)\n",
            (double)p->v[CTL_P_CAL_ENC_ZERO], d);
    return 0;
}

int sim_calibrate(const sim_cal_opts_t *o, FILE *out, char *err, size_t errlen)
{
    board_store_t *bs = malloc(sizeof *bs);
    if (bs == NULL) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    ctl_params_t p;
    if (board_store_open(bs, o->flash, &p, err, errlen) != 0) {
        free(bs);
        return -1;
    }
    char line[1024];
    board_store_describe(bs, line, sizeof line);
    fprintf(out, "boot: %s\n", line);
    const size_t n = (size_t)o->samples;
    uint16_t *x = malloc(n * sizeof *x);
    uint16_t *y = malloc(n * sizeof *y);
    int32_t *cnt = malloc(n * sizeof *cnt);
    bed_t bed;
    int rc = 0;
    if (x == NULL || y == NULL || cnt == NULL ||
        s_bed_init(&bed, o, (double)p.v[CTL_P_RATE]) != 0) {
        snprintf(err, errlen, "out of memory");
        rc = -1;
    } else {
        /* On a copy: a refused step leaves the live set as it was. */
        ctl_params_t q = p;
        rc = s_steps(o, &bed, &q, n, x, y, cnt, out, err, errlen);
        if (rc == 0 && o->dry_run) {
            fprintf(out, "dry run: nothing saved\n");
        } else if (rc == 0) {
            if (board_store_save(bs, &q, err, errlen) != 0) {
                rc = -1;
            } else {
                board_store_info_t info;
                board_store_info(bs, &info);
                fprintf(out, "saved: %s slot %d, sequence %u, layout %u\n", o->flash,
                        info.live_slot, (unsigned)info.seq, (unsigned)info.layout);
            }
        }
        s_bed_free(&bed);
    }
    free(x);
    free(y);
    free(cnt);
    if (board_store_close(bs) != 0 && rc == 0) {
        snprintf(err, errlen, "--flash %s: writing the image failed", o->flash);
        rc = -1;
    }
    free(bs);
    return rc;
}
