/* sma_emu: the emulated STM32G474 board (docs/firmware.md "Emulated
 * board").
 *
 *   sma_emu boot --elf smadrive.elf --bin smadrive.bin [--ms N] [--knob K]...
 *       runs the image from reset with trap-filled RAM to its main loop and
 *       N ms beyond (default 20: 100 ticks at 5 kHz) and prints the boot
 *       figures. Exit 0 when the main loop was reached and nothing
 *       trapped, 1 on a trap (the reason names address, symbol and
 *       caller), 2 on bad arguments.
 *   knobs: hse_never, adc_never_cal, fdcan_stuck (hardware that does not
 *       come up: the run then reports where the firmware ended up). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "emu.h"
#include "emu_cfgtest.h"
#include "emu_pil.h"
#include "can_dump.h"
#include "ctl_config.h"
#include "emu_svd.h"

static int s_usage(const char *msg)
{
    fprintf(stderr, "sma_emu: %s\nusage: sma_emu boot --elf FILE --bin FILE [--ms N] [--knob hse_never|adc_never_cal|fdcan_stuck]...\n", msg);
    return 2;
}

typedef struct {
    uint32_t frames;
    uint64_t first_at;
} bus_t;

static void s_can_tx(void *ctx, uint64_t cycle, uint32_t id, uint8_t len, uint8_t fd, uint8_t brs,
                     const uint8_t *data)
{
    (void)id, (void)len, (void)fd, (void)brs, (void)data;
    bus_t *b = ctx;
    if (b->frames++ == 0U) {
        b->first_at = cycle;
    }
}

static int s_boot(int argc, char **argv)
{
    const char *elf = NULL, *bin = NULL;
    double ms = 20.0;
    int idle = 0;
    const char *expect = "main-loop";
    emu_knobs_t knob;
    memset(&knob, 0, sizeof knob);
    for (int i = 0; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--elf") == 0 && v != NULL) {
            elf = v;
        } else if (strcmp(a, "--bin") == 0 && v != NULL) {
            bin = v;
        } else if (strcmp(a, "--ms") == 0 && v != NULL) {
            char *end = NULL;
            ms = strtod(v, &end);
            if (end == v || *end != '\0' || !(ms >= 0.0 && ms <= 600000.0)) {
                return s_usage("--ms takes milliseconds in [0, 600000]");
            }
        } else if (strcmp(a, "--idle-shortcut") == 0) {
            idle = 1;
            continue;
        } else if (strcmp(a, "--expect") == 0 && v != NULL) {
            if (strcmp(v, "main-loop") != 0 && strcmp(v, "watchdog-loop") != 0 && strcmp(v, "no-can") != 0) {
                return s_usage("--expect main-loop, watchdog-loop or no-can");
            }
            expect = v;
        } else if (strcmp(a, "--knob") == 0 && v != NULL) {
            if (strcmp(v, "hse_never") == 0) {
                knob.hse_never = 1U;
            } else if (strcmp(v, "adc_never_cal") == 0) {
                knob.adc_never_cal = 1U;
            } else if (strcmp(v, "fdcan_stuck") == 0) {
                knob.fdcan_stuck = 1U;
            } else {
                return s_usage("unknown --knob (hse_never, adc_never_cal, fdcan_stuck)");
            }
        } else {
            return s_usage(v == NULL ? "an option without its value" : "unknown option");
        }
        ++i;
    }
    if (elf == NULL || bin == NULL) {
        return s_usage("--elf and --bin are required");
    }
    emu_t *e = calloc(1, sizeof *e);
    if (e == NULL) {
        return 1;
    }
    e->per.knob = knob;
    e->idle_shortcut = idle;
    bus_t bus = {0U, 0U};
    e->per.io.ctx = &bus;
    e->per.io.can_tx = s_can_tx;
    /* Knobs that stop the bring-up end in a watchdog reset: allowed. */
    const int wdg_loop = strcmp(expect, "watchdog-loop") == 0;
    e->per.allow_reset = (uint8_t)wdg_loop;
    if (emu_open(e, elf, bin) != 0) {
        fprintf(stderr, "sma_emu: %s\n", e->why);
        emu_close(e);
        free(e);
        return 1;
    }
    const uint32_t main_at = emu_elf_addr(&e->elf, "main");
    emu_set_mark(e, main_at);
    emu_stop_t st = emu_run(e, EMU_SYSCLK_HZ); /* 1 s bound to reach main */
    const uint64_t to_main = e->st.insns;
    const uint64_t to_main_cycles = e->cycles;
    emu_set_mark(e, 0U);
    int rc = 0;
    if (st != EMU_STOP_MARK) {
        printf("boot: FAIL before main: %s\n", st == EMU_STOP_FAIL ? e->why : "main not reached in 1 s");
        rc = 1;
    } else {
        printf("boot: reset -> main: %llu instructions\n", (unsigned long long)to_main);
        const uint64_t end = e->cycles + (uint64_t)(ms * 1e-3 * (double)EMU_SYSCLK_HZ) + EMU_SYSCLK_HZ / 5U;
        /* Run to the main loop (bounded by 200 ms of bring-up), then ms more. */
        while (e->loop_reached_at == 0U && e->stop != EMU_STOP_FAIL && e->cycles < end) {
            st = emu_run(e, e->cycles + EMU_SYSCLK_HZ / 1000U);
        }
        if (e->loop_reached_at == 0U) {
            printf("boot: FAIL main loop not reached: %s\n", e->stop == EMU_STOP_FAIL ? e->why : "timeout");
            rc = 1;
        } else {
            printf("boot: reset -> main loop: %llu instructions, %.3f ms simulated (the bring-up's waits "
                   "included)\n",
                   (unsigned long long)e->loop_reached_insns, (double)e->loop_reached_at * 1e3 / (double)EMU_SYSCLK_HZ);
            const uint64_t t1 = e->loop_reached_at + (uint64_t)(ms * 1e-3 * (double)EMU_SYSCLK_HZ);
            st = emu_run(e, t1);
            if (st == EMU_STOP_FAIL) {
                printf("boot: FAIL after the main loop: %s\n", e->why);
                rc = 1;
            }
        }
    }
    (void)to_main_cycles;
    printf("run: %.3f ms simulated, %llu instructions, %llu interrupts, %llu conversions, %u CAN frames sent, "
           "%llu resets (%u by IWDG), %llu main-loop passes\n",
           (double)e->cycles * 1e3 / (double)EMU_SYSCLK_HZ, (unsigned long long)e->st.insns,
           (unsigned long long)e->st.irqs, (unsigned long long)e->per.conversions, bus.frames,
           (unsigned long long)e->st.resets, e->per.iwdg_resets, (unsigned long long)e->loop_tops);
    printf("RAM: %llu reads, %llu writes tracked; DAC codes at the end %u %u; amplifier enable (PB) ODR 0x%04x\n",
           (unsigned long long)e->st.ram_reads, (unsigned long long)e->st.ram_writes, e->per.dac_code[0],
           e->per.dac_code[1], emu_reg_get(e, 0x48000414U));
    emu_periph_report(e, stdout);
    printf("heaters: largest DAC code %u, amplifier enable %s\n", e->per.dac_max,
           e->per.amp_ever != 0U ? "driven high" : "never high");
    if (wdg_loop) {
        /* Bring-up that never finishes must end in watchdog resets with the
         * heaters off the whole time (docs/safety.md). */
        const int ok = e->loop_reached_at == 0U && e->per.iwdg_resets >= 1U && e->per.dac_max == 0U &&
                       e->per.amp_ever == 0U && e->stop != EMU_STOP_FAIL;
        printf("expect watchdog-loop: %u IWDG resets, main loop %s: %s\n", e->per.iwdg_resets,
               e->loop_reached_at == 0U ? "never reached" : "reached", ok ? "as expected" : "NOT as expected");
        rc = ok ? 0 : 1;
    } else if (strcmp(expect, "no-can") == 0 && rc == 0) {
        printf("expect no-can: %u frames sent\n", bus.frames);
        rc = bus.frames == 0U ? 0 : 1;
    }
    if (rc == 0 && !wdg_loop && (e->per.dac_max != 0U || e->per.amp_ever != 0U)) {
        printf("boot: the heaters were driven while the board was never armed\n");
        rc = 1;
    }
    if (e->stop == EMU_STOP_FAIL) {
        printf("registers at the failure: %s\n", e->regs);
    }
    printf("boot: %s\n", rc == 0 ? "PASS" : "FAIL");
    emu_close(e);
    free(e);
    return rc;
}

