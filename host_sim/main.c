/* sma_sim: the host simulator's command line (README.md, docs/protocol.md).
 *   sma_sim run --scenario NAME [--plant thesis|thermal] [--set key=value]...
 *               [--duration S] [--seed N] [--csv FILE] [--every N] [--quiet]
 *               [--flash FILE]
 *   sma_sim calibrate --flash FILE [bed and procedure options]
 *   sma_sim config show|export --flash FILE
 *   sma_sim sysid ... | replay ... (sysid_cmd.c, replay_cmd.c)
 *   sma_sim list | faults | params | bench [--scenario NAME] [--duration S]
 *   sma_sim help, and -h / --help after any command: its usage, exit 0.
 * --flash FILE is the board's configuration flash (host_sim/board_store.h):
 * run boots from its newest valid record (none, or no such file: an erased
 * board, compiled defaults, UNCALIBRATED and refusing to arm; config show
 * and export refuse a missing file); without --flash the simulated
 * bed's ideal sensors make the compiled defaults its calibration.
 * Exit status: 0 success, 2 bad input (one line on stderr naming the
 * problem), 1 a run-time failure (e.g. a write error).
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "board_store.h"
#include "cal_proc.h"
#include "calibrate.h"
#include "can_cli.h"
#include "model_opts.h"
#include "csv.h"
#include "sim.h"
#include "summary.h"
#include "sysid_cmd.h"
#include "replay_cmd.h"

#define EXIT_BAD_INPUT 2

/* One subcommand's usage (the text after "usage: "; continuation lines
 * indented to line up under it) and the options it takes without a value,
 * which s_wants_help must step over one word at a time. */
typedef struct {
    const char *name;
    const char *usage;
    const char *flags[2]; /* NULL-terminated */
    const char *examples; /* printed after the usage by --help */
} cmd_usage_t;

static const cmd_usage_t s_cmds[] = {
    {"run",
     "sma_sim run --scenario NAME [--plant thesis|thermal] [--set key=value]... [--duration S]\n"
     "               [--seed N] [--csv FILE] [--every N] [--fault NAME@S[:ARG]]... [--quiet]\n"
     "               [--candump FILE [--candump-start EPOCH]] [--can IFACE] [--node N] [--serial N]\n"
     "               [--can-mode fd|classic]\n"
     "               [--stream NAME=DIV[,NAME=DIV...]]\n"
     "               [--flash FILE]   (a FILE that does not exist is an erased board:\n"
     "                                 compiled defaults, UNCALIBRATED, arming refused)\n",
     {"--quiet", NULL},
     "Examples:\n"
     "  sma_sim run --scenario fig5.4 --csv fig5.4.csv            # thesis fig. 5.4, CSV of every tick\n"
     "  sma_sim run --scenario fig6.22 --plant thermal --set force.kp=80 --quiet --csv run.csv\n"
     "  sma_sim run --scenario fig6.22 --fault wire_open_left@2    # a fault at 2 s (sma_sim faults)\n"
     "  sma_sim run --scenario fig6.22 --candump run.log --candump-start 1700000000\n"
     "  sma_sim run --scenario fig6.22 --can vcan0 --flash board.img  # a virtual board on a bus\n"},
    {"calibrate",
     "sma_sim calibrate --flash FILE [--plant thesis|thermal] [--set bed.key=value]...\n"
     "               [--seed N] [--mass KG] [--r-known OHM] [--amp-dac CODE] [--r0-dac CODE]\n"
     "               [--samples N] [--tare-std CODES] [--dry-run]\n",
     {"--dry-run", NULL},
     "Examples:\n"
     "  sma_sim calibrate --flash board.img --set sensor.lc_l_scale=0.96 --set sensor.lc_r_scale=0.94\n"
     "  sma_sim calibrate --flash board.img --dry-run --set sensor.lc_l_scale=0.96 \\\n"
     "      --set sensor.lc_r_scale=0.94 --set sensor.noise=0.002   # print, save nothing\n"},
    {"config", "sma_sim config show|export --flash FILE   (FILE must exist)\n", {NULL},
     "Examples:\n"
     "  sma_sim config show --flash board.img\n"
     "  sma_sim config export --flash board.img > board.cfg\n"},
    {"sysid",
     "sma_sim sysid --scenario NAME --csv FILE [--plant thesis|thermal] [--set key=value]...\n"
     "               [--seed N] [--every N] [--quiet]\n",
     {"--quiet", NULL},
     "Examples:\n"
     "  sma_sim sysid --scenario fig4.12 --csv sweep.csv            # the board's sweep, fig. 4.12\n"
     "  sma_sim sysid --scenario fig4.12 --plant thermal --csv sweep.csv --quiet\n"},
    {"replay", "sma_sim replay --candump FILE|- [--node N] [--csv FILE] [--every N] [--quiet]\n",
     {"--quiet", NULL},
     "Examples:\n"
     "  sma_sim run --scenario fig6.22 --candump raw.log --stream tlm_fd=0,tlm_raw=1\n"
     "  sma_sim replay --candump raw.log --csv replayed.csv        # every signal of every tick\n"},
    {"list", "sma_sim list\n", {NULL},
     "Examples:\n"
     "  sma_sim list                                               # one scenario a line\n"},
    {"faults", "sma_sim faults\n", {NULL},
     "Examples:\n"
     "  sma_sim faults                                             # the names --fault takes\n"},
    {"params", "sma_sim params\n", {NULL},
     "Examples:\n"
     "  sma_sim params | grep force.                              # keys, units, ranges\n"},
    {"bench",
     "sma_sim bench [--scenario NAME] [--plant thesis|thermal] [--set key=value]... "
     "[--duration S] [--seed N]\n",
     {"--quiet", NULL},
     "Examples:\n"
     "  sma_sim bench --scenario fig6.22 --duration 60             # simulated s per wall s\n"},
};

