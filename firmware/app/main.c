/* Firmware main loop (reference board, docs/firmware.md): bring-up, then the CAN
 * protocol of docs/protocol.md (firmware/proto, the same command path as
 * host_sim's virtual board), the telemetry ring drained into the streamer,
 * parameter updates through the double buffer, watchdog feed. Heaters stay
 * safe (DAC 0, enable low) from reset until the laptop arms the board.
 *
 * Per pass of the loop:
 *   - every telemetry record the ISR posted: the streamer's frames for that
 *     tick (heartbeat with the measured ISR load, status counters, tlm_fd
 *     or the classic streams), the capture buffer's sample and its paced
 *     readout frame, a TARE's load-cell codes;
 *   - every received frame through svc_cmd_rx (checked by sma_rx_decode:
 *     a malformed one is answered with its reason, counted, never acted
 *     on), its answer sent;
 *   - the work the command path leaves to the application: param SAVE and
 *     config_req on the flash store (cfg_store.c), TARE (cal_tare);
 *   - at most one supervisor request per tick handed on (svc_cmd_pre_tick
 *     once per tick that ran), the command published when it changed.
 * The waveform generator runs in the tick (isr_app_tick, isr_svc_cmd_ref_q22).
 *
 * Configuration (firmware/config/cfg_store.h, docs/calibration.md): boot
 * loads the newest valid record from the two flash pages; with none the
 * board runs the compiled defaults, sets SUP_LINK_UNCAL (arming refused,
 * limits bit 7 in telemetry) until a calibrated set is saved. The previous
 * boot's hard-fault record is printed nowhere: the supervisor latches
 * HARDFAULT (heartbeat fault 17) from the boot flags. */
#include <stdatomic.h>
#include <string.h>

#include "app_tick.h"
#include "cal_proc.h"
#include "svc_tare.h"
#include "cfg_store.h"
#include "ctl_params.h"
#include "hal_adc.h"
#include "hal_can.h"
#include "hal_clock.h"
#include "hal_dac.h"
#include "hal_enc.h"
#include "hal_fault.h"
#include "hal_flash.h"
#include "hal_gpio.h"
#include "hal_irq.h"
#include "hal_wdg.h"
#include "svc_cmd.h"
#include "sma_rawtx.h"

#define APP_WDG_MS 50U
/* The tick stopped: no record for this long (ADC or timer stopped, so no
 * interrupt runs the supervisor) takes the heaters off from the main loop
 * (docs/safety.md "Tick stall"): 25 ticks at 5 kHz. */
#define APP_TICK_STALL_MS 5U
#define APP_STALL_HB_MS 100U /* heartbeat period while stalled (the stream's 10 Hz) */
#define APP_CAN_NODE 1U  /* node id of this board (docs/protocol.md: 0..31) */

static ctl_params_t s_params;
static hal_can_mode_t s_can_mode = HAL_CAN_FD_1M_5M;
static const cfg_store_t s_store = {{HAL_FLASH_CFG_PAGE0, HAL_FLASH_CFG_PAGE1}};
static cfg_info_t s_cfg_info;
static uint8_t s_uncal;      /* no stored calibration: SUP_LINK_UNCAL */
static uint8_t s_cfg_status; /* sma_cfg_status_t of the last save or load */
static svc_cmd_t s_bus;    /* the protocol's command state (svc_cmd.h) */
static sma_tare_buf_t s_tare;
static sma_capture_t s_cap;  /* 64 kB of SRAM (sma_capture.h) */
static uint32_t s_tx_full;   /* frames the TX queue could not take */
/* Frames waiting for the FDCAN's three TX buffers: the main loop drains
 * the ring in bursts after a long piece of work (a SAVE stalls it for up to
 * 45 ms), and one burst of records is several frames at once (tlm_fd every
 * 2 records, tlm_raw every 3, a keyframe part every 2). 32 frames hold
 * 6 ms of the replay stream's worst case; a full queue drops the frame and
 * counts it (status tlm_dropped). */
#define APP_TXQ_LEN 32U
static hal_can_frame_t s_txq[APP_TXQ_LEN];
static uint32_t s_txq_head, s_txq_tail;
/* Frame buffers of the main loop, static rather than on its stack: the
 * stack budget (fw_report: main + exception frame + ISR <= 4 kB) has no
 * room for eight 72-byte frames. Only the main loop touches them. */