/* sma_emu run: a scenario in closed loop on the emulated board (and with
 * --compare on host_sim's virtual board too, telemetry compared). */
static int s_pil(int argc, char **argv)
{
    const char *scenario = NULL, *plant = "thesis";
    pil_opts_t o;
    memset(&o, 0, sizeof o);
    o.compare = 0;
    double duration = -1.0;
    long seed = 1;
    const pil_fault_t *fault = NULL;
    const char *rx_path = NULL;
    static char sets[64][128];
    int nset = 0;
    for (int i = 0; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--compare") == 0) {
            o.compare = 1;
            continue;
        }
        if (strcmp(a, "--idle-shortcut") == 0) {
            o.idle_shortcut = 1;
            continue;
        }
        if (strcmp(a, "--quiet") == 0) {
            o.quiet = 1;
            continue;
        }
        if (v == NULL) {
            return s_usage("an option without its value");
        }
        if (strcmp(a, "--elf") == 0) {
            o.elf = v;
        } else if (strcmp(a, "--bin") == 0) {
            o.bin = v;
        } else if (strcmp(a, "--scenario") == 0) {
            scenario = v;
        } else if (strcmp(a, "--plant") == 0) {
            plant = v;
        } else if (strcmp(a, "--candump") == 0) {
            o.candump = v;
        } else if (strcmp(a, "--host-candump") == 0) {
            o.host_candump = v;
        } else if (strcmp(a, "--candump-start") == 0) {
            if (can_dump_parse_start(v, &o.candump_start_us) != 0) {
                return s_usage("--candump-start takes epoch seconds with up to 6 decimals");
            }
            o.candump_start_set = 1;
        } else if (strcmp(a, "--duration") == 0) {
            char *end = NULL;
            duration = strtod(v, &end);
            if (end == v || *end != '\0' || !(duration > 0.0 && duration <= 3600.0)) {
                return s_usage("--duration takes seconds in (0, 3600]");
            }
        } else if (strcmp(a, "--seed") == 0) {
            char *end = NULL;
            seed = strtol(v, &end, 10);
            if (end == v || *end != '\0' || seed < 0) {
                return s_usage("--seed takes a whole number >= 0");
            }
        } else if (strcmp(a, "--fault") == 0) {
            const char *at = strchr(v, '@');
            static char fname[32];
            if (at == NULL || (size_t)(at - v) >= sizeof fname) {
                return s_usage("--fault NAME@SECONDS (sma_emu faults)");
            }
            memcpy(fname, v, (size_t)(at - v));
            fname[at - v] = '\0';
            char *end = NULL;
            o.fault_s = strtod(at + 1, &end);
            if (end == at + 1 || *end != '\0' || !(o.fault_s >= 0.0)) {
                return s_usage("--fault NAME@SECONDS: SECONDS >= 0");
            }
            for (unsigned k = 0U; k < pil_nfaults; ++k) {
                if (strcmp(pil_faults[k].name, fname) == 0) {
                    fault = &pil_faults[k];
                }
            }
            if (fault == NULL) {
                return s_usage("unknown fault (sma_emu faults lists them)");
            }
            o.fault = fault->name;
        } else if (strcmp(a, "--rx-flood") == 0) {
            char *end = NULL;
            o.flood_from_s = strtod(v, &end);
            if (end == v || *end != ':') {
                return s_usage("--rx-flood FROM:TO (seconds)");
            }
            const char *t2 = end + 1;
            o.flood_to_s = strtod(t2, &end);
            if (end == t2 || *end != '\0' || !(o.flood_to_s > o.flood_from_s) || o.flood_from_s < 0.0) {
                return s_usage("--rx-flood FROM:TO with 0 <= FROM < TO");
            }
        } else if (strcmp(a, "--rx") == 0) {
            rx_path = v;
        } else if (strcmp(a, "--can") == 0) {
            o.can_iface = v;
        } else if (strcmp(a, "--can-mode") == 0) {
            if (strcmp(v, "fd") != 0 && strcmp(v, "classic") != 0) {
                return s_usage("--can-mode fd or classic");
            }
            o.can_classic = strcmp(v, "classic") == 0;
        } else if (strcmp(a, "--host-set") == 0) {
            o.host_set = v;
        } else if (strcmp(a, "--set") == 0) {
            if (nset >= 64 || strlen(v) >= sizeof sets[0] || strchr(v, '=') == NULL) {
                return s_usage("--set takes key=value (at most 64)");
            }
            snprintf(sets[nset++], sizeof sets[0], "%s", v);
        } else {
            return s_usage("unknown option");
        }
        ++i;
    }
    if (o.elf == NULL || o.bin == NULL || scenario == NULL) {
        return s_usage("run needs --elf, --bin and --scenario");
    }
    static sim_setup_t su;
    char err[512] = "";
    if (sim_setup_init(&su, scenario, err, sizeof err) != 0) {
        fprintf(stderr, "sma_emu: %s\n", err);
        return 2;
    }
    if (strcmp(plant, "thermal") == 0) {
        su.plant_kind = SIM_PLANT_THERMAL;
    } else if (strcmp(plant, "thesis") != 0) {
        return s_usage("--plant thesis or thermal");
    }
    for (int i = 0; i < nset; ++i) {
        char *eq = strchr(sets[i], '=');
        *eq = '\0';
        if (sim_setup_set(&su, sets[i], eq + 1, err, sizeof err) != 0) {
            fprintf(stderr, "sma_emu: %s\n", err);
            return 2;
        }
    }
    if (duration > 0.0) {
        su.duration = duration;
    }
    su.seed = (uint64_t)seed;
    pil_frame_t *extra = NULL;
    if (rx_path != NULL) {
        ctl_cfg_t cfg;
        int bad = -1;
        if (ctl_config_compile(&su.ctl, &cfg, &bad) != PRM_OK ||
            pil_read_candump(rx_path, (double)cfg.rate_hz, &extra, &o.nextra, err, sizeof err) != 0) {
            fprintf(stderr, "sma_emu: %s\n", err[0] != '\0' ? err : "the parameter set does not compile");
            return 2;
        }
        o.extra = extra;
    }
    pil_result_t r;
    const int rc = pil_run(&su, &o, &r, err, sizeof err);
    free(extra);
    if (rc < 0) {
        fprintf(stderr, "sma_emu: %s\n", err);
        return 2;
    }
    printf("run: %s on the %s plant, %llu ticks (%.3f s simulated incl. the bring-up) in %.2f s wall: "
           "%.2f x real time%s\n",
           su.scn.name, plant, (unsigned long long)r.ticks, r.sim_s, r.wall_s,
           r.wall_s > 0.0 ? r.sim_s / r.wall_s : 0.0, o.idle_shortcut ? " (idle shortcut)" : " (full main loop)");
    if (o.compare) {
        printf("compare: %llu ticks of tlm_fd telemetry compared (%llu emulated frames, %llu host_sim frames, "
               "gaps %u / %u), %llu differ%s%s\n",
               (unsigned long long)r.compared, (unsigned long long)r.emu_frames, (unsigned long long)r.host_frames,
               r.gaps_emu, r.gaps_host, (unsigned long long)r.differ, r.differ != 0U ? "; first: " : "",
               r.first_diff);
        if (r.missing > 2U) {
            /* The board's TX queue was full (a bus too slow for the
             * stream): the loss must be counted in its status. */
            printf("compare: %llu ticks missing from the emulated board's stream (%llu frames); its status counts %d "
                   "telemetry frames dropped: %s\n",
                   (unsigned long long)r.missing, (unsigned long long)(r.missing / 2U), r.status_dropped,
                   (long)(r.missing / 2U) <= (long)r.status_dropped ? "counted" : "NOT counted");
        }
    }
    int ok = rc == 0;
    if (fault != NULL) {
        /* The fault's checks: the heaters were on, are at 0 within the
         * bound and stay so, the reason is in the heartbeat afterwards
         * (after the reboot where there is one). */
        const int reset_ok = fault->resets ? (r.resets >= 1U && (strcmp(fault->name, "stall") == 0) == (r.iwdg_resets >= 1U))
                                           : r.resets == 0U;
        const int f_ok = r.heating_at_fault && r.safe_after_ms >= 0.0 && r.safe_after_ms <= fault->bound_ms &&
                         r.last_fault == (int)fault->code && r.hb_after > 0U && reset_ok;
        printf("fault %s at %.3f s: heaters %s at the fault; at 0 %.3f ms after it (bound %.1f ms)%s; "
               "%llu resets (%llu by IWDG); %u heartbeats after it, the last: state %d, fault %d (expected %u): %s\n",
               fault->name, o.fault_s, r.heating_at_fault ? "on" : "OFF (nothing to prove)", r.safe_after_ms,
               fault->bound_ms, r.safe_after_ms < 0.0 ? " NEVER" : "", (unsigned long long)r.resets,
               (unsigned long long)r.iwdg_resets, r.hb_after, r.last_state, r.last_fault, fault->code,
               f_ok ? "as expected" : "NOT as expected");
        printf("fault %s: %s\n", fault->name, fault->why);
        ok = ok && f_ok;
    }
    if (o.flood_to_s > o.flood_from_s) {
        /* Every frame to this board the filter passed was refused and
         * counted by the board (nothing acted on it: the comparison), none
         * lost in the FIFO unseen, no telemetry lost. */
        const long expect = (long)r.rx_taken - (long)r.script_taken;
        /* tlm_fd frames missing (2 ticks a frame; the last tick may be
         * unsent) must be among the frames the board counts as dropped. */
        const long lost = (long)(r.missing / 2U);
        const int fl_ok = r.rx_lost == 0U && r.status_refused >= 0 &&
                          (long)r.status_refused == (expect & 0xFFFF) && r.status_dropped >= lost;
        printf("flood %.3f-%.3f s: %llu frames sent, %u dropped by the filter, %u lost in the RX FIFO, %u taken "
               "(%u the laptop's); the board's status: %d refused (expected %ld), %d telemetry frames dropped "
               "(tlm_fd frames missing: %ld): %s\n",
               o.flood_from_s, o.flood_to_s, (unsigned long long)r.flood_sent, r.rx_filtered, r.rx_lost,
               r.rx_taken, r.script_taken, r.status_refused, expect, r.status_dropped, lost,
               fl_ok ? "as expected" : "NOT as expected");
        ok = ok && fl_ok;
    }
    if (rc != 0 && err[0] != '\0') {
        printf("run: %s\n", err);
    }
    printf("run: %s\n", ok ? "PASS" : "FAIL");
    return ok ? 0 : 1;
}