#define S_NCMDS ((int)(sizeof s_cmds / sizeof s_cmds[0]))

static void s_usage(FILE *f)
{
    for (int k = 0; k < S_NCMDS; ++k) {
        fputs(k == 0 ? "usage: " : "       ", f);
        fputs(s_cmds[k].usage, f);
    }
}

static const cmd_usage_t *s_find_cmd(const char *name)
{
    for (int k = 0; k < S_NCMDS; ++k) {
        if (strcmp(s_cmds[k].name, name) == 0) {
            return &s_cmds[k];
        }
    }
    return NULL;
}

/* -h or --help where the command's parser would read an option name: an
 * option's value (e.g. --csv --help, a file called "--help") is skipped as
 * the parser skips it, so help never swallows a value. Every subcommand's
 * parser takes "--name value" pairs, the flags on their own, and config's
 * show|export as a word of its own. */
static int s_wants_help(const cmd_usage_t *c, int argc, char **argv)
{
    for (int i = 2; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            return 1;
        }
        int flag = 0;
        for (int k = 0; c->flags[k] != NULL; ++k) {
            flag = flag || strcmp(a, c->flags[k]) == 0;
        }
        if (!flag && strncmp(a, "--", 2) == 0) {
            ++i; /* its value */
        }
    }
    return 0;
}

static int s_parse_long(const char *s, long lo, long hi, long *out)
{
    char *end = NULL;
    errno = 0;
    const long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno != 0 || v < lo || v > hi) {
        return -1;
    }
    *out = v;
    return 0;
}

static int s_parse_double(const char *s, double lo, double hi, double *out)
{
    char *end = NULL;
    errno = 0;
    const double v = strtod(s, &end);
    if (end == s || *end != '\0' || errno != 0 || !(v >= lo) || !(v <= hi)) {
        return -1;
    }
    *out = v;
    return 0;
}

static void s_print_table(const prm_def_t *defs, int n)
{
    for (int i = 0; i < n; ++i) {
        printf("%-20s %12g  %-10s [%g, %g]%s  %s\n", defs[i].key,
               (double)defs[i].def, defs[i].unit, (double)defs[i].min,
               (double)defs[i].max, defs[i].integer ? " int" : "", defs[i].help);
    }
}

