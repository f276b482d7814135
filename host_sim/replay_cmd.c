/* sma_sim replay; see replay_cmd.h. */
#include "replay_cmd.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_dump.h"
#include "csv.h"
#include "replay_rx.h"

#define S_BAD_INPUT 2

typedef struct {
    FILE *f;
    long every, count;
    int error;
    const rrx_t *r; /* for the rate of the parameter set in force */
} out_t;

/* The columns sma_sim run's CSV has (csv.c), in its formats, so that the
 * two compare as text; plus the board's own tick, angle and supervisor
 * state, which that CSV does not carry (it logs the plant's angle). */
static const char s_header[] =
    "tick,t_s,mode,f_ref_n,theta_ref_deg,fm_l_n,fm_r_n,p_l_w,p_r_w,i_l_a,i_r_a,"
    "r_l_ohm,r_r_ohm,theta_meas_deg,fault,fraw_l_n,fraw_r_n,pmax_l_w,pmax_r_w,"
    "p_diff_w,p_as_w,p_ao_w,limits,dac_l,dac_r,sup_state,faults\n";

static void s_row(void *ctx, const tlm_snapshot_t *m, const ctl_out_t *o)
{
    out_t *w = ctx;
    if (w->f == NULL || (w->count++ % w->every) != 0) {
        return;
    }
    /* The tick's time on the board since boot. */
    const double rate = (double)w->r->run_cfg.rate_hz;
    const int n = fprintf(
        w->f,
        "%lu,%.4f,%u,%.7g,%.7g,%.7g,%.7g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.7g,%u,%.7g,%.7g,"
        "%.5g,%.5g,%.6g,%.6g,%.6g,%u,%u,%u,%u,%lu\n",
        (unsigned long)m->tick, (double)m->tick / rate, (unsigned)m->mode,
        csv_q22(m->f_ref_q22), csv_q22(m->theta_ref_q22), csv_q22(m->fm_q22[0]), csv_q22(m->fm_q22[1]),
        csv_q22(m->p_q22[0]), csv_q22(m->p_q22[1]), (double)m->i_q24[0] / 16777216.0,
        (double)m->i_q24[1] / 16777216.0, csv_r_ohm(m->r_q16[0]), csv_r_ohm(m->r_q16[1]),
        csv_q22(m->theta_q22), (unsigned)m->fault, csv_q22(m->fraw_q22[0]), csv_q22(m->fraw_q22[1]),
        csv_q22(m->pmax_q22[0]), csv_q22(m->pmax_q22[1]), csv_q22(m->p_diff_q22), csv_q22(m->p_as_q22),
        csv_q22(m->p_ao_q22), (unsigned)m->limits, (unsigned)o->dac_code[0],
        (unsigned)o->dac_code[1], (unsigned)m->sup_state, (unsigned long)m->faults);
    if (n < 0) {
        w->error = 1;
    }
}

/* Bad input is one line on stderr: the error, then the usage. */
#define S_USAGE "usage: sma_sim replay --candump FILE|- [--node N] [--csv FILE] [--every N] [--quiet]"

