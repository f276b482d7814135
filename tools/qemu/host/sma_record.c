/* sma_record SCENARIO OUT.bin [--duration S] [--set key=value]... [--sweep]
 * Runs a host_sim scenario and records every isr_ctl_tick call -- the
 * board's tick, control law under the supervisor (see rec_format.h). The
 * configuration must stay the same for the whole run.
 *
 * --sweep: the scenario's `ref` sine segments become the board's own sweep
 * (ctl_sweep.h), one point each, as `sma_sim sysid` builds them (an
 * open-loop scenario, one mean, whole cycles from phase 0, no settle
 * cycles), handed to the board's `sweep` handler at t = 0 and played by
 * the tick from the next one (isr_svc_cmd_ref_q22), so the recording
 * carries the sweep's ticks, point changes included. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl_tick.h"
#include "rec_format.h"
#include "rec_sweep.h"
#include "sim.h"
#include "sysid_cmd.h"

void __real_isr_ctl_tick(ctl_core_t *b, const ctl_cfg_t *cfg, const ctl_cmd_t *cmd,
                         const ctl_raw_t *raw, ctl_out_t *out, tlm_snapshot_t *tlm);
void __wrap_isr_ctl_tick(ctl_core_t *b, const ctl_cfg_t *cfg, const ctl_cmd_t *cmd,
                         const ctl_raw_t *raw, ctl_out_t *out, tlm_snapshot_t *tlm);

static FILE *s_f;
static ctl_cfg_t s_cfg;
static uint32_t s_n;
static int s_cfg_changed;
static rec_header_t s_h;   /* the sweep fields filled before the run */
static int s_sweep_err;

void __wrap_isr_ctl_tick(ctl_core_t *b, const ctl_cfg_t *cfg, const ctl_cmd_t *cmd,
                         const ctl_raw_t *raw, ctl_out_t *out, tlm_snapshot_t *tlm)
{
    if (s_n == 0U) {
        s_cfg = *cfg;
        if (fwrite(&s_cfg, sizeof s_cfg, 1, s_f) != 1U) {
            s_cfg_changed = 1;
        }
    } else if (memcmp(&s_cfg, cfg, sizeof s_cfg) != 0) {
        s_cfg_changed = 1;
    }
    /* Inputs are written as passed (ctl_step reads fields only, so their
     * padding does not matter); outputs are zeroed first so that their
     * padding is zero on both sides of the comparison. */
    memset(out, 0, sizeof *out);
    memset(tlm, 0, sizeof *tlm);
    __real_isr_ctl_tick(b, cfg, cmd, raw, out, tlm);
    if (fwrite(cmd, sizeof *cmd, 1, s_f) != 1U || fwrite(raw, sizeof *raw, 1, s_f) != 1U ||
        fwrite(out, sizeof *out, 1, s_f) != 1U || fwrite(tlm, sizeof *tlm, 1, s_f) != 1U) {
        s_cfg_changed = 1;
    }
    s_n++;
}

/* The scenario's sine segments as sweep frames into s_h, as sma_sim sysid
 * builds them (sysid_sweep_frames; the last point lasts until the
 * scenario's own end, whatever --duration records). Returns 0, or -1 with
 * err set. */
static int s_sweep_frames(const sim_setup_t *su, char *err, size_t errlen)
{
    static sma_sweep_msg_t msg[CTL_SWEEP_POINTS];
    double off = 0.0;
    char why[256];
    const int n = sysid_sweep_frames(&su->scn, su->scn.duration, msg, &off, why, sizeof why);
    if (n < 0 || su->scn.mode != (uint8_t)CTL_MODE_OPENLOOP) {
        snprintf(err, errlen, "--sweep: %s", (n < 0) ? why : "not an open-loop scenario");
        return -1;
    }
    for (int i = 0; i < n; ++i) {
        s_h.sweep_freq[i] = msg[i].freq;
        s_h.sweep_amp[i] = msg[i].amplitude;
        s_h.sweep_record[i] = msg[i].record;
        s_h.sweep_settle[i] = msg[i].settle;
    }
    s_h.sweep_n = (uint32_t)n;
    s_h.sweep_off_q22 = (int32_t)lround(off * 4194304.0);
    s_h.sweep_rate_hz = (uint32_t)lround((double)su->ctl.v[CTL_P_RATE]);
    return 0;
}

