/* Double buffer that carries a validated configuration from the main loop
 * to the control ISR, whole: the main loop compiles a new parameter set
 * into the slot the ISR is not using and then publishes it with one atomic
 * store; the ISR picks up the published slot at the start of a tick and
 * uses it for the whole tick. A set that fails validation is never
 * published, so the ISR keeps running the old one.
 *
 * Safe because the only reader is the ISR, which preempts the writer and
 * is never preempted by it: the writer can be interrupted while filling
 * the inactive slot, but the ISR never reads that slot before the publish.
 */
#ifndef CTL_CFGBUF_H
#define CTL_CFGBUF_H

#include <stdatomic.h>
#include <stdint.h>

#include "ctl_config.h"
#include "ctl_params.h"
#include "ctl_sync.h"

/* The index and generations before the sets: the tick reaches them at
 * small offsets from the structure (firmware/app/app_tick.h). */
typedef struct {
    atomic_uint active;   /* index of the published slot */
    uint32_t slot_gen[2]; /* generation of the set in each slot */
    uint32_t generation;  /* number of sets published, for telemetry */
    ctl_cfg_t slot[2];
} ctl_cfgbuf_t;

/* Compile p into slot 0 and publish it. Returns the validation result;
 * on error nothing is published (the buffer must not be used then). */
prm_err_t ctl_cfgbuf_init(ctl_cfgbuf_t *b, const ctl_params_t *p, int *bad_key);

/* Main loop: validate and compile p into the inactive slot, then publish.
 * On error returns the code and bad_key; the published set is untouched.
 * ctl.rate_hz is a boot-time value: p must be valid at the rate it names,
 * but the published set keeps the rate the ISR runs at. */
prm_err_t ctl_cfgbuf_apply(ctl_cfgbuf_t *b, const ctl_params_t *p, int *bad_key);

/* ISR, once per tick: the configuration to use for this tick (inline: a
 * call costs more than the body, docs/firmware.md "ISR cost"). */
static inline const ctl_cfg_t *isr_ctl_cfgbuf_current(ctl_cfgbuf_t *b)
{
    return &b->slot[ctl_sync_load_acquire(&b->active)];
}

/* The same, with the generation of that very set (one load of the index:
 * a publish between two separate reads would pair a set with another's
 * generation; the replay stream relies on the pair, svc_rawtx.h). */
static inline const ctl_cfg_t *isr_ctl_cfgbuf_current_gen(ctl_cfgbuf_t *b, uint32_t *gen)
{
    const unsigned i = ctl_sync_load_acquire(&b->active);
    *gen = b->slot_gen[i];
    return &b->slot[i];
}

/* Main loop: the set the next tick runs and its generation (the replay
 * stream's keyframe and CONFIG blob). The main loop is the only writer,
 * so between two of its own publications this is the published set. */
static inline const ctl_cfg_t *ctl_cfgbuf_current_gen(ctl_cfgbuf_t *b, uint32_t *gen)
{
    return isr_ctl_cfgbuf_current_gen(b, gen);
}

#endif
