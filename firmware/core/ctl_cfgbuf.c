/* Configuration double buffer; see ctl_cfgbuf.h. */
#include "ctl_cfgbuf.h"

prm_err_t ctl_cfgbuf_init(ctl_cfgbuf_t *b, const ctl_params_t *p, int *bad_key)
{
    const prm_err_t e = ctl_config_compile(p, &b->slot[0], bad_key);
    atomic_init(&b->active, 0U);
    b->generation = (e == PRM_OK) ? 1U : 0U;
    return e;
}

prm_err_t ctl_cfgbuf_apply(ctl_cfgbuf_t *b, const ctl_params_t *p, int *bad_key)
{
    const unsigned cur = atomic_load_explicit(&b->active, memory_order_relaxed);
    const unsigned next = cur ^ 1U;
    /* Compiling validates; on failure the inactive slot is left as it was
     * (ctl_config_compile writes its output only on success). */
    const prm_err_t e = ctl_config_compile(p, &b->slot[next], bad_key);
    if (e != PRM_OK) {
        return e;
    }
    /* Release: every store into slot[next] is visible before the index. */
    atomic_store_explicit(&b->active, next, memory_order_release);
    b->generation++;
    return PRM_OK;
}

const ctl_cfg_t *isr_ctl_cfgbuf_current(ctl_cfgbuf_t *b)
{
    return &b->slot[atomic_load_explicit(&b->active, memory_order_acquire)];
}
