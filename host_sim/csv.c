/* CSV writer; see csv.h. */
#include "csv.h"

#include <math.h>

static const char s_header[] =
    "t_s,mode,f_ref_n,theta_ref_deg,f_l_n,f_r_n,fm_l_n,fm_r_n,f_diff_n,"
    "p_l_w,p_r_w,i_l_a,i_r_a,r_l_ohm,r_r_ohm,theta_deg,fault,"
    "fraw_l_n,fraw_r_n,pmax_l_w,pmax_r_w,p_diff_w,p_as_w,p_ao_w,limits,"
    "slide_mm,rtrue_l_ohm,rtrue_r_ohm,dac_l,dac_r,temp_l_c,temp_r_c,xi_l,xi_r\n";

int csv_open(csv_writer_t *w, const char *path, long every)
{
    w->f = fopen(path, "w");
    w->every = every > 0 ? every : 1;
    w->count = 0;
    w->error = 0;
    if (w->f == NULL) {
        return -1;
    }
    if (fputs(s_header, w->f) < 0) {
        w->error = 1;
        return -1;
    }
    return 0;
}

double csv_q22(int32_t v)
{
    return (double)v / 4194304.0;
}

double csv_r_ohm(int32_t r_q16)
{
    return r_q16 < 0 ? NAN : (double)r_q16 / 65536.0;
}

void csv_sink(void *ctx, const sim_tick_t *tk)
{
    csv_writer_t *w = ctx;
    if ((w->count++ % w->every) != 0) {
        return;
    }
    const tlm_snapshot_t *m = tk->tlm;
    const plant_out_t *p = tk->plant;
    const double rad2deg = 57.29577951308232;
    const int n = fprintf(
        w->f,
        "%.4f,%u,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,"
        "%.6g,%u,%.7g,%.7g,%.5g,%.5g,%.6g,%.6g,%.6g,%u,%.6g,%.6g,%.6g,%u,%u,"
        "%.6g,%.6g,%.5g,%.5g\n",
        tk->t_s, (unsigned)m->mode, csv_q22(m->f_ref_q22), csv_q22(m->theta_ref_q22),
        p->f_n[0], p->f_n[1], csv_q22(m->fm_q22[0]), csv_q22(m->fm_q22[1]),
        p->f_n[0] - p->f_n[1], csv_q22(m->p_q22[0]), csv_q22(m->p_q22[1]),
        (double)m->i_q24[0] / 16777216.0, (double)m->i_q24[1] / 16777216.0,
        csv_r_ohm(m->r_q16[0]), csv_r_ohm(m->r_q16[1]), p->theta_rad * rad2deg,
        (unsigned)m->fault, csv_q22(m->fraw_q22[0]), csv_q22(m->fraw_q22[1]),
        csv_q22(m->pmax_q22[0]), csv_q22(m->pmax_q22[1]), csv_q22(m->p_diff_q22),
        csv_q22(m->p_as_q22), csv_q22(m->p_ao_q22), (unsigned)m->limits,
        tk->slide_m * 1e3, p->r_ohm[0], p->r_ohm[1],
        (unsigned)tk->out->dac_code[0], (unsigned)tk->out->dac_code[1],
        p->temp_c[0], p->temp_c[1], p->xi[0], p->xi[1]);
    if (n < 0) {
        w->error = 1;
    }
}

int csv_close(csv_writer_t *w)
{
    if (w->f == NULL) {
        return -1;
    }
    if (fflush(w->f) != 0 || ferror(w->f)) {
        w->error = 1;
    }
    if (fclose(w->f) != 0) {
        w->error = 1;
    }
    w->f = NULL;
    return w->error ? -1 : 0;
}