static sma_frame_t s_fr[SMA_STREAM_MAX_FRAMES];
static sma_frame_t s_in, s_out;
static app_tlm_t s_rec;       /* the record being handled */
/* The replay stream (stream TLM_RAW, sma_rawtx.h) and its keyframe copy
 * of the core's state. */
static sma_rawtx_t s_rtx;
static ctl_core_t s_key_state;
static uint8_t s_raw_on;
static hal_can_frame_t s_hw;
/* Tick-stall watch: the ISR's progress (ring head + records dropped) when
 * it last moved, and the DWT time then. */
static uint32_t s_tick_seen;
static uint32_t s_tick_seen_at;
static uint8_t s_stalled;
static uint32_t s_stall_hb_at;

/* Queued frames into the controller while it takes them, in order. */
static void s_tx_pump(void)
{
    while (s_txq_tail != s_txq_head && hal_can_send(&s_txq[s_txq_tail % APP_TXQ_LEN]) == HAL_CAN_OK) {
        s_txq_tail++;
    }
}

/* The queue's last APP_TXQ_RESERVE places are for the board's own voice:
 * heartbeat, status and answers. Telemetry (the tlm_* streams, the replay
 * stream, a capture's readout) may fill only the rest, so a stream faster
 * than the bus (full-rate tlm_fd at 20 kHz needs 1.8 s of bus a second)
 * loses its own frames, counted in status tlm_dropped, and never the
 * status frame that reports the loss. */
#define APP_TXQ_RESERVE 4U
static int s_is_tlm(uint32_t id)
{
    const uint32_t func = id >> SMA_NODE_BITS;
    return func == SMA_FUNC_TLM_FORCE || func == SMA_FUNC_TLM_POWER || func == SMA_FUNC_TLM_POS ||
           func == SMA_FUNC_TLM_FD || func == SMA_FUNC_TLM_RAW || func == SMA_FUNC_REPLAY_CMD ||
           func == SMA_FUNC_REPLAY_BLOB || func == SMA_FUNC_CAPTURE_DATA;
}

/* Queue one frame: 0, or -1 when the queue (for telemetry: its share) is
 * full (the frame is dropped and counted). */
static int s_send(const sma_frame_t *f)
{
    s_tx_pump();
    const uint32_t cap = s_is_tlm(f->id) ? APP_TXQ_LEN - APP_TXQ_RESERVE : APP_TXQ_LEN;
    if (s_txq_head - s_txq_tail >= cap) {
        s_tx_full++;
        return -1;
    }
    hal_can_frame_t *h = &s_txq[s_txq_head % APP_TXQ_LEN];
    h->id = f->id;
    h->len = f->len;
    h->fd = f->fd;
    h->brs = (uint8_t)(f->fd != 0U && s_can_mode == HAL_CAN_FD_1M_5M);
    memcpy(h->data, f->data, sizeof h->data);
    s_txq_head++;
    s_tx_pump();
    return 0;
}

/* Field by field (struct padding is not part of a command): the replay
 * stream's comparison, and the reference. */
static int s_cmd_differs(const ctl_cmd_t *a, const ctl_cmd_t *b)
{
    return a->ref_q22 != b->ref_q22 || sma_rawtx_cmd_same(a, b) == 0;
}

/* The heartbeat's and status stream's board fields for one record. ISR
 * load in half percent: DWT cycles of the last ISR / cycles per tick. */
static void s_status(const app_tlm_t *r, sma_status_t *bs)
{
    bs->state = r->tlm.sup_state;
    bs->fault = r->tlm.fault;
    const uint32_t rate = s_bus.rate_hz != 0U ? s_bus.rate_hz : 1U;
    bs->uptime_cs = (uint32_t)(((uint64_t)r->tlm.tick * 100U) / rate);
    const uint32_t per = g_app.isr_period_cycles != 0U ? g_app.isr_period_cycles : 1U;
    const uint64_t hp = ((uint64_t)r->isr_cycles_last * 200U + per / 2U) / per;
    bs->isr_load_hp = (uint8_t)(hp > 255U ? 255U : hp);
    bs->rx_ok = s_bus.rx_ok;
    bs->rx_refused = s_bus.rx_refused;
    bs->rx_ignored = s_bus.rx_ignored;
    bs->tlm_dropped = r->dropped + s_tx_full;
}

