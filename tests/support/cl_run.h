/* Closed-loop test support: run a scenario through host_sim's runner and
 * keep every tick's signals in arrays (SI units) for the assertions. */
#ifndef CL_RUN_H
#define CL_RUN_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "metrics.h"
#include "sim.h"

typedef struct {
    size_t n, cap;
    double rate;
    double *t, *ref, *fm_l, *fm_r, *fm_diff, *f_l, *f_r, *theta, *f_ref;
    double *p_l, *p_r, *i_l, *i_r, *p_ao;
    double *temp_l, *temp_r; /* wire temperatures, degC (NaN: thesis plant) */
    double *fraw_l, *fraw_r; /* calibrated, unfiltered load-cell forces */
    unsigned char *fault, *limits;
} cl_trace_t;

static inline void cl_sink(void *ctx, const sim_tick_t *tk)
{
    cl_trace_t *c = ctx;
    if (c->n >= c->cap) {
        return;
    }
    const tlm_snapshot_t *m = tk->tlm;
    const size_t i = c->n++;
    const double q22 = 1.0 / 4194304.0;
    c->t[i] = tk->t_s;
    c->ref[i] = tk->ref;
    c->fm_l[i] = m->fm_q22[0] * q22;
    c->fm_r[i] = m->fm_q22[1] * q22;
    c->fm_diff[i] = c->fm_l[i] - c->fm_r[i];
    c->f_l[i] = tk->plant->f_n[0];
    c->f_r[i] = tk->plant->f_n[1];
    c->theta[i] = m->theta_q22 * q22;
    c->f_ref[i] = m->f_ref_q22 * q22;
    c->p_l[i] = m->p_q22[0] * q22;
    c->p_r[i] = m->p_q22[1] * q22;
    c->i_l[i] = m->i_q24[0] / 16777216.0;
    c->i_r[i] = m->i_q24[1] / 16777216.0;
    c->p_ao[i] = m->p_ao_q22 * q22;
    c->fraw_l[i] = m->fraw_q22[0] * q22;
    c->fraw_r[i] = m->fraw_q22[1] * q22;
    c->temp_l[i] = tk->plant->temp_c[0];
    c->temp_r[i] = tk->plant->temp_c[1];
    c->fault[i] = m->fault;
    c->limits[i] = m->limits;
}

static inline void cl_free(cl_trace_t *c)
{
    double **d[] = {&c->t, &c->ref, &c->fm_l, &c->fm_r, &c->fm_diff, &c->f_l,
                    &c->f_r, &c->theta, &c->f_ref, &c->p_l, &c->p_r, &c->i_l,
                    &c->i_r, &c->p_ao, &c->temp_l, &c->temp_r, &c->fraw_l, &c->fraw_r};
    for (size_t k = 0; k < sizeof d / sizeof d[0]; ++k) {
        free(*d[k]);
        *d[k] = NULL;
    }
    free(c->fault);
    free(c->limits);
    c->fault = c->limits = NULL;
}

/* Run scenario with extra "key=value" overrides (NULL-terminated list;
 * "seed=N" sets the noise seed, "plant=thesis|thermal" the plant model,
 * "fault=NAME@S[:ARG]" injects a fault, host_sim/fault.h).
 * Returns 0 or -1 (message printed). */
