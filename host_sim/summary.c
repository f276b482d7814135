/* Run summary; see summary.h. */
#include "summary.h"

#include <math.h>
#include <stdlib.h>

#include "metrics.h"

int summary_init(summary_t *s, const sim_setup_t *su)
{
    s->rate = (double)su->ctl.v[CTL_P_RATE];
    s->cap = (size_t)llround(su->duration * s->rate) + 1U;
    s->n = 0;
    s->mode = su->scn.mode;
    double **arr[] = {&s->ref, &s->y, &s->fl, &s->fr, &s->il, &s->ir};
    int rc = 0;
    for (size_t i = 0; i < sizeof arr / sizeof arr[0]; ++i) {
        *arr[i] = malloc(s->cap * sizeof(double));
        if (*arr[i] == NULL) {
            rc = -1;
        }
    }
    return rc;
}

void summary_sink(void *ctx, const sim_tick_t *tk)
{
    summary_t *s = ctx;
    if (s->n >= s->cap) {
        return;
    }
    const tlm_snapshot_t *m = tk->tlm;
    const double fl = m->fm_q22[0] / 4194304.0, fr = m->fm_q22[1] / 4194304.0;
    double y;
    switch (s->mode) {
    case 1:
    case 4:
        y = fl;
        break;
    case 3:
        y = m->theta_q22 / 4194304.0;
        break;
    default:
        y = fl - fr;
        break;
    }
    s->ref[s->n] = tk->ref;
    s->y[s->n] = y;
    s->fl[s->n] = tk->plant->f_n[0];
    s->fr[s->n] = tk->plant->f_n[1];
    s->il[s->n] = m->i_q24[0] / 16777216.0;
    s->ir[s->n] = m->i_q24[1] / 16777216.0;
    s->n++;
}

void summary_print(const summary_t *s, const sim_setup_t *su, FILE *out)
{
    const char *unit = (s->mode == 3) ? "deg" : (s->mode == 4 ? "W" : "N");
    const double k = (s->mode == 3) ? 1.0 : 1e3;
    const char *eunit = (s->mode == 3) ? "deg" : "mN";
    fprintf(out, "# %s: %s\n", su->scn.name, su->scn.description);
    fprintf(out, "# held setpoints (measured = what the controller sees; steady = last 25 %% of the hold):\n");
    fprintf(out, "#   t_s      from -> to (%s)   rise98_s  overshoot_%%  steady_err_%s  steady_pp_%s\n",
            unit, eunit, eunit);
    /* Held setpoints are maximal runs of a constant reference of at least
     * 0.2 s, whatever waveform lines (or repeats) produced them. */
    size_t i = 1;
    while (i < s->n) {
        size_t j = i;
        while (j + 1 < s->n && s->ref[j + 1] == s->ref[i]) {
            ++j;
        }
        const size_t i1 = j + 1;
        const double jump = s->ref[i] - s->ref[i - 1];
        if ((double)(i1 - i) / s->rate >= 0.2 && fabs(jump) > 1e-6) {
            const double hold_s = (double)(i1 - i) / s->rate;
            const met_step_t m = met_step(s->y, i, i1, s->ref[i - 1], s->ref[i],
                                          0.98, hold_s * 0.25, s->rate);
            fprintf(out, "#   %-8.3f %6.2f -> %-6.2f    %8.3f  %10.2f  %13.3f  %12.3f\n",
                    (double)i / s->rate, s->ref[i - 1], s->ref[i], m.rise_s,
                    100.0 * m.overshoot, k * m.steady_err, k * m.steady_pp);
        }
        i = i1;
    }
    if (s->n > 0) {
        const size_t h = s->n / 2;
        fprintf(out, "# tracking: max |ref - measured| %.4g %s over the run, %.4g %s over its second half\n",
                k * met_max_abs_diff(s->ref, s->y, 0, s->n), eunit,
                k * met_max_abs_diff(s->ref, s->y, h, s->n), eunit);
    }
    if (s->n > 0) {
        fprintf(out, "# peak wire force: left %.3f N, right %.3f N; lowest: left %.3f N, right %.3f N\n",
                met_max(s->fl, 0, s->n), met_max(s->fr, 0, s->n),
                met_min(s->fl, 0, s->n), met_min(s->fr, 0, s->n));
        fprintf(out, "# peak current: left %.3f A, right %.3f A\n",
                met_max(s->il, 0, s->n), met_max(s->ir, 0, s->n));
    }
    for (int t = 0; t < su->scn.nthesis; ++t) {
        fprintf(out, "# thesis: %s\n", su->scn.thesis[t]);
    }
}

void summary_free(summary_t *s)
{
    free(s->ref);
    free(s->y);
    free(s->fl);
    free(s->fr);
    free(s->il);
    free(s->ir);
}
