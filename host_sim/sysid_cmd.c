/* sma_sim sysid --scenario NAME [--plant thesis|thermal] [--set key=value]...
 *                [--seed N] --csv FILE [--every N] [--quiet]
 *
 * The scenario must be an open-loop power sweep as tools/sysid/make_sweep.py
 * writes them (fig4.12; make_sweep.py power --plant thermal --measure-on
 * SMA_SIM for the thermal plant): mode openloop, `ref` sine
 * segments with one mean a, each lasting whole cycles and starting at phase
 * 0. Each segment becomes one point of the board's sweep (ctl_sweep.h):
 * frequency f, amplitude b, cycles = duration x f; the split into settle and
 * record cycles is the analysis's business (tools/sysid/sma_sysid.py
 * settle_time), so every cycle is played as recorded. The frames go through
 * the generated pack/unpack and svc_sweep_rx at t = 0; from then on the
 * sweep, not the scenario, is the reference (the board plays it a tick
 * later than the scenario would: 0.2 ms at 5 kHz). The CSV is sma_sim
 * run's, for tools/sysid/sma_sysid.py.
 */
#include "sysid_cmd.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "csv.h"
#include "ctl_sweep.h"
#include "model_opts.h"
#include "sim.h"
#include "sma_proto.h"
#include "svc_sweep_rx.h"

#define EXIT_BAD_INPUT 2

typedef struct {
    ctl_sweep_t sweep;
    csv_writer_t *csv;
    int32_t off_q22;
    const sma_sweep_msg_t *msg;
    int nmsg;
    uint32_t rate_hz;
    int started;
    int err;              /* a frame was refused: ACK error */
    uint16_t detail;
    int bad_point;
} ctx_t;

/* The frames through pack, unpack and the board's handler into sw.
 * Returns 0, or the protocol error with *bad the point refused. */
static int s_feed(ctl_sweep_t *sw, const sma_sweep_msg_t *msg, int nmsg, uint32_t rate_hz,
                  int32_t off_q22, int *bad, uint16_t *detail)
{
    for (int i = 0; i < nmsg; ++i) {
        uint8_t buf[SMA_LEN_SWEEP];
        sma_sweep_msg_t m;
        uint8_t pub = 0U;
        (void)sma_pack_sweep(&msg[i], buf);
        sma_proto_err_t e = sma_unpack_sweep(&m, buf, SMA_LEN_SWEEP, detail);
        if (e == SMA_PROTO_ERR_OK) {
            e = svc_sweep_rx(sw, &m, rate_hz, off_q22, &pub, detail);
        }
        if (e != SMA_PROTO_ERR_OK) {
            *bad = i;
            return (int)e;
        }
    }
    return 0;
}

/* The board's main loop receives the program at t = 0, then the tick
 * plays it: the value for the next tick goes where the board's command
 * path puts the reference (svc_cmd_t.cmd, ref_set: the scenario no
 * longer drives it). */
static void s_sink(void *vctx, const sim_tick_t *tk)
{
    ctx_t *c = vctx;
    if (c->started == 0) {
        c->started = 1;
        c->err = s_feed(&c->sweep, c->msg, c->nmsg, c->rate_hz, c->off_q22, &c->bad_point,
                        &c->detail);
    }
    if (c->csv != NULL) {
        csv_sink(c->csv, tk);
    }
    int32_t ref = 0;
    uint8_t pt = 0U;
    if (c->err == 0 && isr_ctl_sweep_step(&c->sweep, &ref, &pt) != (uint8_t)CTL_SWEEP_IDLE) {
        tk->svc->cmd.cmd.ref_q22 = ref;
        tk->svc->cmd.ref_set = 1U;
    }
}

