/* --plant and --set; see model_opts.h. */
#include "model_opts.h"

#include <stdio.h>
#include <string.h>

#include "ctl_params.h"

void model_opts_init(model_opts_t *m)
{
    memset(m, 0, sizeof *m);
    m->plant_name = "thesis";
    m->plant_kind = SIM_PLANT_THESIS;
}

/* Option a with value v: 1 consumed, 0 not --plant or --set, -1 bad (one
 * line on stderr). The values' keys are checked when applied
 * (model_opts_apply), against the parameter set they act on. */
int model_opts_parse(model_opts_t *m, const char *a, const char *v)
{
    if (strcmp(a, "--plant") == 0) {
        if (strcmp(v, "thesis") == 0) {
            m->plant_kind = SIM_PLANT_THESIS;
        } else if (strcmp(v, "thermal") == 0) {
            m->plant_kind = SIM_PLANT_THERMAL;
        } else {
            fprintf(stderr, "error: --plant '%s': expected thesis or thermal\n", v);
            return -1;
        }
        m->plant_name = v;
        return 1;
    }
    if (strcmp(a, "--set") != 0) {
        return 0;
    }
    if (strchr(v, '=') == NULL) {
        fprintf(stderr, "error: --set '%s': expected key=value\n", v);
        return -1;
    }
    if (strlen(v) > MODEL_OPTS_SET_MAX_CHARS) {
        fprintf(stderr, "error: --set '%.40s...': longer than %d characters\n", v,
                MODEL_OPTS_SET_MAX_CHARS);
        return -1;
    }
    if (m->nsets >= MODEL_OPTS_MAX_SETS) {
        fprintf(stderr, "error: more than %d --set options\n", MODEL_OPTS_MAX_SETS);
        return -1;
    }
    m->sets[m->nsets++] = v;
    return 1;
}

/* The --set list onto su, in order. bed_only (calibrate) refuses the
 * controller's keys: the board's parameters come from its flash. 0, or
 * -1 with one line on stderr naming the key and its valid range. */
int model_opts_apply(const model_opts_t *m, sim_setup_t *su, int bed_only)
{
    for (int i = 0; i < m->nsets; ++i) {
        char kv[MODEL_OPTS_SET_MAX_CHARS + 1];
        char err[512];
        snprintf(kv, sizeof kv, "%s", m->sets[i]); /* fits: model_opts_parse checked */
        char *eq = strchr(kv, '=');
        if (eq == NULL) { /* cannot happen: model_opts_parse checked */
            fprintf(stderr, "error: --set '%s': expected key=value\n", m->sets[i]);
            return -1;
        }
        *eq = '\0';
        if (bed_only && prm_find(ctl_param_defs, CTL_P_COUNT, kv) >= 0) {
            fprintf(stderr, "error: --set %s: calibrate takes the bed's keys (plant.*, "
                    "sensor.*, thermal.*); the board's come from its flash\n", kv);
            return -1;
        }
        if (sim_setup_set(su, kv, eq + 1, err, sizeof err) != 0) {
            fprintf(stderr, "error: %s\n", err);
            return -1;
        }
    }
    return 0;
}

