/* --plant and --set, the options that choose the bed's model and change
 * parameters, parsed the same way by every sma_sim subcommand that runs
 * the bed (run, bench, calibrate, sysid). */
#ifndef MODEL_OPTS_H
#define MODEL_OPTS_H

#include "sim.h"

#define MODEL_OPTS_MAX_SETS 128
#define MODEL_OPTS_SET_MAX_CHARS 255 /* key=value, as sim_setup_set takes it */

typedef struct {
    const char *plant_name; /* as given, for messages */
    sim_plant_kind_t plant_kind;
    const char *sets[MODEL_OPTS_MAX_SETS]; /* key=value, applied in order */
    int nsets;
} model_opts_t;

/* The thesis plant, no --set. */
void model_opts_init(model_opts_t *m);

/* Option a with value v: 1 consumed, 0 not --plant or --set, -1 bad (one
 * line on stderr). The values' keys are checked when applied
 * (model_opts_apply), against the parameter set they act on. */
int model_opts_parse(model_opts_t *m, const char *a, const char *v);

/* The --set list onto su, in order (the caller sets su->plant_kind from
 * m->plant_kind first: a key may exist for one plant only). bed_only (calibrate)
 * refuses the controller's keys: the board's parameters come from its
 * flash. 0, or -1 with one line on stderr naming the key and its valid
 * range. */
int model_opts_apply(const model_opts_t *m, sim_setup_t *su, int bed_only);

#endif