typedef struct {
    const char *scenario;
    const char *csv;
    model_opts_t model; /* --plant, --set */
    const char *faults[FLT_MAX_EVENTS];
    int nfaults;
    double duration;
    long seed;
    long every;
    int quiet;
    const char *flash; /* --flash FILE: the board's configuration flash */
    can_cli_t can; /* --candump, --can, --node, --can-mode */
} opts_t;

/* The board's store for the run (main loop side; one board per process). */
static board_store_t s_store;

static int s_parse_opts(int argc, char **argv, opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->duration = -1.0;
    o->every = 1;
    model_opts_init(&o->model);
    for (int i = 2; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : NULL;
        if (strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
            continue;
        }
        if (v == NULL) {
            fprintf(stderr, "error: %s needs a value\n", a);
            return -1;
        }
        ++i;
        const int can_rc = can_cli_opt(&o->can, a, v);
        if (can_rc != 0) {
            if (can_rc < 0) {
                return -1;
            }
            continue;
        }
        const int model_rc = model_opts_parse(&o->model, a, v);
        if (model_rc != 0) {
            if (model_rc < 0) {
                return -1;
            }
            continue;
        }
        if (strcmp(a, "--scenario") == 0) {
            o->scenario = v;
        } else if (strcmp(a, "--csv") == 0) {
            o->csv = v;
        } else if (strcmp(a, "--flash") == 0) {
            o->flash = v;
        } else if (strcmp(a, "--fault") == 0) {
            if (o->nfaults >= FLT_MAX_EVENTS) {
                fprintf(stderr, "error: more than %d --fault options\n", FLT_MAX_EVENTS);
                return -1;
            }
            o->faults[o->nfaults++] = v;
        } else if (strcmp(a, "--duration") == 0) {
            if (s_parse_double(v, 0.0, 1.0e6, &o->duration) != 0) {
                fprintf(stderr, "error: --duration '%s': expected seconds in [0, 1e6]\n", v);
                return -1;
            }
        } else if (strcmp(a, "--seed") == 0) {
            if (s_parse_long(v, 0, 2147483647L, &o->seed) != 0) {
                fprintf(stderr, "error: --seed '%s': expected a whole number in [0, 2147483647]\n", v);
                return -1;
            }
        } else if (strcmp(a, "--every") == 0) {
            if (s_parse_long(v, 1, 1000000L, &o->every) != 0) {
                fprintf(stderr, "error: --every '%s': expected a whole number in [1, 1000000]\n", v);
                return -1;
            }
        } else {
            fprintf(stderr, "error: unknown option '%s'\n", a);
            return -1;
        }
    }
    return 0;
}

