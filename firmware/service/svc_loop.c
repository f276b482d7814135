/* The board service; see svc_loop.h. */
#include "svc_loop.h"

#include <stdatomic.h>
#include <string.h>

#include "hal_adc.h"
#include "hal_clock.h"
#include "hal_fault.h"
#include "hal_gpio.h"
#include "hal_id.h"
#include "hal_irq.h"
#include "hal_wdg.h"
#include "sup_supervisor.h"

#define S_CYCLES_PER_MS (HAL_SYSCLK_HZ / 1000U)

/* The tree's VERSION (CMake's PROJECT_VERSION_*, firmware/CMakeLists.txt). */
#if !defined(SMA_FW_VERSION_MAJOR) || !defined(SMA_FW_VERSION_MINOR) || !defined(SMA_FW_VERSION_PATCH)
#error "SMA_FW_VERSION_MAJOR/MINOR/PATCH come from the tree's VERSION file (firmware/CMakeLists.txt)"
#endif

void svc_init(svc_t *s, const svc_boot_t *b)
{
    memset(s, 0, sizeof *s);
    s->can_mode = b->can_mode;
    s->store = b->store;
    s->info = b->info;
    s->uncal = b->uncal;
    s->cfg_status = b->uncal != 0U ? SMA_CFG_STATUS_DEFAULTS : SMA_CFG_STATUS_OK;
    svc_cmd_init(&s->cmd, b->node, (uint8_t)(b->can_mode != HAL_CAN_CLASSIC_1M), b->rate_hz,
                 b->params, &g_app.cfg);
    s->cmd.uncal = b->uncal;
    s->cmd.cmd.mode = CTL_MODE_OFF;
    svc_capture_init(&s->cap);
    s->cmd.cap = &s->cap;
    svc_rawtx_init(&s->rtx, b->node);
    app_attach_bus(&s->cmd);
    s->pub = s->cmd.cmd;
    svc_cmd_link(&s->cmd, &s->pub);
    app_set_cmd(&s->pub);
    s->ident.ver[0] = (uint8_t)SMA_FW_VERSION_MAJOR;
    s->ident.ver[1] = (uint8_t)SMA_FW_VERSION_MINOR;
    s->ident.ver[2] = (uint8_t)SMA_FW_VERSION_PATCH;
    s->ident.build_id = hal_build_id();
    hal_uid(s->ident.uid);
    s->sup_state = (uint8_t)SUP_BOOT;
    s->tick_seen = atomic_load_explicit(&g_app.ring.head, memory_order_relaxed);
    s->tick_seen_at = hal_cycles_now();
}

/* Queued frames into the controller while it takes them, in order. */
static void s_tx_pump(svc_t *s)
{
    while (s->txq_tail != s->txq_head &&
           hal_can_send(&s->txq[s->txq_tail % SVC_TXQ_LEN]) == HAL_CAN_OK) {
        s->txq_tail++;
    }
}

static int s_is_tlm(uint32_t id)
{
    const uint32_t func = id >> SMA_NODE_BITS;
    return func == SMA_FUNC_TLM_FORCE || func == SMA_FUNC_TLM_POWER || func == SMA_FUNC_TLM_POS ||
           func == SMA_FUNC_TLM_FD || func == SMA_FUNC_TLM_RAW || func == SMA_FUNC_REPLAY_CMD ||
           func == SMA_FUNC_REPLAY_BLOB || func == SMA_FUNC_CAPTURE_DATA;
}

void svc_frame_to_hal(const svc_frame_t *f, uint8_t brs, hal_can_frame_t *h)
{
    h->id = f->id;
    h->len = f->len;
    h->fd = f->fd;
    h->brs = (uint8_t)(f->fd != 0U && brs != 0U);
    memcpy(h->data, f->data, sizeof h->data);
}

void svc_frame_from_hal(const hal_can_frame_t *h, svc_frame_t *f)
{
    f->id = h->id;
    f->len = h->len;
    f->fd = h->fd;
    memcpy(f->data, h->data, sizeof f->data);
}

