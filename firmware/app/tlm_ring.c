/* Telemetry ring; see tlm_ring.h. */
#include "tlm_ring.h"

#include "ctl_sync.h"

void tlm_ring_init(tlm_ring_t *r)
{
    atomic_init(&r->head, 0U);
    atomic_init(&r->tail, 0U);
    r->dropped = 0U;
}

int isr_tlm_ring_post(tlm_ring_t *r, const app_tlm_t *rec)
{
    app_tlm_t *slot = isr_tlm_ring_claim(r);
    if (slot == NULL) {
        return 0;
    }
    *slot = *rec;
    slot->dropped = r->dropped;
    isr_tlm_ring_commit(r);
    return 1;
}

int tlm_ring_take(tlm_ring_t *r, app_tlm_t *rec)
{
    const unsigned t = atomic_load_explicit(&r->tail, memory_order_relaxed);
    const unsigned h = ctl_sync_load_acquire(&r->head);
    if (h == t) {
        return 0;
    }
    *rec = r->rec[t % TLM_RING_LEN];
    ctl_sync_store_release(&r->tail, t + 1U);
    return 1;
}