static int s_setup(const opts_t *o, sim_setup_t *su)
{
    char err[512];
    if (o->scenario == NULL) {
        fprintf(stderr, "error: --scenario NAME is required (see 'sma_sim list')\n");
        return -1;
    }
    if (sim_setup_init(su, o->scenario, err, sizeof err) != 0) {
        fprintf(stderr, "error: %s\n", err);
        return -1;
    }
    su->plant_kind = o->model.plant_kind;
    if (o->flash != NULL) {
        /* Boot: the stored set replaces the defaults, then the scenario's
         * 'set' lines and --set act on it as an operator's changes would. */
        ctl_params_t stored;
        if (board_store_open(&s_store, o->flash, &stored, err, sizeof err) != 0) {
            fprintf(stderr, "error: %s\n", err);
            return -1;
        }
        su->ctl = stored;
        su->uncalibrated = !s_store.calibrated;
        su->cfg_info = s_store.info;
        for (int i = 0; i < su->scn.nset; ++i) {
            char v[32];
            snprintf(v, sizeof v, "%.9g", (double)su->scn.set[i].value);
            if (sim_setup_set(su, su->scn.set[i].key, v, err, sizeof err) != 0) {
                fprintf(stderr, "error: %s: %s\n", su->scn.path, err);
                return -1;
            }
        }
        if (!o->quiet) {
            char line[1024];
            board_store_describe(&s_store, line, sizeof line);
            printf("board: %s\n", line);
        }
    }
    if (model_opts_apply(&o->model, su, 0) != 0) {
        return -1;
    }
    if (o->duration >= 0.0) {
        su->duration = o->duration;
    }
    su->seed = (uint64_t)o->seed;
    flt_init(&su->faults);
    for (int i = 0; i < o->nfaults; ++i) {
        if (flt_parse(&su->faults, o->faults[i], err, sizeof err) != 0) {
            fprintf(stderr, "error: %s\n", err);
            return -1;
        }
    }
    if (sim_setup_validate(su, err, sizeof err) != 0) {
        fprintf(stderr, "error: %s\n", err);
        return -1;
    }
    if (flt_check_end(&su->faults, su->duration, (double)su->ctl.v[CTL_P_RATE], err,
                      sizeof err) != 0) {
        fprintf(stderr, "error: %s\n", err);
        return -1;
    }
    return 0;
}

typedef struct {
    csv_writer_t *csv;
    summary_t *sum;
    can_cli_t *can;
} fanout_t;

static void s_fanout(void *ctx, const sim_tick_t *tk)
{
    fanout_t *f = ctx;
    if (f->csv != NULL) {
        csv_sink(f->csv, tk);
    }
    if (f->sum != NULL) {
        summary_sink(f->sum, tk);
    }
    if (f->can != NULL) {
        can_cli_sink(f->can, tk);
    }
}

static int s_cmd_run(int argc, char **argv)
{
    opts_t o;
    if (s_parse_opts(argc, argv, &o) != 0) {
        return EXIT_BAD_INPUT;
    }
    static sim_setup_t su;
    if (s_setup(&o, &su) != 0) {
        return EXIT_BAD_INPUT;
    }
    csv_writer_t csv;
    fanout_t fan = {NULL, NULL, NULL};
    if (can_cli_open(&o.can, &su) != 0) {
        return EXIT_BAD_INPUT;
    }
    if (can_cli_active(&o.can)) {
        fan.can = &o.can;
    }
    if (o.csv != NULL) {
        /* Fail before the run, not after a long simulation. */
        if (csv_open(&csv, o.csv, o.every) != 0) {
            fprintf(stderr, "error: --csv %s: cannot write: %s\n", o.csv, strerror(errno));
            if (csv.f != NULL) {
                fclose(csv.f);
            }
            (void)can_cli_close(&o.can);
            return EXIT_BAD_INPUT;
        }
        fan.csv = &csv;
    }
    summary_t sum;
    const int want_summary = !o.quiet && su.duration <= 3600.0;
    if (want_summary) {
        if (summary_init(&sum, &su) != 0) {
            summary_free(&sum);
            fprintf(stderr, "error: out of memory for the run summary\n");
            (void)can_cli_close(&o.can);
            return 1;
        }
        fan.sum = &sum;
    }
    char err[512];
    const long n = sim_run(&su, s_fanout, &fan, err, sizeof err);
    int rc = 0;
    if (n < 0) {
        fprintf(stderr, "error: %s\n", err);
        rc = 1;
    }
    if (fan.csv != NULL && csv_close(&csv) != 0) {
        fprintf(stderr, "error: writing %s failed\n", o.csv);
        rc = 1;
    }
    /* Always: can_cli_open holds the capture buffer even with no output. */
    if (can_cli_close(&o.can) != 0) {
        rc = 1;
    }
    if (board_store_close(&s_store) != 0) {
        fprintf(stderr, "error: --flash %s: writing the image failed\n", o.flash);
        rc = 1;
    }
    if (want_summary) {
        if (rc == 0) {
            summary_print(&sum, &su, stdout);
        }
        summary_free(&sum);
    }
    return rc;
}