int svc_send(svc_t *s, const svc_frame_t *f)
{
    s_tx_pump(s);
    const uint32_t cap = s_is_tlm(f->id) ? SVC_TXQ_LEN - SVC_TXQ_RESERVE : SVC_TXQ_LEN;
    if (s->txq_head - s->txq_tail >= cap) {
        s->tx_full++;
        return -1;
    }
    svc_frame_to_hal(f, (uint8_t)(s->can_mode == HAL_CAN_FD_1M_5M), &s->txq[s->txq_head % SVC_TXQ_LEN]);
    s->txq_head++;
    s_tx_pump(s);
    return 0;
}

/* Field by field (struct padding is not part of a command). */
static int s_cmd_differs(const ctl_cmd_t *a, const ctl_cmd_t *b)
{
    return a->ref_q22 != b->ref_q22 || svc_rawtx_cmd_same(a, b) == 0;
}

/* The heartbeat's and status stream's fields for one record. ISR load in
 * half percent: cycles of the last ISR / cycles per tick. Uptime in
 * centiseconds from the tick count (the tick is the board's clock). */
static void s_status(const svc_t *s, const app_tlm_t *r, svc_status_t *bs)
{
    bs->state = r->tlm.sup_state;
    bs->fault = r->tlm.fault;
    const uint32_t rate = s->cmd.rate_hz != 0U ? s->cmd.rate_hz : 1U;
    bs->uptime_cs = (uint32_t)(((uint64_t)r->tlm.tick * 100U) / rate);
    const uint32_t per = g_app.isr_period_cycles != 0U ? g_app.isr_period_cycles : 1U;
    const uint64_t hp = ((uint64_t)r->isr_cycles_last * 200U + per / 2U) / per;
    bs->isr_load_hp = (uint8_t)(hp > 255U ? 255U : hp);
    bs->rx_ok = s->cmd.rx_ok;
    bs->rx_refused = s->cmd.rx_refused;
    bs->rx_ignored = s->cmd.rx_ignored;
    bs->tlm_dropped = r->dropped + s->tx_full;
}

/* Saving on a board that has no calibration is refused while every cal.*
 * value is the compiled default (cfg_cal_present), so that it cannot
 * wake up "calibrated" on nominal numbers (docs/calibration.md). */
static uint8_t s_save(svc_t *s, int busy)
{
    if (busy) {
        return SMA_CFG_STATUS_BUSY;
    }
    if (s->uncal != 0U && cfg_cal_present(&s->cmd.live) == 0) {
        return SMA_CFG_STATUS_REFUSED;
    }
    hal_wdg_feed();
    const cfg_status_t e = cfg_save(&s->store, &s->cmd.live, &s->info);
    if (e != CFG_OK) {
        return e == CFG_E_FLASH ? SMA_CFG_STATUS_FLASH : SMA_CFG_STATUS_INVALID;
    }
    s->uncal = 0U;
    s->cmd.uncal = 0U;
    return SMA_CFG_STATUS_OK;
}

static uint8_t s_load(svc_t *s, int busy)
{
    ctl_params_t p;
    int bad = -1;
    if (busy) {
        return SMA_CFG_STATUS_BUSY;
    }
    if (cfg_load(&s->store, &p, &s->info) != CFG_OK) {
        return SMA_CFG_STATUS_REFUSED;
    }
    if (ctl_cfgbuf_apply(&g_app.cfg, &p, &bad) != PRM_OK) {
        return SMA_CFG_STATUS_INVALID;
    }
    s->cmd.live = p;
    s->uncal = 0U;
    s->cmd.uncal = 0U;
    return SMA_CFG_STATUS_OK;
}

/* param SAVE and config_req (svc_cmd.h: flagged for the application). A
 * save blocks the main loop for about 45 ms on the board
 * (hal_flash_stm32g4.c), so it is refused while the heaters may be on,
 * and the watchdog is fed right before it. */