/* sma_emu bench: the emulator's speed in simulated seconds per wall
 * second on fig6.22 (the diff loop with the full tlm_fd stream), with the
 * idle shortcut and with every main-loop pass executed. Prints; the
 * figures are machine-dependent, so nothing is judged. */
static int s_bench(int argc, char **argv)
{
    const char *elf = NULL, *bin = NULL;
    double secs = 2.0;
    for (int i = 0; i + 1 < argc; i += 2) {
        if (strcmp(argv[i], "--elf") == 0) {
            elf = argv[i + 1];
        } else if (strcmp(argv[i], "--bin") == 0) {
            bin = argv[i + 1];
        } else if (strcmp(argv[i], "--seconds") == 0) {
            char *end = NULL;
            secs = strtod(argv[i + 1], &end);
            if (end == argv[i + 1] || *end != '\0' || !(secs > 0.0 && secs <= 600.0)) {
                return s_usage("--seconds takes (0, 600]");
            }
        } else {
            return s_usage("bench takes --elf, --bin, --seconds");
        }
    }
    if (elf == NULL || bin == NULL || (argc % 2) != 0) {
        return s_usage("bench needs --elf and --bin");
    }
    for (int idle = 1; idle >= 0; --idle) {
        static sim_setup_t su;
        char err[512] = "";
        if (sim_setup_init(&su, "fig6.22", err, sizeof err) != 0) {
            fprintf(stderr, "sma_emu: %s\n", err);
            return 2;
        }
        su.scn.settle = 0.0;
        su.duration = secs;
        pil_opts_t o;
        memset(&o, 0, sizeof o);
        o.elf = elf;
        o.bin = bin;
        o.idle_shortcut = idle;
        o.quiet = 1;
        pil_result_t r;
        if (pil_run(&su, &o, &r, err, sizeof err) != 0) {
            fprintf(stderr, "sma_emu: %s\n", err);
            return 1;
        }
        printf("bench: %s: %.3f s simulated in %.3f s wall = %.2f simulated s per wall s (%llu ticks)\n",
               idle ? "idle shortcut" : "full main loop", r.sim_s, r.wall_s, r.sim_s / r.wall_s,
               (unsigned long long)r.ticks);
    }
    return 0;
}