static double s_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void s_null_sink(void *ctx, const sim_tick_t *tk)
{
    (void)ctx;
    (void)tk;
}

static int s_cmd_bench(int argc, char **argv)
{
    opts_t o;
    if (s_parse_opts(argc, argv, &o) != 0) {
        return EXIT_BAD_INPUT;
    }
    if (o.scenario == NULL) {
        o.scenario = "fig6.22";
    }
    static sim_setup_t su;
    if (s_setup(&o, &su) != 0) {
        return EXIT_BAD_INPUT;
    }
    if (o.duration < 0.0) {
        su.duration = 160.0; /* ten cycles of fig. 6.22's 16 s sequence */
    }
    char err[512];
    const double rate = (double)su.ctl.v[CTL_P_RATE];
    printf("bench: scenario %s, plant %s, %.0f s simulated, %.0f Hz\n",
           su.scn.name, o.model.plant_name, su.duration, rate);
    for (int pass = 0; pass < 2; ++pass) {
        csv_writer_t csv;
        char path[] = "/tmp/sma_bench_XXXXXX";
        if (pass == 1) {
            const int fd = mkstemp(path);
            if (fd < 0 || close(fd) != 0 || csv_open(&csv, path, 1) != 0) {
                fprintf(stderr, "error: cannot write a temporary CSV in /tmp\n");
                return 1;
            }
        }
        const clock_t c0 = clock();
        const double t0 = s_now();
        const long n = sim_run(&su, pass == 1 ? csv_sink : s_null_sink,
                               pass == 1 ? (void *)&csv : NULL, err, sizeof err);
        const double wall = s_now() - t0;
        const double cpu = (double)(clock() - c0) / CLOCKS_PER_SEC;
        if (pass == 1) {
            (void)csv_close(&csv);
            (void)remove(path);
        }
        if (n < 0) {
            fprintf(stderr, "error: %s\n", err);
            return 1;
        }
        const double sim_s = su.duration + su.scn.settle;
        const double ticks = sim_s * rate;
        printf("%-14s ticks %.0f  wall %.3f s  cpu %.3f s  ticks/s %.3g  "
               "real-time factor %.0fx\n",
               pass == 0 ? "no CSV" : "CSV every tick", ticks, wall, cpu,
               ticks / cpu, sim_s / cpu);
    }
    return 0;
}

