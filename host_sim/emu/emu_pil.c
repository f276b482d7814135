/* Processor in the loop; see emu_pil.h.
 *
 * Both boards get the same inputs: the bed's samples from one seed (bed.h)
 * and the laptop's frames, each delivered after the tick it names. On the
 * emulated board a frame arrives in RX FIFO 0 at the end of that tick's
 * conversion, as its interrupt is taken: the main loop's next pass, which
 * drains that tick's record, reads it, so it acts from the next tick
 * (firmware/app/main.c); host_sim's virtual board gets it in the sink of
 * that tick (sim.h), which acts from the next tick too. */
#include "emu_pil.h"

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "bed.h"
#include "can_cli.h"
#include "can_dump.h"
#include "cfg_store.h"
#include "ctl_config.h"
#include "hal_flash.h"
#include "hal_can_sim.h"
#include "hal_flash_file.h"
#include "sma_proto.h"

#define S_NODE 1U

/* SIGINT/SIGTERM end a run between slices: the logs are closed whole. */
static volatile sig_atomic_t s_stop;
static void s_on_signal(int sig)
{
    (void)sig;
    s_stop = 1;
}

static const char *s_tmpdir(void)
{
    const char *t = getenv("TMPDIR");
    return t != NULL && t[0] != '\0' ? t : "/tmp";
}

/* Bounds: the tick is 0.2 ms at 5 kHz; a fault the next tick sees takes
 * the heaters off in that tick, within one period plus that tick's ISR
 * (< 0.02 ms): 2 periods. */
const pil_fault_t pil_faults[] = {
    {"stall", 16U, 51.0, 1U,
     "main loop stalled: the IWDG (RLR 100 at 32 kHz / 16: 50.5 ms from the last feed) resets the "
     "board, the reset takes the pins to inputs; WDG_RESET after the reboot"},
    {"hardfault", 17U, 0.4, 1U,
     "a precise bus fault in the main loop: HardFault_Handler records it, makes the heaters safe and "
     "resets; HARDFAULT after the reboot"},
    {"bus_off", 14U, 0.4, 0U,
     "FDCAN bus-off: the main loop flags the link, the next tick's supervisor latches BUS_OFF; seen "
     "once the bus has recovered"},
    {"estop", 12U, 0.4, 0U, "the e-stop loop opens (PC12 high): the next tick latches ESTOP"},
    {"adc_stop", 4U, 5.6, 0U,
     "the ADCs stop converting, so no tick runs: the main loop's tick watch (5 ms without progress, "
     "plus the tick in flight) stops TIM2, makes the heaters safe and reports ADC_STALE itself"},
};
const unsigned pil_nfaults = sizeof pil_faults / sizeof pil_faults[0];
#define S_CFG_ADDR 0x0807F000UL /* pages 254/255 (hal_flash.h) */

int pil_script_push(pil_script_t *s, uint32_t after, uint8_t func, const uint8_t *data, uint8_t len)
{
    if (s->n == s->cap) {
        const uint32_t cap = s->cap != 0U ? 2U * s->cap : 1024U;
        pil_frame_t *nf = realloc(s->f, cap * sizeof *nf);
        if (nf == NULL) {
            return -1;
        }
        s->f = nf;
        s->cap = cap;
    }
    pil_frame_t *p = &s->f[s->n++];
    memset(p, 0, sizeof *p);
    p->after = after;
    p->f.id = SMA_CAN_ID(func, S_NODE);
    p->f.len = len;
    memcpy(p->f.data, data, len);
    return 0;
}

/* The laptop's side of a scenario: after the first tick the mode, the
 * first setpoint and ARM; then a setpoint after every tick whose
 * successor's reference (in the setpoint's Q16) differs. The scenario's
 * settle time runs first, so tick c is scenario time c / rate - settle. */
static int s_script(const sim_setup_t *su, double rate, uint32_t nticks, pil_script_t *s)
{
    uint8_t b[8];
    sma_set_mode_msg_t m = {(uint8_t)su->scn.mode};
    int rc = pil_script_push(s, 0U, SMA_FUNC_SET_MODE, b, sma_pack_set_mode(&m, b));
    int32_t last = 0;
    for (uint32_t c = 1U; rc == 0 && c < nticks; ++c) {
        const double t = (double)c / rate - su->scn.settle;
        const double q = scn_eval(&su->scn.ref, t) * 65536.0;
        const int32_t ref = (int32_t)(q >= 0.0 ? q + 0.5 : q - 0.5);
        if (c == 1U || ref != last) {
            sma_setpoint_msg_t sp = {ref};
            rc = pil_script_push(s, c - 1U, SMA_FUNC_SETPOINT, b, sma_pack_setpoint(&sp, b));
            last = ref;
        }
        if (rc == 0 && c == 1U) {
            sma_command_msg_t cm = {SMA_COMMAND_ARM};
            rc = pil_script_push(s, 0U, SMA_FUNC_COMMAND, b, sma_pack_command(&cm, b));
        }
    }
    return rc;
}

