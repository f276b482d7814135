/* Parameter table and per-value checks; see ctl_params.h. */
#include "ctl_params.h"

#include <math.h>
#include <string.h>

#define CTL_PARAM_ROW(id, key, unit, def, lo, hi, integer, help) \
    {key, unit, def, lo, hi, integer, help},
const prm_def_t ctl_param_defs[CTL_P_COUNT] = {CTL_PARAM_TABLE(CTL_PARAM_ROW)};
#undef CTL_PARAM_ROW

int prm_find(const prm_def_t *defs, size_t n, const char *key)
{
    for (size_t i = 0U; i < n; ++i) {
        if (strcmp(defs[i].key, key) == 0) {
            return (int)i;
        }
    }
    return -1;
}

prm_err_t prm_check(const prm_def_t *def, float v)
{
    if (!isfinite(v)) {
        return PRM_E_NOT_FINITE;
    }
    if (v < def->min || v > def->max) {
        return PRM_E_RANGE;
    }
    if (def->integer != 0U && floorf(v) != v) {
        return PRM_E_NOT_INTEGER;
    }
    return PRM_OK;
}

const char *prm_strerror(prm_err_t e)
{
    switch (e) {
    case PRM_OK:
        return "ok";
    case PRM_E_UNKNOWN_KEY:
        return "unknown key";
    case PRM_E_NOT_FINITE:
        return "not a finite number";
    case PRM_E_RANGE:
        return "out of range";
    case PRM_E_NOT_INTEGER:
        return "not a whole number";
    case PRM_E_INCONSISTENT:
        return "inconsistent with other parameters";
    case PRM_E_PARSE:
        return "not a number";
    }
    return "unknown error";
}

void ctl_params_defaults(ctl_params_t *p)
{
    for (size_t i = 0U; i < (size_t)CTL_P_COUNT; ++i) {
        p->v[i] = ctl_param_defs[i].def;
    }
}

prm_err_t ctl_params_set(ctl_params_t *p, const char *key, float v)
{
    const int i = prm_find(ctl_param_defs, CTL_P_COUNT, key);
    if (i < 0) {
        return PRM_E_UNKNOWN_KEY;
    }
    const prm_err_t e = prm_check(&ctl_param_defs[i], v);
    if (e == PRM_OK) {
        p->v[i] = v;
    }
    return e;
}