int sysid_sweep_frames(const scenario_t *scn, double t_end_s,
                       sma_sweep_msg_t msg[CTL_SWEEP_POINTS], double *off_w, char *err,
                       size_t errlen)
{
    int n = 0;
    double off = 0.0;
    for (int i = 0; i < scn->ref.n; ++i) {
        const scn_seg_t *g = &scn->ref.seg[i];
        if (g->kind != SCN_SINE || g->b == 0.0) {
            continue;
        }
        const double t1 = (i + 1 < scn->ref.n) ? scn->ref.seg[i + 1].t0 : t_end_s;
        const double cyc = (t1 - g->t0) * g->c;
        if (n >= (int)CTL_SWEEP_POINTS - 1) {
            snprintf(err, errlen, "more than %u sine segments: the sweep holds %u points",
                     CTL_SWEEP_POINTS - 1U, CTL_SWEEP_POINTS - 1U);
            return -1;
        }
        if (n > 0 && g->a != off) {
            snprintf(err, errlen, "the sine segments have different means: the sweep has one, a");
            return -1;
        }
        if (g->d != 0.0 || fabs(cyc - round(cyc)) > 1e-6 * cyc || cyc < 1.0 || cyc > 65535.0) {
            snprintf(err, errlen, "the segment at %g s is not 1..65535 whole cycles from phase 0 "
                     "(%.6g cycles)", g->t0, cyc);
            return -1;
        }
        if (g->b < 0.0 || g->b * 4096.0 > 65535.0 || g->c * 100.0 > 65535.0) {
            snprintf(err, errlen, "the segment at %g s (b %g, f %g Hz) does not fit the sweep "
                     "frame", g->t0, g->b, g->c);
            return -1;
        }
        off = g->a;
        memset(&msg[n], 0, sizeof msg[n]);
        msg[n].point = (uint8_t)n;
        msg[n].freq = (uint16_t)lround(g->c * 100.0);
        msg[n].amplitude = (uint16_t)lround(g->b * 4096.0);
        msg[n].record = (uint16_t)lround(cyc);
        ++n;
    }
    if (n == 0) {
        snprintf(err, errlen, "no ref sine segment: no sweep to play");
        return -1;
    }
    memset(&msg[n], 0, sizeof msg[n]);
    msg[n].point = (uint8_t)n;   /* end: publish around a */
    *off_w = off;
    return n;
}

static int s_bad(const char *msg, const char *arg)
{
    fprintf(stderr, "error: sysid: %s%s\n", msg, arg != NULL ? arg : "");
    return EXIT_BAD_INPUT;
}

