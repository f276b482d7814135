/* Plant parameter table; see plant_params.h. */
#include "plant_params.h"

#include <stddef.h>

#define PLANT_PARAM_ROW(id, key, unit, def, lo, hi, integer, help) \
    {key, unit, def, lo, hi, integer, help},
const prm_def_t plant_param_defs[PL_P_COUNT] = {
    PLANT_PARAM_TABLE(PLANT_PARAM_ROW)};
#undef PLANT_PARAM_ROW

void plant_params_defaults(plant_params_t *p)
{
    for (int i = 0; i < (int)PL_P_COUNT; ++i) {
        p->v[i] = plant_param_defs[i].def;
    }
}

prm_err_t plant_params_validate(const plant_params_t *p, int *bad_key)
{
    for (int i = 0; i < (int)PL_P_COUNT; ++i) {
        const prm_err_t e = prm_check(&plant_param_defs[i], p->v[i]);
        if (e != PRM_OK) {
            *bad_key = i;
            return e;
        }
    }
    if (!(p->v[PL_P_RHOT] < p->v[PL_P_RCOLD])) {
        *bad_key = (int)PL_P_RHOT;
        return PRM_E_INCONSISTENT;
    }
    /* Thermal plant: the transformation temperatures must be ordered so
     * every hysteresis branch is well defined (plant_thermal.c). */
    const struct {
        plant_param_id_t lo, hi;
    } order[] = {{PL_P_TH_MF, PL_P_TH_MS}, {PL_P_TH_AS, PL_P_TH_AF},
                 {PL_P_TH_MS, PL_P_TH_AF}, {PL_P_TH_MF, PL_P_TH_AS},
                 {PL_P_TH_RF, PL_P_TH_RS}};
    for (size_t k = 0; k < sizeof order / sizeof order[0]; ++k) {
        if (!(p->v[order[k].lo] < p->v[order[k].hi])) {
            *bad_key = (int)order[k].lo;
            return PRM_E_INCONSISTENT;
        }
    }
    return PRM_OK;
}
