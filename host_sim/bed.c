/* The simulated bed; see bed.h. */
#include "bed.h"

#include <stdlib.h>
#include <string.h>

#include "bed_io.h"

int sim_bed_init(sim_bed_t *b, int thermal, const plant_params_t *p, double rate_hz, uint64_t seed)
{
    memset(b, 0, sizeof *b);
    b->thermal = thermal;
    /* The plant's state is large: off the stack. */
    b->pl = thermal ? NULL : malloc(sizeof *b->pl);
    b->pt = thermal ? malloc(sizeof *b->pt) : NULL;
    b->sens = malloc(sizeof *b->sens);
    if ((b->pl == NULL && b->pt == NULL) || b->sens == NULL) {
        sim_bed_free(b);
        return -1;
    }
    if (thermal) {
        plant_thermal_init(b->pt, p, rate_hz);
        b->po = &b->pt->out;
    } else {
        plant_thesis_init(b->pl, p, rate_hz);
        b->po = &b->pl->out;
    }
    sensors_init(b->sens, p, rate_hz, seed);
    b->v_range = (double)p->v[PL_P_V_RANGE];
    return 0;
}

void sim_bed_free(sim_bed_t *b)
{
    free(b->pl);
    free(b->pt);
    free(b->sens);
    b->pl = NULL;
    b->pt = NULL;
    b->sens = NULL;
}

void sim_bed_sample(sim_bed_t *b, ctl_raw_t *raw)
{
    bed_io_sample(b->sens, b->po, b->i_a, raw);
}

void sim_bed_drive(sim_bed_t *b, const ctl_out_t *out)
{
    bed_io_drive(b->sens, out, b->i_a);
    b->i_cmd[0] = b->i_a[0];
    b->i_cmd[1] = b->i_a[1];
}

void sim_bed_step(sim_bed_t *b, double slide_m)
{
    plant_in_t in = {{b->i_a[0], b->i_a[1]}, slide_m};
    if (b->thermal) {
        plant_thermal_step(b->pt, &in);
    } else {
        plant_thesis_step(b->pl, &in);
    }
}