int sysid_cmd_main(int argc, char **argv)
{
    const char *scenario = NULL, *csv_path = NULL;
    model_opts_t model;
    model_opts_init(&model);
    int quiet = 0;
    long every = 1, seed = 1;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--quiet") == 0) {
            quiet = 1;
            continue;
        }
        if (i + 1 >= argc) {
            return s_bad("missing value after ", a);
        }
        const char *v = argv[++i];
        char *end = NULL;
        const int model_rc = model_opts_parse(&model, a, v);
        if (model_rc < 0) {
            return EXIT_BAD_INPUT;
        }
        if (model_rc > 0) {
            continue;
        }
        if (strcmp(a, "--scenario") == 0) {
            scenario = v;
        } else if (strcmp(a, "--csv") == 0) {
            csv_path = v;
        } else if (strcmp(a, "--every") == 0 || strcmp(a, "--seed") == 0) {
            errno = 0;
            const long n = strtol(v, &end, 10);
            if (end == v || *end != '\0' || errno != 0 || n < (a[2] == 'e' ? 1 : 0)) {
                fprintf(stderr, "error: sysid: %s '%s': expected an integer >= %d\n", a, v,
                        a[2] == 'e' ? 1 : 0);
                return EXIT_BAD_INPUT;
            }
            *(a[2] == 'e' ? &every : &seed) = n;
        } else {
            return s_bad("unknown option ", a);
        }
    }
    if (scenario == NULL || csv_path == NULL) {
        return s_bad("usage: sma_sim sysid --scenario NAME --csv FILE [--plant thesis|thermal] "
                     "[--set key=value]... [--seed N] [--every N] [--quiet]", NULL);
    }
    static sim_setup_t su;
    char err[512];
    if (sim_setup_init(&su, scenario, err, sizeof err) != 0) {
        fprintf(stderr, "error: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    su.plant_kind = model.plant_kind;
    if (model_opts_apply(&model, &su, 0) != 0) {
        return EXIT_BAD_INPUT;
    }
    su.seed = (uint64_t)seed;
    if (sim_setup_validate(&su, err, sizeof err) != 0) {
        fprintf(stderr, "error: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    if (su.scn.mode != 4U) {   /* CTL_MODE_OPENLOOP: a power sweep */
        fprintf(stderr, "error: sysid: %s is not an open-loop scenario (the board's sweep drives "
                "the heating power, mode openloop)\n", su.scn.path);
        return EXIT_BAD_INPUT;
    }
    /* The scenario's sine segments -> sweep frames (bus units). */
    static sma_sweep_msg_t msg[CTL_SWEEP_POINTS];
    double off = 0.0;
    const double rate = (double)su.ctl.v[CTL_P_RATE];
    const int n = sysid_sweep_frames(&su.scn, su.duration, msg, &off, err, sizeof err);
    if (n < 0) {
        fprintf(stderr, "error: sysid: %s: %s\n", su.scn.path, err);
        return EXIT_BAD_INPUT;
    }
    static ctx_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctl_sweep_init(&ctx.sweep);
    ctx.off_q22 = (int32_t)lround(off * 4194304.0);
    ctx.msg = msg;
    ctx.nmsg = n + 1;
    ctx.rate_hz = (uint32_t)lround(rate);
    /* Refused frames are bad input: found before anything is written. */
    static ctl_sweep_t check;
    ctl_sweep_init(&check);
    int bad = 0;
    uint16_t detail = 0U;
    const int e = s_feed(&check, msg, n + 1, ctx.rate_hz, ctx.off_q22, &bad, &detail);
    if (e != 0) {
        const char *why = (e == (int)SMA_PROTO_ERR_RANGE && detail == SVC_SWEEP_SIG_FREQ)
                              ? "above a quarter of the control rate"
                          : (e == (int)SMA_PROTO_ERR_RANGE) ? "longer than 2^32 ticks"
                                                            : "out of sequence";
        fprintf(stderr, "error: sysid: the board refuses sweep point %d (%g Hz at %g Hz control "
                "rate): %s\n", bad, msg[bad].freq / 100.0, rate, why);
        return EXIT_BAD_INPUT;
    }
    csv_writer_t csv;
    if (csv_open(&csv, csv_path, every) != 0) {
        fprintf(stderr, "error: sysid: --csv %s: cannot write: %s\n", csv_path, strerror(errno));
        if (csv.f != NULL) {
            fclose(csv.f);
        }
        return EXIT_BAD_INPUT;
    }
    ctx.csv = &csv;
    if (!quiet) {
        printf("sysid: %s on the %s plant: %d points %g-%g Hz around %g W, %g s\n", su.scn.name,
               model.plant_name, n, msg[0].freq / 100.0, msg[n - 1].freq / 100.0, off, su.duration);
    }
    const long logged = sim_run(&su, s_sink, &ctx, err, sizeof err);
    int rc = 0;
    if (logged < 0) {
        fprintf(stderr, "error: %s\n", err);
        rc = 1;
    }
    if (csv_close(&csv) != 0) {
        fprintf(stderr, "error: writing %s failed\n", csv_path);
        rc = 1;
    }
    if (ctx.err != 0) {   /* cannot happen: the same frames passed above */
        fprintf(stderr, "error: sysid: the board refused sweep point %d (protocol error %d, "
                "detail %u)\n", ctx.bad_point, ctx.err, (unsigned)ctx.detail);
        rc = 1;
    }
    if (rc == 0 && !quiet) {
        printf("sysid: wrote %s; analyse: tools/sysid/sma_sysid.py %s --scn %s\n", csv_path, csv_path,
               su.scn.path);
    }
    return rc;
}