/* ---- host_sim's run ---- */

typedef struct {
    can_cli_t cli;
    const pil_frame_t *f;
    uint32_t n, next;
    uint32_t tick;
} host_t;

static void s_host_sink(void *ctx, const sim_tick_t *tk)
{
    host_t *h = ctx;
    can_cli_sink(&h->cli, tk);
    /* The frames due by this tick into the simulated controller: the
     * board service's pass after the tick takes and answers them. */
    while (h->next < h->n && h->f[h->next].after <= h->tick) {
        hal_can_frame_t hw;
        svc_frame_to_hal(&h->f[h->next].f, 1U, &hw);
        (void)hal_can_sim_deliver(&hw);
        h->next++;
    }
    h->tick++;
}

/* ---- the emulated board's run ---- */

typedef struct {
    emu_t *e;
    sim_bed_t bed;
    const sim_setup_t *su;
    double rate;
    uint32_t tick;   /* conversions so far */
    uint64_t first_at;
    const pil_frame_t *f;
    uint32_t n, next;
    can_dump_t dump;
    uint64_t frames;
    /* The fault: its tick, the cycle it struck, the heartbeats since. */
    const char *fault;
    uint32_t fault_tick;
    uint64_t fault_at;
    int heating_at_fault;
    int hb_fault, hb_state;
    uint32_t hb_after;
    uint32_t flood_from, flood_to; /* ticks */
    uint64_t flood_sent, flood_next; /* frames; cycle of the next one */
    int st_refused, st_dropped;
    can_sock_t sock;
    int sock_open;
} emu_run_t;

/* One classic 2-byte frame on a 1 Mbit/s bus (emu_fdcan.c's frame time:
 * 47 + 16 bits and stuffing): 75 bits, back to back. */
#define S_FLOOD_CYCLES (75U * 170U)