/* The board's main loop at t = 0 (the first logged tick is over): the
 * frames through the board's handler into its own sweep, which the tick
 * plays from the next one; the scenario no longer drives the setpoint
 * (as the handler's caller sets ref_set, svc_cmd.c). */
static void s_sink(void *ctx, const sim_tick_t *tk)
{
    (void)ctx;
    if (s_h.sweep_n != 0U && s_h.sweep_tick == 0U) {
        s_h.sweep_tick = s_n;
        if (rec_sweep_load(&s_h, &tk->svc->cmd.sweep) != 0) {
            s_sweep_err = 1;
        }
        tk->svc->cmd.ref_set = 1U;
    }
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: sma_record SCENARIO OUT.bin [--duration S] [--set k=v]... "
                "[--sweep]\n");
        return 2;
    }
    static sim_setup_t su;
    char err[512];
    if (sim_setup_init(&su, argv[1], err, sizeof err) != 0) {
        fprintf(stderr, "sma_record: %s\n", err);
        return 2;
    }
    int sweep = 0;
    for (int i = 3; i < argc; i += 2) {
        if (strcmp(argv[i], "--sweep") == 0) {
            sweep = 1;
            --i; /* no value */
        } else if (i + 1 >= argc) {
            fprintf(stderr, "sma_record: missing value after %s\n", argv[i]);
            return 2;
        } else if (strcmp(argv[i], "--duration") == 0) {
            su.duration = strtod(argv[i + 1], NULL);
        } else if (strcmp(argv[i], "--set") == 0) {
            char kv[128];
            snprintf(kv, sizeof kv, "%s", argv[i + 1]);
            char *eq = strchr(kv, '=');
            if (eq == NULL) {
                return 2;
            }
            *eq = '\0';
            if (sim_setup_set(&su, kv, eq + 1, err, sizeof err) != 0) {
                fprintf(stderr, "sma_record: %s\n", err);
                return 2;
            }
        } else {
            fprintf(stderr, "sma_record: unknown option %s\n", argv[i]);
            return 2;
        }
    }
    if (sweep != 0 && s_sweep_frames(&su, err, sizeof err) != 0) {
        fprintf(stderr, "sma_record: %s\n", err);
        return 2;
    }
    s_f = fopen(argv[2], "wb");
    if (s_f == NULL) {
        perror(argv[2]);
        return 2;
    }
    rec_header_t h;
    memset(&h, 0, sizeof h);
    if (fwrite(&h, sizeof h, 1, s_f) != 1U) {
        return 2;
    }
    if (sim_run(&su, sweep != 0 ? s_sink : NULL, NULL, err, sizeof err) < 0) {
        fprintf(stderr, "sma_record: %s\n", err);
        return 1;
    }
    if (s_sweep_err != 0 || (sweep != 0 && s_h.sweep_tick == 0U)) {
        fprintf(stderr, "sma_record: --sweep: the board's handler refused the schedule\n");
        return 1;
    }
    h = s_h; /* the sweep's fields */
    if (s_cfg_changed != 0) {
        fprintf(stderr, "sma_record: configuration changed during the run (or write error)\n");
        return 1;
    }
    h.magic = REC_MAGIC;
    h.version = REC_VERSION;
    h.sz_cfg = sizeof(ctl_cfg_t);
    h.sz_cmd = sizeof(ctl_cmd_t);
    h.sz_raw = sizeof(ctl_raw_t);
    h.sz_out = sizeof(ctl_out_t);
    h.sz_tlm = sizeof(tlm_snapshot_t);
    h.n_ticks = s_n;
    sim_bwave_t bw;
    if (sim_board_wave(&su.scn, (double)su.ctl.v[CTL_P_RATE], &bw) != 0) {
        fprintf(stderr, "sma_record: board_wave out of range\n");
        return 1;
    }
    h.wave_shape = bw.shape;
    h.wave_amp_q22 = bw.amp_q22;
    h.wave_off_q22 = bw.off_q22;
    h.wave_ticks = bw.len_ticks;
    if (fseek(s_f, 0L, SEEK_SET) != 0 || fwrite(&h, sizeof h, 1, s_f) != 1U || fclose(s_f) != 0) {
        fprintf(stderr, "sma_record: write failed\n");
        return 1;
    }
    printf("sma_record: %s: %u ticks\n", argv[1], (unsigned)s_n);
    return 0;
}