/* param SAVE and config_req (svc_cmd.h: flagged for the application). A
 * save blocks the main loop for about 45 ms (hal_flash_stm32g4.c), so it is
 * refused while the heaters may be on, and the watchdog is fed right
 * before it. */
static void s_store_work(uint8_t sup_state)
{
    const int busy = sup_state == (uint8_t)SUP_ARMED || sup_state == (uint8_t)SUP_RUNNING;
    sma_frame_t *const out = &s_out;
    if ((s_bus.pending & SVC_CMD_PEND_SAVE) != 0U) {
        if (busy) {
            s_cfg_status = SMA_CFG_STATUS_BUSY;
        } else if (s_uncal != 0U && cfg_cal_present(&s_bus.live) == 0) {
            s_cfg_status = SMA_CFG_STATUS_REFUSED;
        } else {
            hal_wdg_feed();
            const cfg_status_t e = cfg_save(&s_store, &s_bus.live, &s_cfg_info);
            s_cfg_status = e == CFG_OK         ? SMA_CFG_STATUS_OK
                           : e == CFG_E_FLASH ? SMA_CFG_STATUS_FLASH
                                              : SMA_CFG_STATUS_INVALID;
            if (e == CFG_OK) {
                s_uncal = 0U;
                s_bus.uncal = 0U;
            }
        }
        svc_cmd_answer_save(&s_bus, (uint8_t)PRM_OK, out);
        s_send(out);
    }
    if ((s_bus.pending & SVC_CMD_PEND_CONFIG) != 0U) {
        if (s_bus.pend_cfg_op == SMA_CFG_OP_LOAD) {
            ctl_params_t p;
            int bad = -1;
            if (busy) {
                s_cfg_status = SMA_CFG_STATUS_BUSY;
            } else if (cfg_load(&s_store, &p, &s_cfg_info) != CFG_OK) {
                s_cfg_status = SMA_CFG_STATUS_REFUSED;
            } else if (ctl_cfgbuf_apply(&g_app.cfg, &p, &bad) != PRM_OK) {
                s_cfg_status = SMA_CFG_STATUS_INVALID;
            } else {
                s_bus.live = p;
                s_uncal = 0U;
                s_bus.uncal = 0U;
                s_cfg_status = SMA_CFG_STATUS_OK;
            }
        }
        sma_config_rsp_msg_t r;
        memset(&r, 0, sizeof r);
        r.op = s_bus.pend_cfg_op;
        r.status = s_cfg_status;
        r.live_slot = s_cfg_info.live_slot >= 0 ? (uint8_t)s_cfg_info.live_slot
                                                : SMA_CONFIG_RSP_LIVE_SLOT_NONE;
        r.layout = (uint8_t)CFG_LAYOUT_VERSION;
        r.calibrated = (uint8_t)(s_uncal == 0U);
        r.seq = s_cfg_info.live_slot >= 0 ? s_cfg_info.seq : 0U;
        svc_cmd_answer_config(&s_bus, &r, out);
        s_send(out);
    }
}

/* TARE over the bus (svc_tare.c, shared with host_sim). */
static void s_tare_work(const app_tlm_t *r)
{
    if (svc_tare_step(&s_bus, &s_tare, r->tlm.sup_state, r->raw.lc_code, &s_out, NULL) != 0) {
        s_send(&s_out);
    }
}

/* A keyframe: between two ticks (the interrupt masked for the copy, about
 * 80 words), the core's state, the parameter set the next tick runs and
 * the command the last one ran. Only while no blob is going out (the copy
 * would be wasted) and once a tick has run. */
static void s_keyframe(void)
{
    if (!sma_rawtx_idle(&s_rtx) || g_app.last_rec == NULL) {
        return;
    }
    const uint32_t m = hal_irq_off();
    s_key_state = g_app.core;
    uint32_t gen;
    const ctl_cfg_t *cfg = isr_ctl_cfgbuf_current_gen(&g_app.cfg, &gen);
    const ctl_cmd_t cmd = g_app.last_rec->cmd;
    hal_irq_restore(m);
    (void)sma_rawtx_keyframe(&s_rtx, &s_key_state, cfg, &s_bus.live, gen, &cmd); /* idle: taken */
}

/* The replay stream's frames for one drained record, and a keyframe when
 * the stream has just started or a second has passed since the last. */