int replay_cmd_main(int argc, char **argv)
{
    const char *in_path = NULL;
    const char *csv_path = NULL;
    long node = 1;
    long every = 1;
    int quiet = 0;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--quiet") == 0) {
            quiet = 1;
            continue;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "error: replay: '%s' %s (" S_USAGE ")\n", a,
                    a[0] == '-' ? "needs a value" : "is not an option");
            return S_BAD_INPUT;
        }
        const char *v = argv[++i];
        char *end = NULL;
        errno = 0;
        if (strcmp(a, "--candump") == 0) {
            in_path = v;
        } else if (strcmp(a, "--csv") == 0) {
            csv_path = v;
        } else if (strcmp(a, "--node") == 0) {
            node = strtol(v, &end, 10);
            if (end == v || *end != '\0' || errno != 0 || node < 0 || node > (long)SMA_NODE_MAX) {
                fprintf(stderr, "error: replay: --node '%s': expected a whole number in [0, %u]\n",
                        v, (unsigned)SMA_NODE_MAX);
                return S_BAD_INPUT;
            }
        } else if (strcmp(a, "--every") == 0) {
            every = strtol(v, &end, 10);
            if (end == v || *end != '\0' || errno != 0 || every < 1) {
                fprintf(stderr, "error: replay: --every '%s': expected a whole number >= 1\n", v);
                return S_BAD_INPUT;
            }
        } else {
            fprintf(stderr, "error: replay: unknown option '%s' (" S_USAGE ")\n", a);
            return S_BAD_INPUT;
        }
    }
    if (in_path == NULL) {
        fprintf(stderr, "error: replay: --candump FILE is required (" S_USAGE ")\n");
        return S_BAD_INPUT;
    }
    FILE *in = strcmp(in_path, "-") == 0 ? stdin : fopen(in_path, "r");
    if (in == NULL) {
        fprintf(stderr, "error: replay: cannot read %s: %s\n", in_path, strerror(errno));
        return S_BAD_INPUT;
    }
    out_t out = {NULL, every, 0, 0, NULL};
    if (csv_path != NULL) {
        out.f = fopen(csv_path, "w");
        if (out.f == NULL || fputs(s_header, out.f) < 0) {
            fprintf(stderr, "error: replay: cannot write %s: %s\n", csv_path, strerror(errno));
            if (out.f != NULL) {
                fclose(out.f);
            }
            if (in != stdin) {
                fclose(in);
            }
            return S_BAD_INPUT;
        }
    }
    rrx_t *r = malloc(sizeof *r);
    if (r == NULL) {
        fprintf(stderr, "error: replay: out of memory\n");
        if (out.f != NULL) {
            fclose(out.f);
        }
        if (in != stdin) {
            fclose(in);
        }
        return 1;
    }
    rrx_init(r, (uint8_t)node, s_row, &out);
    out.r = r;
    char line[512];
    long lineno = 0;
    int rc = 0;
    while (fgets(line, sizeof line, in) != NULL) {
        ++lineno;
        double t = 0.0;
        svc_frame_t f;
        const int p = can_dump_parse(line, &t, &f);
        if (p < 0) {
            fprintf(stderr, "error: replay: %s:%ld: not a candump log line: %.60s\n", in_path,
                    lineno, line);
            rc = S_BAD_INPUT;
            break;
        }
        if (p == 1 && rrx_frame(r, &f) != 0) {
            fprintf(stderr, "error: replay: %s:%ld: %s\n", in_path, lineno, r->err);
            rc = 1;
            break;
        }
    }
    if (rc == 0) {
        rrx_finish(r);
    }
    if (in != stdin) {
        fclose(in);
    }
    if (out.f != NULL && (fclose(out.f) != 0 || out.error)) {
        fprintf(stderr, "error: replay: writing %s failed\n", csv_path);
        rc = rc != 0 ? rc : 1;
    }
    const rrx_stats_t *s = &r->stats;
    const int no_ticks = rc == 0 && s->ticks == 0U;
    const int differed = rc == 0 && s->keys_mismatch != 0U;
    if (no_ticks || differed) {
        rc = 1;
    }
    if (!quiet || rc != 0) {
        fprintf(stderr,
                "replay: node %ld: %llu frames, %llu ticks replayed, %llu not (before the first "
                "keyframe or after a loss), %llu tlm_raw frames lost; keyframes %llu received, "
                "%llu started from, %llu checked, %llu differed, %llu refused; %llu parameter sets "
                "(%llu values refused); %llu bad frames\n",
                node, (unsigned long long)s->frames, (unsigned long long)s->ticks,
                (unsigned long long)s->unreplayed, (unsigned long long)s->seq_gaps,
                (unsigned long long)s->keys, (unsigned long long)s->keys_loaded,
                (unsigned long long)s->keys_checked, (unsigned long long)s->keys_mismatch,
                (unsigned long long)s->keys_refused, (unsigned long long)s->cfgs,
                (unsigned long long)s->sets_refused,
                (unsigned long long)s->bad);
    }
    if (no_ticks) {
        fprintf(stderr, "error: replay: no tick replayed (no replay stream of node %ld, or no "
                "keyframe: stream_rate TLM_RAW 1 on the board)\n", node);
    }
    if (differed) {
        fprintf(stderr, "error: replay: %llu keyframes differ from the replayed state: a frame "
                "the board lost without a sequence gap, or a core that is not the board's\n",
                (unsigned long long)s->keys_mismatch);
    }
    if (rc != 0 && csv_path != NULL) {
        remove(csv_path); /* nothing half-written is left as if it were whole */
    }
    free(r);
    return rc;
}