#define S_AMP_PIN 10U
static void s_convert(void *ctx, uint64_t cycle, uint16_t lc[2], uint16_t v[2], uint16_t *enc)
{
    emu_run_t *x = ctx;
    emu_t *e = x->e;
    if (x->tick == 0U) {
        x->first_at = cycle;
    } else {
        /* The outputs the last interrupt wrote drive the bed for the tick
         * that ends now (host_sim's order: sample, tick, drive, step). */
        ctl_out_t out;
        memset(&out, 0, sizeof out);
        out.dac_code[0] = (uint16_t)e->per.dac_code[0];
        out.dac_code[1] = (uint16_t)e->per.dac_code[1];
        const uint32_t moder = emu_reg_get(e, 0x48000400U), odr = emu_reg_get(e, 0x48000414U);
        out.amp_enable = (uint8_t)(((moder >> (2U * S_AMP_PIN)) & 3U) == 1U && ((odr >> S_AMP_PIN) & 1U) != 0U);
        sim_bed_drive(&x->bed, &out);
        const double t = (double)(x->tick - 1U) / x->rate;
        sim_bed_step(&x->bed, scn_eval(&x->su->scn.slide, t) * 1e-3);
    }
    ctl_raw_t raw;
    sim_bed_sample(&x->bed, &raw);
    lc[0] = raw.lc_code[0];
    lc[1] = raw.lc_code[1];
    v[0] = raw.v_code[0];
    v[1] = raw.v_code[1];
    *enc = (uint16_t)((uint32_t)raw.enc_count & 0xFFFFU);
    if (x->fault != NULL && x->fault_at == 0U && x->tick >= x->fault_tick) {
        x->fault_at = cycle;
        x->heating_at_fault = e->per.heating;
        if (strcmp(x->fault, "stall") == 0) {
            e->stall_at = cycle;
            e->per.allow_reset = 1U;
        } else if (strcmp(x->fault, "hardfault") == 0) {
            e->hardfault_at = cycle;
            e->per.allow_reset = 1U;
        } else if (strcmp(x->fault, "bus_off") == 0) {
            e->per.knob.bus_off_at = cycle;
        } else if (strcmp(x->fault, "estop") == 0) {
            e->per.gpioc_in |= 1U << 12; /* the NC loop opens: PC12 pulled high */
        } else if (strcmp(x->fault, "adc_stop") == 0) {
            e->per.knob.adc_stop_at = cycle + 1U; /* this conversion is the last */
        }
    }
    if (x->sock_open) {
        /* A live bus: paced to real time, its frames arrive now. */
        can_sock_pace(&x->sock, (double)(cycle - x->first_at) / (double)EMU_SYSCLK_HZ);
        svc_frame_t in;
        while (can_sock_recv(&x->sock, &in) == 1) {
            emu_can_frame_t fr;
            memset(&fr, 0, sizeof fr);
            fr.id = in.id;
            fr.len = in.len;
            fr.fd = in.fd;
            memcpy(fr.data, in.data, in.len);
            fr.at = cycle;
            (void)emu_can_inject(e, &fr);
        }
    }
    /* The flood for this tick's period, after the laptop's frames. */
    const uint64_t period = (uint64_t)(EMU_SYSCLK_HZ / (uint64_t)x->rate);
    while (x->next < x->n && x->f[x->next].after <= x->tick) {
        emu_can_frame_t fr;
        memset(&fr, 0, sizeof fr);
        fr.id = x->f[x->next].f.id;
        fr.len = x->f[x->next].f.len;
        fr.fd = x->f[x->next].f.fd;
        memcpy(fr.data, x->f[x->next].f.data, fr.len);
        fr.at = cycle;
        if (emu_can_inject(e, &fr) != 0) {
            emu_fail(e, "the harness's RX queue is full");
        }
        x->next++;
    }
    if (x->tick >= x->flood_from && x->tick < x->flood_to) {
        if (x->flood_next < cycle) {
            x->flood_next = cycle + 1U;
        }
        for (; x->flood_next < cycle + period; x->flood_next += S_FLOOD_CYCLES) {
            emu_can_frame_t fr;
            memset(&fr, 0, sizeof fr);
            const uint64_t k = x->flood_sent++;
            /* Other nodes' setpoints; every fourth a 2-byte set_mode to us
             * (its length is 1: refused). */
            fr.id = (k % 4U) == 3U ? SMA_CAN_ID(SMA_FUNC_SET_MODE, S_NODE)
                                   : SMA_CAN_ID(SMA_FUNC_SETPOINT, 2U + (uint32_t)(k % 29U));
            fr.len = 2U;
            fr.data[0] = (uint8_t)k;
            fr.data[1] = (uint8_t)(k >> 8);
            fr.at = x->flood_next;
            if (emu_can_inject(e, &fr) != 0) {
                emu_fail(e, "the harness's RX queue is full");
                break;
            }
        }
    }
    x->tick++;
}

static void s_can_tx(void *ctx, uint64_t cycle, uint32_t id, uint8_t len, uint8_t fd, uint8_t brs,
                     const uint8_t *data)
{
    (void)brs;
    emu_run_t *x = ctx;
    svc_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    f.fd = fd;
    memcpy(f.data, data, len);
    /* Time from the first tick, as host_sim's log counts it. */
    const double t = x->tick == 0U ? 0.0 : (double)(cycle - x->first_at) / (double)EMU_SYSCLK_HZ;
    can_dump_write(&x->dump, t, &f, 1);
    x->frames++;
    if (x->sock_open) {
        (void)can_sock_send(&x->sock, &f);
    }
    uint8_t node = 0U;
    sma_heartbeat_msg_t hb;
    uint16_t detail = 0U;
    sma_status_msg_t stm;
    if (sma_msg_lookup(id, &node) == (int)SMA_MSG_STATUS && sma_unpack_status(&stm, data, len, &detail) == SMA_PROTO_ERR_OK) {
        x->st_refused = stm.rx_refused;
        x->st_dropped = stm.tlm_dropped;
    }
    if (x->fault_at != 0U && cycle > x->fault_at && sma_msg_lookup(id, &node) == (int)SMA_MSG_HEARTBEAT &&
        sma_unpack_heartbeat(&hb, data, len, &detail) == SMA_PROTO_ERR_OK) {
        x->hb_fault = hb.fault;
        x->hb_state = hb.state;
        x->hb_after++;
    }
}

/* The run's parameter set as the stored configuration: written to the
 * emulated flash's store pages the way the firmware's cfg_save writes
 * them (firmware/config/cfg_store.c over the host's flash port). */