static void s_raw_stream(const app_tlm_t *r)
{
    const uint8_t on = (uint8_t)(s_bus.st.div[SMA_STREAM_TLM_RAW] != 0U);
    if (on != 0U && s_raw_on == 0U) {
        sma_rawtx_restart(&s_rtx); /* and a keyframe as soon as it can */
    }
    s_raw_on = on;
    if (on == 0U) {
        return;
    }
    uint32_t gen;
    const ctl_cfg_t *cfg = isr_ctl_cfgbuf_current_gen(&g_app.cfg, &gen);
    const sma_rawtx_tick_t in = {r->tlm.tick, &r->raw, &r->cmd, r->cfg_generation, cfg,
                                 &s_bus.live, gen};
    static sma_frame_t fr[SMA_RAWTX_MAX_FRAMES];
    const int n = sma_rawtx_tick(&s_rtx, &in, fr);
    int lost = 0;
    for (int i = 0; i < n; ++i) {
        lost |= (s_send(&fr[i]) != 0);
    }
    if (lost != 0) {
        sma_rawtx_lost(&s_rtx); /* the laptop sees a gap and waits for a keyframe */
    }
    if (sma_rawtx_key_due(&s_rtx, r->tlm.tick, s_bus.rate_hz) != 0) {
        s_keyframe();
    }
}

/* The tick's watch (docs/safety.md "Tick stall"): when the ISR's progress
 * has not moved for APP_TICK_STALL_MS, the tick is stopped for good (TIM2
 * off: no late conversion can re-enable the amplifiers) and the heaters
 * are made safe, again at every pass; the main loop keeps the bus and the
 * watchdog and sends the heartbeat itself: state FAULT, fault ADC_STALE,
 * latched until a reset. A long main-loop operation (a SAVE, 45 ms) does
 * not trip it: the ISR progresses meanwhile. */
static void s_tick_watch(uint8_t mode)
{
    const uint32_t now = hal_cycles_now();
    const uint32_t prog = atomic_load_explicit(&g_app.ring.head, memory_order_relaxed) + g_app.ring.dropped;
    if (s_stalled == 0U) {
        if (prog != s_tick_seen) {
            s_tick_seen = prog;
            s_tick_seen_at = now;
        } else if ((uint32_t)(now - s_tick_seen_at) > (HAL_SYSCLK_HZ / 1000U) * APP_TICK_STALL_MS) {
            hal_adc_stop();
            s_stalled = 1U;
            s_stall_hb_at = now - (HAL_SYSCLK_HZ / 1000U) * APP_STALL_HB_MS;
        }
    }
    if (s_stalled == 0U) {
        return;
    }
    hal_safe_state();
    if ((uint32_t)(now - s_stall_hb_at) >= (HAL_SYSCLK_HZ / 1000U) * APP_STALL_HB_MS) {
        s_stall_hb_at = now;
        sma_heartbeat_msg_t hb;
        memset(&hb, 0, sizeof hb);
        hb.state = (uint8_t)SUP_FAULT;
        hb.mode = mode;
        hb.fault = (uint8_t)SUP_F_ADC_STALE;
        sma_frame_t *const f = &s_out;
        f->id = SMA_CAN_ID(SMA_FUNC_HEARTBEAT, s_bus.node);
        f->fd = 0U;
        f->len = sma_pack_heartbeat(&hb, f->data);
        s_send(f);
    }
}

