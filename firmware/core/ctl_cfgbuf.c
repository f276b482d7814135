/* Configuration double buffer; see ctl_cfgbuf.h. */
#include "ctl_cfgbuf.h"

#include <string.h>

#include "ctl_sync.h"

prm_err_t ctl_cfgbuf_init(ctl_cfgbuf_t *b, const ctl_params_t *p, int *bad_key)
{
    const prm_err_t e = ctl_config_compile(p, &b->slot[0], bad_key);
    atomic_init(&b->active, 0U);
    b->generation = (e == PRM_OK) ? 1U : 0U;
    b->slot_gen[0] = b->generation;
    b->slot_gen[1] = 0U;
    return e;
}

prm_err_t ctl_cfgbuf_apply(ctl_cfgbuf_t *b, const ctl_params_t *p, int *bad_key)
{
    const unsigned cur = atomic_load_explicit(&b->active, memory_order_relaxed);
    const unsigned next = cur ^ 1U;
    /* ctl.rate_hz is the ISR's timer period, fixed at boot (hal_adc_init):
     * coefficients compiled for another rate would move every filter pole
     * and scale every PID gain by the ratio of the rates. So a set that
     * names another rate is first validated at that rate (a SAVE of it must
     * boot; nothing is written), and what is compiled for the ISR is the
     * set at the running rate; the new rate takes effect at the next boot.
     * Compiling validates; on failure the inactive slot is left as it was
     * (ctl_config_compile writes its output only on success), so a refused
     * set changes nothing. */
    const uint32_t run_hz = b->slot[cur].rate_hz;
    prm_err_t e = PRM_OK;
    ctl_params_t run;
    (void)memcpy(&run, p, sizeof run);
    if (p->v[CTL_P_RATE] != (float)run_hz) {
        e = ctl_config_compile(p, NULL, bad_key);
        run.v[CTL_P_RATE] = (float)run_hz;
    }
    if (e == PRM_OK) {
        e = ctl_config_compile(&run, &b->slot[next], bad_key);
    }
    if (e == PRM_OK) {
        b->slot_gen[next] = b->generation + 1U;
        /* Release: every store into slot[next] (and its generation) is
         * visible before the index. */
        ctl_sync_store_release(&b->active, next);
        b->generation++;
    }
    return e;
}

