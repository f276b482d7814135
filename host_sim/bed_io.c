/* host_sim's board I/O; see bed_io.h. */
#include "bed_io.h"

void bed_io_sample(sensors_t *sens, const plant_out_t *po,
                    const double i_a[2], ctl_raw_t *raw)
{
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        raw->lc_code[ch] = sensors_loadcell(sens, ch, po->f_n[ch]);
        raw->v_code[ch] = sensors_voltage(sens, i_a[ch] * po->r_ohm[ch]);
    }
    raw->enc_count = sensors_encoder(sens, po->theta_rad);
    /* A healthy bed: fresh conversions, no input asserted, a 24 V supply at
     * the default 1 mV per code (fault injection, host_sim/fault.c,
     * changes these). */
    raw->status = 0U;
    raw->din = 0U;
    raw->vsup_code = 24000U;
}

void bed_io_drive(const sensors_t *sens, const ctl_out_t *out, double i_a[2])
{
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        i_a[ch] = sensors_dac_current(sens, out->dac_code[ch], out->amp_enable);
    }
}