int pil_store_image(const ctl_params_t *p, unsigned saves, uint8_t *img, char *err, unsigned errlen)
{
    char path[512];
    snprintf(path, sizeof path, "%s/sma_pil_cfgXXXXXX", s_tmpdir());
    const int fd = mkstemp(path);
    if (fd < 0) {
        snprintf(err, errlen, "cannot make a temporary file for the configuration image");
        return -1;
    }
    close(fd);
    unlink(path);
    if (hal_flash_file_open(path, err, errlen) != 0) {
        return -1;
    }
    const cfg_store_t st = {{HAL_FLASH_CFG_PAGE0, HAL_FLASH_CFG_PAGE1}};
    cfg_info_t info;
    memset(&info, 0, sizeof info);
    info.live_slot = -1;
    cfg_status_t e = CFG_OK;
    for (unsigned i = 0U; i < saves && e == CFG_OK; ++i) {
        e = cfg_save(&st, p, &info);
    }
    int rc = e == CFG_OK ? 0 : -1;
    if (rc == 0) {
        for (uint32_t pg = 0U; pg < 2U && rc == 0; ++pg) {
            rc = hal_flash_read(HAL_FLASH_CFG_PAGE0 + pg, 0U, img + pg * HAL_FLASH_PAGE_SIZE, HAL_FLASH_PAGE_SIZE);
        }
    }
    (void)hal_flash_file_close();
    unlink(path);
    if (rc != 0) {
        snprintf(err, errlen, "the configuration record could not be made (cfg_save %d)", (int)e);
    }
    return rc;
}

static int s_merge(const pil_script_t *s, const pil_opts_t *o, pil_script_t *all)
{
    for (uint32_t i = 0U; i < s->n; ++i) {
        if (pil_script_push(all, s->f[i].after, 0U, s->f[i].f.data, s->f[i].f.len) != 0) {
            return -1;
        }
        all->f[all->n - 1U].f = s->f[i].f;
    }
    for (uint32_t i = 0U; i < o->nextra; ++i) {
        if (pil_script_push(all, o->extra[i].after, 0U, o->extra[i].f.data, o->extra[i].f.len) != 0) {
            return -1;
        }
        all->f[all->n - 1U].f = o->extra[i].f;
    }
    /* Stable by tick: the scenario's frames first within a tick. */
    for (uint32_t i = 1U; i < all->n; ++i) {
        const pil_frame_t x = all->f[i];
        uint32_t j = i;
        while (j > 0U && all->f[j - 1U].after > x.after) {
            all->f[j] = all->f[j - 1U];
            --j;
        }
        all->f[j] = x;
    }
    return 0;
}