static int s_cmd_calibrate(int argc, char **argv)
{
    static sim_cal_opts_t o;
    sim_cal_defaults(&o);
    static sim_setup_t su; /* only for sim_setup_set's checks on bed keys */
    memset(&su, 0, sizeof su);
    plant_params_defaults(&su.plant);
    ctl_params_defaults(&su.ctl);
    model_opts_t model;
    model_opts_init(&model);
    char err[1024];
    for (int i = 2; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--dry-run") == 0) {
            o.dry_run = 1;
            continue;
        }
        const char *v = (i + 1 < argc) ? argv[i + 1] : NULL;
        if (v == NULL) {
            fprintf(stderr, "error: %s needs a value\n", a);
            return EXIT_BAD_INPUT;
        }
        ++i;
        const int model_rc = model_opts_parse(&model, a, v);
        if (model_rc != 0) {
            if (model_rc < 0) {
                return EXIT_BAD_INPUT;
            }
            continue;
        }
        long n = 0;
        if (strcmp(a, "--flash") == 0) {
            o.flash = v;
        } else if (strcmp(a, "--seed") == 0) {
            if (s_parse_long(v, 0, 2147483647L, &n) != 0) {
                fprintf(stderr, "error: --seed '%s': expected a whole number in [0, 2147483647]\n", v);
                return EXIT_BAD_INPUT;
            }
            o.seed = (uint64_t)n;
        } else if (strcmp(a, "--mass") == 0) {
            if (s_parse_double(v, 0.01, 0.9, &o.mass_kg) != 0) {
                fprintf(stderr, "error: --mass '%s': expected kilograms in [0.01, 0.9] "
                        "(its weight must stay inside the +-9 N cell)\n", v);
                return EXIT_BAD_INPUT;
            }
        } else if (strcmp(a, "--r-known") == 0) {
            if (s_parse_double(v, 1.0, 10000.0, &o.r_known_ohm) != 0) {
                fprintf(stderr, "error: --r-known '%s': expected ohms in [1, 10000]\n", v);
                return EXIT_BAD_INPUT;
            }
        } else if (strcmp(a, "--amp-dac") == 0 || strcmp(a, "--r0-dac") == 0) {
            if (s_parse_long(v, 1, 4095, &n) != 0) {
                fprintf(stderr, "error: %s '%s': expected a DAC code in [1, 4095]\n", a, v);
                return EXIT_BAD_INPUT;
            }
            if (a[2] == 'a') {
                o.amp_dac = (uint16_t)n;
            } else {
                o.r0_dac = (uint16_t)n;
            }
        } else if (strcmp(a, "--samples") == 0) {
            if (s_parse_long(v, (long)CAL_MIN_SAMPLES, 1000000L, &o.samples) != 0) {
                fprintf(stderr, "error: --samples '%s': expected a whole number in [%u, 1000000]\n",
                        v, CAL_MIN_SAMPLES);
                return EXIT_BAD_INPUT;
            }
        } else if (strcmp(a, "--tare-std") == 0) {
            if (s_parse_double(v, 0.0, 1000.0, &o.tare_std_codes) != 0) {
                fprintf(stderr, "error: --tare-std '%s': expected ADC codes in [0, 1000]\n", v);
                return EXIT_BAD_INPUT;
            }
        } else {
            fprintf(stderr, "error: unknown option '%s'\n", a);
            return EXIT_BAD_INPUT;
        }
    }
    if (o.flash == NULL) {
        fprintf(stderr, "error: calibrate needs --flash FILE (the board's configuration flash)\n");
        return EXIT_BAD_INPUT;
    }
    o.plant_kind = model.plant_kind;
    if (model_opts_apply(&model, &su, 1) != 0) {
        return EXIT_BAD_INPUT;
    }
    int bad = -1;
    if (plant_params_validate(&su.plant, &bad) != PRM_OK) {
        fprintf(stderr, "error: %s: inconsistent with other parameters (%s)\n",
                plant_param_defs[bad].key, plant_param_defs[bad].help);
        return EXIT_BAD_INPUT;
    }
    o.plant = su.plant;
    const int rc = sim_calibrate(&o, stdout, err, sizeof err);
    if (rc != 0) {
        fprintf(stderr, "error: %s\n", err);
    }
    if (rc < 0) {
        /* a flash image that cannot be used is bad input, a failed write is not */
        return strncmp(err, "--flash", 7) == 0 ? EXIT_BAD_INPUT : 1;
    }
    return rc;
}