static int s_config(int argc, char **argv)
{
    const char *elf = NULL, *bin = NULL;
    int quiet = 0;
    for (int i = 0; i < argc; ++i) {
        if (strcmp(argv[i], "--quiet") == 0) {
            quiet = 1;
        } else if (i + 1 < argc && strcmp(argv[i], "--elf") == 0) {
            elf = argv[++i];
        } else if (i + 1 < argc && strcmp(argv[i], "--bin") == 0) {
            bin = argv[++i];
        } else {
            return s_usage("config takes --elf, --bin, --quiet");
        }
    }
    if (elf == NULL || bin == NULL) {
        return s_usage("config needs --elf and --bin");
    }
    ctl_params_t p;
    ctl_params_defaults(&p);
    static uint8_t img[4096];
    char err[256];
    if (pil_store_image(&p, 2U, img, err, sizeof err) != 0) {
        fprintf(stderr, "sma_emu: %s\n", err);
        return 1;
    }
    return emu_cfgtest(elf, bin, img, quiet);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        return s_usage("no command");
    }
    if (strcmp(argv[1], "boot") == 0) {
        return s_boot(argc - 2, argv + 2);
    }
    if (strcmp(argv[1], "run") == 0) {
        return s_pil(argc - 2, argv + 2);
    }
    if (strcmp(argv[1], "config") == 0) {
        return s_config(argc - 2, argv + 2);
    }
    if (strcmp(argv[1], "bench") == 0) {
        return s_bench(argc - 2, argv + 2);
    }
    return s_usage("unknown command");
}