static inline int cl_run(cl_trace_t *c, const char *scenario,
                         const char *const *sets)
{
    static sim_setup_t su;
    char err[512];
    memset(c, 0, sizeof *c);
    if (sim_setup_init(&su, scenario, err, sizeof err) != 0) {
        fprintf(stderr, "cl_run: %s\n", err);
        return -1;
    }
    /* SMA_RATE_HZ overrides ctl.rate_hz (the 20 kHz runs of the closed-loop
     * tests, tests/CMakeLists.txt); a test's own sets still win. */
    const char *rate = getenv("SMA_RATE_HZ");
    if (rate != NULL && rate[0] != '\0' &&
        sim_setup_set(&su, "ctl.rate_hz", rate, err, sizeof err) != 0) {
        fprintf(stderr, "cl_run: SMA_RATE_HZ: %s\n", err);
        return -1;
    }
    for (int i = 0; sets != NULL && sets[i] != NULL; ++i) {
        char kv[128];
        snprintf(kv, sizeof kv, "%s", sets[i]);
        char *eq = strchr(kv, '=');
        if (eq == NULL) {
            return -1;
        }
        *eq = '\0';
        if (strcmp(kv, "seed") == 0) {
            su.seed = (uint64_t)strtoull(eq + 1, NULL, 10);
            continue;
        }
        if (strcmp(kv, "fault") == 0) {
            if (flt_parse(&su.faults, eq + 1, err, sizeof err) != 0) {
                fprintf(stderr, "cl_run: %s\n", err);
                return -1;
            }
            continue;
        }
        if (strcmp(kv, "plant") == 0) {
            if (strcmp(eq + 1, "thermal") == 0) {
                su.plant_kind = SIM_PLANT_THERMAL;
            } else if (strcmp(eq + 1, "thesis") == 0) {
                su.plant_kind = SIM_PLANT_THESIS;
            } else {
                fprintf(stderr, "cl_run: plant=%s: expected thesis or thermal\n", eq + 1);
                return -1;
            }
            continue;
        }
        if (sim_setup_set(&su, kv, eq + 1, err, sizeof err) != 0) {
            fprintf(stderr, "cl_run: %s\n", err);
            return -1;
        }
    }
    c->rate = (double)su.ctl.v[CTL_P_RATE];
    c->cap = (size_t)llround(su.duration * c->rate) + 1;
    double **d[] = {&c->t, &c->ref, &c->fm_l, &c->fm_r, &c->fm_diff, &c->f_l,
                    &c->f_r, &c->theta, &c->f_ref, &c->p_l, &c->p_r, &c->i_l,
                    &c->i_r, &c->p_ao, &c->temp_l, &c->temp_r, &c->fraw_l, &c->fraw_r};
    for (size_t k = 0; k < sizeof d / sizeof d[0]; ++k) {
        *d[k] = calloc(c->cap, sizeof(double));
        if (*d[k] == NULL) {
            return -1;
        }
    }
    c->fault = calloc(c->cap, 1);
    c->limits = calloc(c->cap, 1);
    if (c->fault == NULL || c->limits == NULL) {
        return -1;
    }
    if (sim_run(&su, cl_sink, c, err, sizeof err) < 0) {
        fprintf(stderr, "cl_run: %s\n", err);
        return -1;
    }
    return 0;
}

static inline size_t cl_idx(const cl_trace_t *c, double t)
{
    double k = floor(t * c->rate + 0.5);
    if (k < 0) {
        k = 0;
    }
    return (size_t)k > c->n ? c->n : (size_t)k;
}

/* Held setpoints: maximal runs of a constant reference longer than min_s
 * that start with a jump. Calls fn(c, i0, i1, from, to, user) for each. */
typedef void (*cl_hold_fn)(const cl_trace_t *c, size_t i0, size_t i1,
                           double from, double to, void *user);

static inline int cl_each_step(const cl_trace_t *c, double min_s, cl_hold_fn fn,
                               void *user)
{
    int count = 0;
    size_t i = 1;
    while (i < c->n) {
        size_t j = i;
        while (j + 1 < c->n && c->ref[j + 1] == c->ref[i]) {
            ++j;
        }
        if ((double)(j + 1 - i) / c->rate >= min_s &&
            fabs(c->ref[i] - c->ref[i - 1]) > 1e-6) {
            fn(c, i, j + 1, c->ref[i - 1], c->ref[i], user);
            ++count;
        }
        i = j + 1;
    }
    return count;
}

#endif