int main(void)
{
    hal_safe_state();
    (void)hal_clock_init(); /* on failure: HSI16, slow but safe */
    hal_gpio_init();
    hal_dac_init();
    hal_enc_init();
    hal_cycles_init();
    /* The stored configuration, or the defaults and UNCAL (cfg_load has
     * validated a loaded set the way app_init will). */
    s_uncal = (uint8_t)(cfg_load(&s_store, &s_params, &s_cfg_info) != CFG_OK);
    s_cfg_status = s_uncal != 0U ? SMA_CFG_STATUS_DEFAULTS : SMA_CFG_STATUS_OK;
    int bad = -1;
    const uint32_t cause = hal_reset_cause();
    const hal_fault_record_t *fr = hal_fault_last();
    const uint8_t boot = (uint8_t)(((cause & HAL_RESET_WDG) != 0U ? SUP_BOOT_WDG : 0U) |
                                   (fr != NULL ? SUP_BOOT_HARDFAULT : 0U));
    prm_err_t init = app_init(&s_params, boot, &bad);
    if (init != PRM_OK && s_uncal == 0U) {
        ctl_params_defaults(&s_params); /* a stored set this build refuses */
        s_uncal = 1U;
        init = app_init(&s_params, boot, &bad);
    }
    if (init != PRM_OK) {
        for (;;) {
            hal_safe_state(); /* defaults must compile; the watchdog is off */
        }
    }
    hal_fault_clear(); /* reported through the boot flags (HARDFAULT) */
    const uint32_t rate_hz = (uint32_t)s_params.v[CTL_P_RATE];
    svc_cmd_init(&s_bus, APP_CAN_NODE, (uint8_t)(s_can_mode != HAL_CAN_CLASSIC_1M), rate_hz,
                   &s_params, &g_app.cfg);
    s_bus.uncal = s_uncal;
    s_bus.cmd.mode = CTL_MODE_OFF;
    sma_capture_init(&s_cap);
    s_bus.cap = &s_cap;
    sma_rawtx_init(&s_rtx, APP_CAN_NODE);
    /* Every frame for this node (any function: unknown ones are refused and
     * counted, not dropped unseen by the filter) and the broadcast id. */
    static const uint16_t filt[2] = {APP_CAN_NODE, SMA_BCAST_ID};
    static const uint16_t mask[2] = {SMA_NODE_MAX, 0x7FFU};
    (void)hal_can_init(s_can_mode, filt, mask, 2U);
    (void)hal_wdg_init(APP_WDG_MS);
    if (hal_adc_init(rate_hz) != HAL_ADC_OK) {
        for (;;) {
            hal_safe_state(); /* no ticks: the watchdog resets us */
        }
    }
    g_app.isr_period_cycles = HAL_SYSCLK_HZ / rate_hz;
    app_attach_bus(&s_bus);
    ctl_cmd_t pub = s_bus.cmd;
    svc_cmd_link(&s_bus, &pub);
    app_set_cmd(&pub);
    hal_adc_start();
    s_tick_seen = atomic_load_explicit(&g_app.ring.head, memory_order_relaxed);
    s_tick_seen_at = hal_cycles_now();
    uint8_t sup_state = (uint8_t)SUP_BOOT;
    for (;;) {
        hal_wdg_feed();
        s_tx_pump();
        s_tick_watch(pub.mode);
        uint32_t ticks = 0U;
        while (tlm_ring_take(&g_app.ring, &s_rec) != 0) {
            ++ticks;
            sma_status_t bs;
            s_status(&s_rec, &bs);
            const int n = sma_stream_tick(&s_bus.st, &s_rec.tlm, &bs, s_fr);
            for (int i = 0; i < n; ++i) {
                s_send(&s_fr[i]);
            }
            s_raw_stream(&s_rec);
            /* The capture buffer records every tick here, not in the ISR. */
            sma_capture_tick(&s_cap, &s_rec.tlm);
            if (sma_capture_poll(&s_cap, s_bus.node, &s_fr[0]) == 1) {
                s_send(&s_fr[0]);
            }
            sup_state = s_rec.tlm.sup_state;
            if ((s_bus.pending & SVC_CMD_PEND_TARE) != 0U) {
                s_tare_work(&s_rec);
            }
            hal_led((uint8_t)(sup_state != 0U));
        }
        while (hal_can_recv(&s_hw) == HAL_CAN_OK) {
            s_in.id = s_hw.id;
            s_in.len = s_hw.len;
            s_in.fd = s_hw.fd;
            memcpy(s_in.data, s_hw.data, sizeof s_in.data);
            if (svc_cmd_rx(&s_bus, &s_in, &s_out) == 1) {
                s_send(&s_out);
            }
        }
        if ((s_bus.pending & (SVC_CMD_PEND_SAVE | SVC_CMD_PEND_CONFIG)) != 0U) {
            s_store_work(sup_state);
        }
        /* One queued supervisor request per tick that ran since the last
         * publication (the supervisor acts on a change of req_seq). */
        if (ticks != 0U) {
            svc_cmd_pre_tick(&s_bus);
        }
        ctl_cmd_t next = s_bus.cmd;
        next.link = hal_can_bus_off() != 0U ? (uint8_t)SUP_LINK_BUS_OFF : 0U;
        svc_cmd_link(&s_bus, &next);
        if (s_cmd_differs(&next, &pub)) {
            pub = next;
            app_set_cmd(&pub);
        }
        if ((next.link & SUP_LINK_BUS_OFF) != 0U) {
            hal_can_recover();
        }
    }
}
