/* Board-independent ISR body; see app_tick.h. */
#include "app_tick.h"

#include <string.h>

#include "ctl_sync.h"

/* The ISR's data sits in CCM SRAM on the board (linker .ccm_bss). */
#if defined(SMA_TARGET_STM32G4)
#define S_CCM __attribute__((section(".ccm_bss")))
#else
#define S_CCM
#endif

S_CCM app_t g_app;

prm_err_t app_init(const ctl_params_t *p, uint8_t boot_flags, int *bad_key)
{
    memset(&g_app, 0, sizeof g_app);
    ctl_core_init(&g_app.core, boot_flags);
    tlm_ring_init(&g_app.ring);
    atomic_init(&g_app.cmd_active, 0U);
    g_app.cmd_slot[0].mode = CTL_MODE_OFF;
    return ctl_cfgbuf_init(&g_app.cfg, p, bad_key);
}

void app_attach_bus(svc_cmd_t *b)
{
    g_app.bus = b;
}

void app_set_cmd(const ctl_cmd_t *cmd)
{
    /* Same publication scheme as ctl_cfgbuf: fill the idle slot, then
     * publish its index with a release store. Only the main loop writes;
     * the ISR reads the published slot. Two publications within one tick
     * are the only race, and then the ISR still reads a complete command
     * (the older one). */
    const unsigned cur = atomic_load_explicit(&g_app.cmd_active, memory_order_relaxed);
    g_app.cmd_slot[cur ^ 1U] = *cmd;
    ctl_sync_store_release(&g_app.cmd_active, cur ^ 1U);
}

void isr_app_tick(const ctl_raw_t *raw, ctl_out_t *out)
{
    app_t *const a = &g_app;
    /* The published command's index first (app_tick.h: its address is the
     * base the tick reaches the rest of g_app from). */
    const unsigned ci = ctl_sync_load_acquire(&a->cmd_active);
    /* The core writes its snapshot straight into the ring slot (no copy in
     * the 5 kHz path); slots are zeroed at init, so padding stays zero. */
    app_tlm_t *slot = isr_tlm_ring_claim(&a->ring);
    app_tlm_t *rec = (slot != NULL) ? slot : &a->scratch;
    /* The board's fields go in before the generator and the tick, which
     * touch none of them (nor their sources: the cycle counts are the
     * handler's, written after the tick), so fewer values are kept across
     * those (docs/firmware.md, "ISR cost"). rec->dropped was set by the
     * claim; the scratch record's is never read (the main loop takes only
     * its command, for a keyframe). */
    rec->isr_cycles_last = a->cycles_last;
    rec->isr_cycles_max = a->cycles_max;
    /* The tick runs the command as its record keeps it: the published one
     * copied once into the record, the waveform generator's reference
     * written over the copy's (the published slot is the main loop's). */
    rec->cmd = a->cmd_slot[ci];
    rec->raw = *raw;
    /* The main loop reads the record only between ticks. */
    a->last_rec = rec;
    if (a->bus != NULL) {
        (void)isr_svc_cmd_ref_q22(a->bus, &rec->cmd.ref_q22);
    }
    uint32_t cfg_gen;
    const ctl_cfg_t *cfg = isr_ctl_cfgbuf_current_gen(&a->cfg, &cfg_gen);
    rec->cfg_generation = cfg_gen;
    /* The tick reads the samples from the record's copy: the same bytes. */
    isr_ctl_tick(&a->core, cfg, &rec->cmd, &rec->raw, out, &rec->tlm);
    if (slot != NULL) {
        isr_tlm_ring_commit(&a->ring);
    }
}