static void s_store_work(svc_t *s)
{
    const uint8_t st = s->sup_state;
    const int busy = st == (uint8_t)SUP_ARMED || st == (uint8_t)SUP_RUNNING;
    if ((s->cmd.pending & SVC_CMD_PEND_SAVE) != 0U) {
        s->cfg_status = s_save(s, busy);
        svc_cmd_answer_save(&s->cmd, (uint8_t)PRM_OK, &s->out);
        (void)svc_send(s, &s->out);
    }
    if ((s->cmd.pending & SVC_CMD_PEND_CONFIG) != 0U) {
        if (s->cmd.pend_cfg_op == SMA_CFG_OP_LOAD) {
            s->cfg_status = s_load(s, busy);
        }
        sma_config_rsp_msg_t r;
        memset(&r, 0, sizeof r);
        r.op = s->cmd.pend_cfg_op;
        r.status = s->cfg_status;
        const int live = s->info.live_slot >= 0;
        r.live_slot = live ? (uint8_t)s->info.live_slot : SMA_CONFIG_RSP_LIVE_SLOT_NONE;
        r.layout = (uint8_t)CFG_LAYOUT_VERSION;
        r.calibrated = (uint8_t)(s->uncal == 0U);
        const unsigned mig = live ? (unsigned)s->info.n_defaulted + s->info.n_unknown : 0U;
        r.migrated = (uint8_t)(mig > 127U ? 127U : mig);
        r.seq = live ? s->info.seq : 0U;
        svc_cmd_answer_config(&s->cmd, &r, &s->out);
        (void)svc_send(s, &s->out);
    }
}

/* A keyframe: between two ticks (the interrupt masked for the copy, about
 * 80 words), the core's state, the parameter set the next tick runs and
 * the command the last one ran. Only while no blob is going out (the copy
 * would be wasted) and once a tick has run. */
static void s_keyframe(svc_t *s)
{
    if (!svc_rawtx_idle(&s->rtx) || g_app.last_rec == NULL) {
        return;
    }
    const uint32_t m = hal_irq_off();
    s->key_state = g_app.core;
    uint32_t gen;
    const ctl_cfg_t *cfg = ctl_cfgbuf_current_gen(&g_app.cfg, &gen);
    const ctl_cmd_t cmd = g_app.last_rec->cmd;
    hal_irq_restore(m);
    (void)svc_rawtx_keyframe(&s->rtx, &s->key_state, cfg, &s->cmd.live, gen, &cmd); /* idle: taken */
}

/* The replay stream's frames for one drained record, and a keyframe when
 * the stream has just started or a second has passed since the last. */
static void s_raw_stream(svc_t *s, const app_tlm_t *r)
{
    const uint8_t on = (uint8_t)(s->cmd.st.div[SMA_STREAM_TLM_RAW] != 0U);
    if (on != 0U && s->raw_on == 0U) {
        svc_rawtx_restart(&s->rtx); /* and a keyframe as soon as it can */
    }
    s->raw_on = on;
    if (on == 0U) {
        return;
    }
    uint32_t gen;
    const ctl_cfg_t *cfg = ctl_cfgbuf_current_gen(&g_app.cfg, &gen);
    const svc_rawtx_tick_t in = {r->tlm.tick, &r->raw, &r->cmd, r->cfg_generation, cfg,
                                 &s->cmd.live, gen};
    const int n = svc_rawtx_tick(&s->rtx, &in, s->raw_fr);
    int lost = 0;
    for (int i = 0; i < n; ++i) {
        lost |= (svc_send(s, &s->raw_fr[i]) != 0);
    }
    if (lost != 0) {
        svc_rawtx_lost(&s->rtx); /* the laptop sees a gap and waits for a keyframe */
    }
    if (svc_rawtx_key_due(&s->rtx, r->tlm.tick, s->cmd.rate_hz) != 0) {
        s_keyframe(s);
    }
}

/* The tick's watch (docs/safety.md "Tick stall"): when the ISR's progress
 * has not moved for SVC_TICK_STALL_MS, the tick is stopped for good (no
 * late conversion can re-enable the amplifiers) and the heaters are made
 * safe, again at every pass; the main loop keeps the bus and the watchdog
 * and sends the heartbeat itself: state FAULT, fault ADC_STALE, latched
 * until a reset. A long main-loop operation (a SAVE, 45 ms) does not trip
 * it: the ISR progresses meanwhile. */
