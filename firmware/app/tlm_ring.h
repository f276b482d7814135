/* Lock-free single-producer (the control ISR) single-consumer (the main
 * loop) ring of telemetry records. The producer owns head, the consumer
 * owns tail; each publishes its index with a release store after touching
 * the slot and reads the other's with an acquire load. When the ring is
 * full the ISR drops the record and counts it (it never waits). */
#ifndef TLM_RING_H
#define TLM_RING_H

#include <stdatomic.h>
#include <stdint.h>

#include "ctl_step.h"
#include "ctl_sync.h"

/* One tick's record: the core's snapshot, unchanged, plus the board's own
 * fields alongside it. */
typedef struct {
    tlm_snapshot_t tlm;
    uint32_t isr_cycles_last; /* DWT cycles of the previous tick's ISR */
    uint32_t isr_cycles_max;  /* maximum since boot (or last reset) */
    uint32_t cfg_generation;  /* parameter sets published so far */
    uint32_t dropped;         /* records dropped because the ring was full */
    /* The tick's inputs: TARE averages the load-cell codes; the replay
     * stream (svc_rawtx.h) sends the samples and the command. */
    ctl_raw_t raw;
    ctl_cmd_t cmd;            /* as the tick ran it (the generator's reference in) */
} app_tlm_t;

#define TLM_RING_LEN 32U /* power of two */

/* The indices before the records: the tick reaches them at small offsets
 * (app_tick.h). */
typedef struct {
    atomic_uint head; /* next slot the producer writes */
    atomic_uint tail; /* next slot the consumer reads */
    uint32_t dropped;
    app_tlm_t rec[TLM_RING_LEN];
} tlm_ring_t;

void tlm_ring_init(tlm_ring_t *r);
/* Producer (ISR): 1 if posted, 0 if dropped. */
int isr_tlm_ring_post(tlm_ring_t *r, const app_tlm_t *rec);
/* Producer, without a copy: the slot to fill in place (NULL if the ring is
 * full; the drop is counted), then commit it. Inline: two calls a tick
 * that cost more than their bodies (docs/firmware.md, "ISR cost"). */
static inline app_tlm_t *isr_tlm_ring_claim(tlm_ring_t *r)
{
    const unsigned h = atomic_load_explicit(&r->head, memory_order_relaxed);
    const unsigned t = ctl_sync_load_acquire(&r->tail);
    if ((h - t) >= TLM_RING_LEN) {
        r->dropped++;
        return NULL;
    }
    app_tlm_t *slot = &r->rec[h % TLM_RING_LEN];
    slot->dropped = r->dropped;
    return slot;
}

static inline void isr_tlm_ring_commit(tlm_ring_t *r)
{
    const unsigned h = atomic_load_explicit(&r->head, memory_order_relaxed);
    ctl_sync_store_release(&r->head, h + 1U);
}
/* Consumer (main loop): 1 if a record was copied out, 0 if empty. */
int tlm_ring_take(tlm_ring_t *r, app_tlm_t *rec);

#endif