int pil_run(sim_setup_t *su, const pil_opts_t *o, pil_result_t *r, char *err, unsigned errlen)
{
    memset(r, 0, sizeof *r);
    if (sim_setup_validate(su, err, errlen) != 0) {
        return -1;
    }
    ctl_cfg_t cfg;
    int bad = -1;
    (void)ctl_config_compile(&su->ctl, &cfg, &bad);
    const double rate = (double)cfg.rate_hz;
    const uint32_t nticks = (uint32_t)lround((su->scn.settle + su->duration) * rate);
    pil_script_t scr = {NULL, 0U, 0U}, all = {NULL, 0U, 0U};
    /* On a live bus the laptop is whoever is on it (as sma_sim run --can):
     * the board boots disarmed and nothing else drives it. */
    if ((o->can_iface == NULL && s_script(su, rate, nticks, &scr) != 0) || s_merge(&scr, o, &all) != 0) {
        free(scr.f);
        free(all.f);
        snprintf(err, errlen, "out of memory for the script");
        return -1;
    }
    free(scr.f);
    char emu_log[600] = "", host_log[600] = "";
    const char *elog = o->candump, *hlog = o->host_candump;
    if (elog == NULL) {
        snprintf(emu_log, sizeof emu_log, "%s/sma_pil_emu_%d.log", s_tmpdir(), (int)getpid());
        elog = emu_log;
    }
    if (hlog == NULL) {
        snprintf(host_log, sizeof host_log, "%s/sma_pil_host_%d.log", s_tmpdir(), (int)getpid());
        hlog = host_log;
    }
    int rc = 0;
    /* One start for both logs, so that their stamps line up. */
    const int64_t start_us = o->candump_start_set ? o->candump_start_us : can_dump_now_us();
    struct timespec w0, w1;
    clock_gettime(CLOCK_MONOTONIC, &w0);

    /* The emulated board. */
    emu_run_t *x = calloc(1, sizeof *x);
    emu_t *e = calloc(1, sizeof *e);
    uint8_t img[2U * HAL_FLASH_PAGE_SIZE];
    if (x == NULL || e == NULL) {
        snprintf(err, errlen, "out of memory");
        rc = -1;
    } else if (pil_store_image(&su->ctl, 1U, img, err, errlen) != 0) {
        rc = -1;
    } else if (can_dump_open(&x->dump, elog, "can0", start_us) != 0) {
        snprintf(err, errlen, "cannot write %s", elog);
        rc = -1;
    } else if (sim_bed_init(&x->bed, su->plant_kind == SIM_PLANT_THERMAL, &su->plant, rate, su->seed) != 0) {
        snprintf(err, errlen, "out of memory");
        rc = -1;
    }
    if (rc == 0) {
        x->e = e;
        x->su = su;
        x->rate = rate;
        x->f = all.f;
        x->n = all.n;
        x->fault = o->fault;
        x->fault_tick = (uint32_t)lround((su->scn.settle + o->fault_s) * rate);
        x->hb_fault = x->hb_state = -1;
        x->st_refused = x->st_dropped = -1;
        x->flood_from = (uint32_t)lround((su->scn.settle + o->flood_from_s) * rate);
        x->flood_to = (uint32_t)lround((su->scn.settle + o->flood_to_s) * rate);
        e->idle_shortcut = o->idle_shortcut;
        e->per.knob = o->knob;
        e->per.io.ctx = x;
        e->per.io.convert = s_convert;
        e->per.io.can_tx = s_can_tx;
        if (emu_open(e, o->elf, o->bin) != 0) {
            snprintf(err, errlen, "%s", e->why);
            rc = -1;
        } else if (o->can_iface != NULL) {
            if (can_sock_open(&x->sock, o->can_iface, S_NODE, !o->can_classic, err, errlen) != 0) {
                rc = -1;
            } else {
                x->sock_open = 1;
            }
        }
    }
    if (rc == 0) {
        memcpy(&e->flash[S_CFG_ADDR - EMU_FLASH_BASE], img, sizeof img);
        /* Until the first tick plus the run's ticks and one more for the
         * last frames to leave: the bring-up is bounded by 1 s. */
        const uint64_t period = (uint64_t)(EMU_SYSCLK_HZ / (uint64_t)rate);
        const uint64_t slice = EMU_SYSCLK_HZ / 10U;
        uint64_t end = EMU_SYSCLK_HZ;
        s_stop = 0;
        signal(SIGINT, s_on_signal);
        signal(SIGTERM, s_on_signal);
        while (e->stop != EMU_STOP_FAIL && e->cycles < end && s_stop == 0) {
            uint64_t to = e->cycles + slice < end ? e->cycles + slice : end;
            (void)emu_run(e, to);
            if (x->tick > 0U) {
                /* 1.2 s more than the compared ticks: the 1 Hz status
                 * frame after the last of them counts what was dropped. */
                end = x->first_at + ((uint64_t)nticks + 2U) * period + (EMU_SYSCLK_HZ * 6U) / 5U;
            }
            if (!o->quiet && x->tick > 0U) {
                fprintf(stderr, "\rsma_emu: %u / %u ticks", x->tick < nticks ? x->tick : nticks, nticks);
            }
        }
        if (!o->quiet) {
            fprintf(stderr, "\n");
        }
        signal(SIGINT, SIG_DFL);
        signal(SIGTERM, SIG_DFL);
        if (s_stop != 0) {
            snprintf(err, errlen, "stopped by a signal after %u ticks", x->tick);
            rc = 1;
        } else if (e->stop == EMU_STOP_FAIL) {
            snprintf(err, errlen, "the emulated board trapped: %s", e->why);
            rc = 1;
        } else if (x->tick == 0U) {
            snprintf(err, errlen, "the emulated board never ticked in 1 s (main loop %s, %u resets, %llu conversions, "
                     "%llu instructions)", e->loop_reached_at != 0U ? "reached" : "not reached", (unsigned)e->st.resets,
                     (unsigned long long)e->per.conversions, (unsigned long long)e->st.insns);
            rc = 1;
        }
        r->ticks = x->tick;
        r->emu_frames = x->frames;
        r->heating_at_fault = x->heating_at_fault;
        r->last_fault = x->hb_fault;
        r->last_state = x->hb_state;
        r->hb_after = x->hb_after;
        r->resets = e->st.resets;
        r->flood_sent = x->flood_sent;
        r->rx_filtered = e->per.rx_filtered;
        r->rx_lost = e->per.rx_lost;
        r->rx_taken = e->per.rx_taken;
        r->script_taken = x->next;
        r->status_refused = x->st_refused;
        r->status_dropped = x->st_dropped;
        r->iwdg_resets = e->per.iwdg_resets;
        r->safe_after_ms = -1.0;
        if (x->fault_at != 0U && e->per.heating == 0U) {
            const uint64_t safe_at = e->per.safe_from > x->fault_at ? e->per.safe_from : x->fault_at;
            r->safe_after_ms = 1e3 * (double)(safe_at - x->fault_at) / (double)EMU_SYSCLK_HZ;
        }
        r->sim_s = (double)e->cycles / (double)EMU_SYSCLK_HZ;
    }
    clock_gettime(CLOCK_MONOTONIC, &w1);
    r->wall_s = (double)(w1.tv_sec - w0.tv_sec) + 1e-9 * (double)(w1.tv_nsec - w0.tv_nsec);
    if (x != NULL) {
        if (x->dump.f != NULL) {
            (void)can_dump_close(&x->dump);
        }
        sim_bed_free(&x->bed);
        if (x->sock_open) {
            can_sock_close(&x->sock);
        }
    }
    if (e != NULL) {
        emu_close(e);
    }
    free(e);
    free(x);

    /* host_sim's own run of the same scenario and frames. */
    if (rc == 0 && o->compare) {
        sim_setup_t hs = *su;
        hs.duration = su->scn.settle + su->duration;
        hs.scn.settle = 0.0;
        hs.board_boot = 1U;
        if (o->host_set != NULL) {
            char kv[128];
            snprintf(kv, sizeof kv, "%s", o->host_set);
            char *eq = strchr(kv, '=');
            if (eq == NULL) {
                snprintf(err, errlen, "--host-set takes KEY=VALUE");
                free(all.f);
                return -1;
            }
            *eq = '\0';
            if (sim_setup_set(&hs, kv, eq + 1, err, errlen) != 0) {
                free(all.f);
                return -1;
            }
        }
        host_t *h = calloc(1, sizeof *h);
        if (h == NULL) {
            rc = -1;
        } else {
            h->cli.candump = hlog;
            h->cli.candump_start_us = start_us;
            h->cli.candump_start_set = 1;
            h->f = all.f;
            h->n = all.n;
            if (can_cli_open(&h->cli, &hs) != 0) {
                snprintf(err, errlen, "cannot write %s", hlog);
                rc = -1;
            } else {
                hs.bus = 1U; /* no virtual operator: the frames are the laptop */
                char e2[256];
                if (sim_run(&hs, s_host_sink, h, e2, sizeof e2) < 0) {
                    snprintf(err, errlen, "host_sim: %s", e2);
                    rc = -1;
                }
                (void)can_cli_close(&h->cli);
            }
            free(h);
        }
    }
    if (rc == 0 && o->compare) {
        r->emu_frames = 0U; /* counted again: the tlm_fd frames of the log */
        pil_tlm_t *te = pil_read_tlm(elog, nticks, &r->emu_frames, &r->gaps_emu);
        pil_tlm_t *th = pil_read_tlm(hlog, nticks, &r->host_frames, &r->gaps_host);
        if (te == NULL || th == NULL) {
            snprintf(err, errlen, "cannot read the logs back");
            rc = -1;
        } else {
            for (uint32_t k = 0U; k < nticks; ++k) {
                if (!te[k].have || !th[k].have) {
                    continue;
                }
                r->compared++;
                long va = 0, vb = 0;
                const char *fld = pil_first_field(&th[k], &te[k], &va, &vb);
                if (fld != NULL) {
                    if (r->differ++ == 0U) {
                        snprintf(r->first_diff, sizeof r->first_diff, "tick %u (%.4f s): %s host %ld, emulated %ld",
                                 k, (double)k / rate, fld, va, vb);
                    }
                }
            }
            r->missing = nticks > r->compared ? nticks - r->compared : 0U;
            /* Ticks missing from the emulated board's stream are judged by
             * the caller (a flood may lose frames the board counts). */
            if (r->differ != 0U || r->gaps_host != 0U || (long)(r->missing / 2U) > (long)r->status_dropped) {
                rc = 1;
            }
        }
        free(te);
        free(th);
    }
    if (emu_log[0] != '\0') {
        unlink(emu_log);
    }
    if (host_log[0] != '\0') {
        unlink(host_log);
    }
    free(all.f);
    return rc;
}