static void s_tick_watch(svc_t *s)
{
    const uint32_t now = hal_cycles_now();
    const uint32_t prog = atomic_load_explicit(&g_app.ring.head, memory_order_relaxed) + g_app.ring.dropped;
    if (s->stalled == 0U) {
        if (prog != s->tick_seen) {
            s->tick_seen = prog;
            s->tick_seen_at = now;
        } else if ((uint32_t)(now - s->tick_seen_at) > S_CYCLES_PER_MS * SVC_TICK_STALL_MS) {
            hal_adc_stop();
            s->stalled = 1U;
            s->stall_hb_at = now - S_CYCLES_PER_MS * SVC_STALL_HB_MS;
        }
    }
    if (s->stalled == 0U) {
        return;
    }
    hal_safe_state();
    if ((uint32_t)(now - s->stall_hb_at) >= S_CYCLES_PER_MS * SVC_STALL_HB_MS) {
        s->stall_hb_at = now;
        sma_heartbeat_msg_t hb;
        memset(&hb, 0, sizeof hb);
        hb.state = (uint8_t)SUP_FAULT;
        hb.mode = s->pub.mode;
        hb.fault = (uint8_t)SUP_F_ADC_STALE;
        svc_frame_t *const f = &s->out;
        f->id = SMA_CAN_ID(SMA_FUNC_HEARTBEAT, s->cmd.node);
        f->fd = 0U;
        f->len = sma_pack_heartbeat(&hb, f->data);
        (void)svc_send(s, f);
    }
}

/* One drained record: its streams, the replay stream, the capture and a
 * pending TARE's codes. */
static void s_record(svc_t *s, const app_tlm_t *r)
{
    svc_status_t bs;
    s_status(s, r, &bs);
    const int n = svc_stream_tick(&s->cmd.st, &r->tlm, &bs, s->fr);
    for (int i = 0; i < n; ++i) {
        (void)svc_send(s, &s->fr[i]);
    }
    s_raw_stream(s, r);
    /* The capture buffer records every tick here, not in the ISR. */
    svc_capture_tick(&s->cap, &r->tlm);
    if (svc_capture_poll(&s->cap, s->cmd.node, &s->fr[0]) == 1) {
        (void)svc_send(s, &s->fr[0]);
    }
    s->sup_state = r->tlm.sup_state;
    if ((s->cmd.pending & SVC_CMD_PEND_TARE) != 0U &&
        svc_tare_step(&s->cmd, &s->tare, s->sup_state, r->raw.lc_code, &s->out, &s->tare_why) != 0) {
        s->tare_refused += s->tare_why.valid;
        (void)svc_send(s, &s->out);
    }
    hal_led((uint8_t)(s->sup_state != 0U));
}

void svc_service(svc_t *s)
{
    s_tx_pump(s);
    s_tick_watch(s);
    while (tlm_ring_take(&g_app.ring, &s->rec) != 0) {
        s->drained++;
        s_record(s, &s->rec);
    }
    while (hal_can_recv(&s->hw) == HAL_CAN_OK) {
        svc_frame_from_hal(&s->hw, &s->in);
        if (svc_cmd_rx(&s->cmd, &s->in, &s->out) == 1) {
            (void)svc_send(s, &s->out);
        }
    }
    if ((s->cmd.pending & SVC_CMD_PEND_IDENT) != 0U) {
        /* s->fr is free here: the records' frames are queued. */
        const int n = svc_cmd_answer_identify(&s->cmd, &s->ident, s->fr);
        for (int i = 0; i < n; ++i) {
            (void)svc_send(s, &s->fr[i]);
        }
    }
    if ((s->cmd.pending & (SVC_CMD_PEND_SAVE | SVC_CMD_PEND_CONFIG)) != 0U) {
        s_store_work(s);
    }
}

void svc_discard(svc_t *s)
{
    while (tlm_ring_take(&g_app.ring, &s->rec) != 0) {
        s->drained++;
        s->sup_state = s->rec.tlm.sup_state;
    }
}

void svc_publish(svc_t *s)
{
    /* One queued supervisor request per pass that drained a record (the
     * supervisor acts on a change of req_seq, once per tick). */
    if (s->drained != 0U) {
        svc_cmd_pre_tick(&s->cmd);
        s->drained = 0U;
    }
    ctl_cmd_t next = s->cmd.cmd;
    next.link = hal_can_bus_off() != 0U ? (uint8_t)SUP_LINK_BUS_OFF : 0U;
    svc_cmd_link(&s->cmd, &next);
    if (s_cmd_differs(&next, &s->pub)) {
        s->pub = next;
        app_set_cmd(&s->pub);
    }
    if ((next.link & SUP_LINK_BUS_OFF) != 0U) {
        hal_can_recover();
    }
}