static int s_cmd_config(int argc, char **argv)
{
    const char *what = argc > 2 ? argv[2] : "";
    const int show = strcmp(what, "show") == 0, export = strcmp(what, "export") == 0;
    if ((!show && !export) || argc != 5 || strcmp(argv[3], "--flash") != 0) {
        fprintf(stderr, "error: usage: sma_sim config show|export --flash FILE\n");
        return EXIT_BAD_INPUT;
    }
    /* run --flash boots a missing image as an erased board; here the image
     * is what is asked about, and a mistyped name must not read as a
     * board that lost its calibration. */
    if (access(argv[4], F_OK) != 0 && errno == ENOENT) {
        fprintf(stderr, "error: config %s: --flash %s: no such file (sma_sim calibrate --flash "
                "FILE writes one)\n", what, argv[4]);
        return EXIT_BAD_INPUT;
    }
    ctl_params_t p;
    char err[1024];
    if (board_store_open(&s_store, argv[4], &p, err, sizeof err) != 0) {
        fprintf(stderr, "error: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    board_store_info_t info;
    board_store_info(&s_store, &info);
    if (show) {
        char line[1024];
        board_store_describe(&s_store, line, sizeof line);
        printf("%s\n", line);
        for (int k = 0; k < 2; ++k) {
            printf("slot %d: %s\n", k,
                   k == info.live_slot ? "live"
                   : s_store.info.reason[k][0] != '\0' ? s_store.info.reason[k]
                                                        : "valid, older");
        }
        if (info.live_slot >= 0 && (info.n_defaulted != 0U || info.n_unknown != 0U)) {
            printf("migrated: %u keys took their defaults, %u stored keys unknown here\n",
                   (unsigned)info.n_defaulted, (unsigned)info.n_unknown);
        }
        printf("calibrated: %s\n", info.calibrated ? "yes" : "NO (arming refused)");
    } else {
        /* The same profile format as smactl param save / config export. */
        printf("# smadrive configuration (sma_sim config export --flash %s): %s\n", argv[4],
               info.live_slot >= 0 ? "stored record" : "no valid record, compiled defaults");
        for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
            printf("%s = %.9g\n", ctl_param_defs[i].key, (double)p.v[i]);
        }
    }
    (void)board_store_close(&s_store);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "error: no command (run, calibrate, config, sysid, replay, list, faults, "
                "params, bench; see 'sma_sim help')\n");
        return EXIT_BAD_INPUT;
    }
    const char *cmd = argv[1];
    const cmd_usage_t *usage = s_find_cmd(cmd);
    if (usage != NULL && s_wants_help(usage, argc, argv)) {
        /* Asked for, not an error: stdout and exit 0, before any parser
         * reads --help as an option that needs a value. */
        fputs("usage: ", stdout);
        fputs(usage->usage, stdout);
        fputs(usage->examples, stdout);
        return 0;
    }
    if (strcmp(cmd, "run") == 0) {
        return s_cmd_run(argc, argv);
    }
    if (strcmp(cmd, "bench") == 0) {
        return s_cmd_bench(argc, argv);
    }
    if (strcmp(cmd, "sysid") == 0) {
        return sysid_cmd_main(argc - 1, argv + 1);
    }
    if (strcmp(cmd, "replay") == 0) {
        return replay_cmd_main(argc - 1, argv + 1);
    }
    if (strcmp(cmd, "calibrate") == 0) {
        return s_cmd_calibrate(argc, argv);
    }
    if (strcmp(cmd, "config") == 0) {
        return s_cmd_config(argc, argv);
    }
    if (strcmp(cmd, "list") == 0) {
        return scn_list() == 0 ? 0 : 1;
    }
    if (strcmp(cmd, "faults") == 0) {
        printf("# --fault NAME@SECONDS[:ARG] (ARG: duration in s, 0 = to the end;\n"
               "# encoder_glitch: counts, overforce: newtons); operator requests too\n");
        for (int k = 0; k < (int)FLT_KIND_COUNT; ++k) {
            printf("%s\n", flt_name((flt_kind_t)k));
        }
        return 0;
    }
    if (strcmp(cmd, "params") == 0) {
        printf("# controller (firmware parameter table; also settable over CAN)\n");
        s_print_table(ctl_param_defs, CTL_P_COUNT);
        printf("# simulated test bed\n");
        s_print_table(plant_param_defs, PL_P_COUNT);
        return 0;
    }
    if (strcmp(cmd, "-h") == 0 || strcmp(cmd, "--help") == 0 || strcmp(cmd, "help") == 0) {
        s_usage(stdout);
        return 0;
    }
    if (strcmp(cmd, "--version") == 0) {
        printf("sma_sim %s (configuration layout %u, replay stream %u)\n", SMA_VERSION,
               (unsigned)CFG_LAYOUT_VERSION, (unsigned)SVC_RAWTX_VERSION);
        return 0;
    }
    fprintf(stderr, "error: unknown command '%s' (run, calibrate, config, sysid, replay, list, "
            "faults, params, bench; see 'sma_sim help')\n", cmd);
    return EXIT_BAD_INPUT;
}
