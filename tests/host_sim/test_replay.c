/* The replay stream end to end, without a bus: host_sim's CAN sink with
 * stream TLM_RAW on (can_cli, firmware/service/svc_rawtx.c) writes a candump
 * log; the log is read back line by line (can_dump_parse) into the laptop's
 * replay (replay_rx.c), whose snapshots are compared byte for byte with
 * the ones the run itself produced. The claim is exactness (the same core
 * on the same inputs), so the bound is zero differing bytes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "can_cli.h"
#include "can_dump.h"
#include "fault.h"
#include "replay_rx.h"
#include "sim.h"
#include "sup_supervisor.h"

#define S_MAX_TICKS 60000

typedef struct {
    tlm_snapshot_t tlm;
    ctl_out_t out;
} snap_t;

typedef struct {
    can_cli_t *can;
    snap_t *snap;     /* what the run produced, by tlm.tick - tick0 */
    uint32_t tick0;
    long n;
} run_t;

static void s_both(void *ctx, const sim_tick_t *tk)
{
    run_t *r = ctx;
    if (r->n == 0) {
        r->tick0 = tk->tlm->tick;
    }
    assert_true(r->n < S_MAX_TICKS);
    r->snap[r->n].tlm = *tk->tlm;
    r->snap[r->n].out = *tk->out;
    r->n++;
    can_cli_sink(r->can, tk);
}

typedef struct {
    const run_t *run;
    long checked, differ;
    uint32_t first, last;
} cmp_t;

static void s_check(void *ctx, const tlm_snapshot_t *tlm, const ctl_out_t *out)
{
    cmp_t *c = ctx;
    const long i = (long)tlm->tick - (long)c->run->tick0;
    assert_true(i >= 0 && i < c->run->n);
    const snap_t *s = &c->run->snap[i];
    if (c->checked == 0) {
        c->first = tlm->tick;
    }
    c->last = tlm->tick;
    c->checked++;
    if (memcmp(&s->tlm, tlm, sizeof *tlm) != 0 || s->out.dac_code[0] != out->dac_code[0] ||
        s->out.dac_code[1] != out->dac_code[1] || s->out.amp_enable != out->amp_enable) {
        c->differ++;
    }
}

/* Run the scenario with the replay stream into a candump log. */
static void s_run(const char *scn, double dur, const char *fault, const char *log, run_t *r)
{
    static sim_setup_t su;
    char err[256];
    assert_int_equal(sim_setup_init(&su, scn, err, sizeof err), 0);
    su.duration = dur;
    if (fault != NULL) { /* several, separated by spaces */
        char list[256];
        snprintf(list, sizeof list, "%s", fault);
        char *save = NULL;
        for (char *f = strtok_r(list, " ", &save); f != NULL; f = strtok_r(NULL, " ", &save)) {
            assert_int_equal(flt_parse(&su.faults, f, err, sizeof err), 0);
        }
    }
    if (strcmp(scn, "fig6.22") == 0) {
        /* A parameter change mid-run: the replay must follow it (CONFIG blob). */
        scn_change_t *ch = &su.scn.change[su.scn.nchange++];
        ch->t = 1.5;
        strcpy(ch->key, "antioverload.fmax");
        ch->value = 3.0f;
    }
    static can_cli_t can;
    memset(&can, 0, sizeof can);
    assert_int_equal(can_cli_opt(&can, "--candump", log), 1);
    assert_int_equal(can_cli_opt(&can, "--stream", "tlm_fd=0,tlm_raw=1"), 1);
    assert_int_equal(can_cli_open(&can, &su), 0);
    r->can = &can;
    r->n = 0;
    assert_true(sim_run(&su, s_both, r, err, sizeof err) > 0);
    assert_int_equal(can_cli_close(&can), 0);
}

static long s_cmd_frames; /* replay_cmd frames in the last log replayed */

/* tlm_raw frames held back by this many frames (0: the log's order): the
 * firmware's main loop lags the ISR, so there a keyframe, taken between
 * two ticks, goes out before the records of the ticks just before it. */
static int s_delay_raw;

/* Replay the log, dropping tlm_raw frame number drop_raw (-1: none). */
static rrx_stats_t s_replay(const char *log, long drop_raw, cmp_t *cmp)
{
    static svc_frame_t held[64];
    int nheld = 0;
    FILE *f = fopen(log, "r");
    assert_non_null(f);
    rrx_t *r = malloc(sizeof *r);
    assert_non_null(r);
    rrx_init(r, 1U, s_check, cmp);
    char line[512];
    long raw_seen = 0;
    s_cmd_frames = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        double t;
        svc_frame_t fr;
        assert_int_equal(can_dump_parse(line, &t, &fr), 1);
        s_cmd_frames += ((fr.id >> SMA_NODE_BITS) & 0x3fU) == SMA_FUNC_REPLAY_CMD;
        if (((fr.id >> SMA_NODE_BITS) & 0x3fU) == SMA_FUNC_TLM_RAW && raw_seen++ == drop_raw) {
            continue;
        }
        if (((fr.id >> SMA_NODE_BITS) & 0x3fU) == SMA_FUNC_TLM_RAW && s_delay_raw > 0) {
            held[nheld++] = fr;
            if (nheld <= s_delay_raw) {
                continue;
            }
            fr = held[0];
            memmove(&held[0], &held[1], (size_t)(nheld - 1) * sizeof held[0]);
            nheld--;
        }
        assert_int_equal(rrx_frame(r, &fr), 0);
    }
    for (int i = 0; i < nheld; ++i) {
        assert_int_equal(rrx_frame(r, &held[i]), 0);
    }
    fclose(f);
    rrx_finish(r);
    const rrx_stats_t st = r->stats;
    free(r);
    return st;
}

static void s_print(const char *what, const rrx_stats_t *s, const cmp_t *c)
{
    printf("%s: %llu ticks replayed (%u..%u), %llu not, %llu frames lost, keyframes %llu/%llu "
           "checked, %llu differed, %llu parameter sets; %ld snapshots compared, %ld differ\n",
           what, (unsigned long long)s->ticks, c->first, c->last,
           (unsigned long long)s->unreplayed, (unsigned long long)s->seq_gaps,
           (unsigned long long)s->keys_checked, (unsigned long long)s->keys,
           (unsigned long long)s->keys_mismatch, (unsigned long long)s->cfgs, c->checked,
           c->differ);
}

/* A fresh temporary file for a candump log (path: a mkstemp template). */
static void s_tmp(char *path)
{
    const int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
}

static snap_t *s_snaps(void)
{
    snap_t *s = calloc(S_MAX_TICKS, sizeof *s);
    assert_non_null(s);
    return s;
}

/* 4 s of fig6.22 (with its parameter change) into a log, replayed with
 * drop_raw dropped and tlm_raw held back by delay frames; the log is
 * removed, run->snap stays for the caller to free. */
static rrx_stats_t s_fig622(run_t *run, cmp_t *cmp, long drop_raw, int delay,
                            const char *what)
{
    char log[] = "/tmp/sma_replay_XXXXXX";
    s_tmp(log);
    *run = (run_t){NULL, s_snaps(), 0, 0};
    s_run("fig6.22", 4.0, NULL, log, run);
    *cmp = (cmp_t){run, 0, 0, 0, 0};
    s_delay_raw = delay;
    const rrx_stats_t s = s_replay(log, drop_raw, cmp);
    s_delay_raw = 0;
    s_print(what, &s, cmp);
    remove(log);
    return s;
}

static void test_lossless_exact(void **state)
{
    (void)state;
    run_t run;
    cmp_t cmp;
    const rrx_stats_t s = s_fig622(&run, &cmp, -1, 0, "fig6.22 (change at 1.5 s)");
    /* Every tick from the first keyframe on: it is taken once the first
     * parameter set (5 parts, one every 2 ticks) is out. */
    assert_int_equal(cmp.differ, 0);
    assert_int_equal(s.keys_mismatch, 0);
    assert_int_equal(s.seq_gaps, 0);
    assert_true(s.unreplayed <= 2U * 5U + SMA_TLM_RAW_NSAMPLES);
    assert_int_equal((long)s.ticks + (long)s.unreplayed, run.n - (run.n % 3));
    /* 4 s: keyframes at the start and then every second, all but the
     * first checked against the replay; two parameter sets (start, change). */
    assert_true(s.keys >= 4U);
    assert_int_equal(s.keys_checked, s.keys - 1U);
    assert_int_equal(s.cfgs, 2U);
    /* The virtual operator's keepalive every tick rides in the samples'
     * keepalive bit: one replay_cmd, for the first command (the operator
     * armed during the settle time), not 5000 a second. The bound 3 is
     * that one with room for the parameter change's neighbourhood, four
     * orders below the 20 000 a per-keepalive frame would make in 4 s. */
    printf("replay_cmd frames: %ld\n", s_cmd_frames);
    assert_true(s_cmd_frames <= 3);
    free(run.snap);
}

/* Keyframes ahead of their ticks' samples (tlm_raw held back by 20
 * frames, 60 ticks): the replay meets each keyframe before it runs its
 * tick, compares it there, and is still exact. */
static void test_keyframe_ahead_of_samples(void **state)
{
    (void)state;
    run_t run;
    cmp_t cmp;
    const rrx_stats_t s = s_fig622(&run, &cmp, -1, 20, "fig6.22, tlm_raw 20 frames late");
    assert_int_equal(cmp.differ, 0);
    assert_int_equal(s.keys_mismatch, 0);
    assert_int_equal(s.keys_checked, s.keys - 1U);
    assert_true(s.ticks >= (uint64_t)(run.n - 2 * 4 - 3 - 3));
    free(run.snap);
}

static void test_lost_frame_resyncs(void **state)
{
    (void)state;
    run_t run;
    cmp_t cmp;
    /* frame 2000: tick ~6000 after the start, 0.2 s past the 1 s keyframe */
    const rrx_stats_t s = s_fig622(&run, &cmp, 2000, 0, "fig6.22, tlm_raw frame 2000 dropped");
    assert_int_equal(s.seq_gaps, 1);
    assert_int_equal(cmp.differ, 0);
    assert_int_equal(s.keys_mismatch, 0);
    /* Lost: the dropped 3 ticks and the rest of the second up to the next
     * keyframe (5000 ticks apart), at most. */
    assert_true(s.unreplayed > 3U && s.unreplayed <= 5000U + 2U * 4U + 3U);
    assert_true(s.keys_loaded == 2U);
    free(run.snap);
}

static void test_fault_and_generator(void **state)
{
    (void)state;
    static const struct {
        const char *scn;
        const char *fault;
    } cases[] = {
        {"fig6.22", "overforce@2.0:9.5"},                   /* a latched trip */
        /* commands mid-replay: disarm, an e-stop, clear, arm again, and
         * the keepalive lost for a while (the count stops moving) */
        {"fig6.22", "disarm@0.8 estop_request@1.0 clear@1.3 arm@1.5 keepalive_lost@2.0:0.3"},
        {SMA_SOURCE_DIR "/tools/qemu/wave.scn", NULL}, /* the board's generator plays */
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        char log[] = "/tmp/sma_replay_XXXXXX";
        s_tmp(log);
        run_t run = {NULL, s_snaps(), 0, 0};
        s_run(cases[k].scn, 3.0, cases[k].fault, log, &run);
        cmp_t cmp = {&run, 0, 0, 0, 0};
        const rrx_stats_t s = s_replay(log, -1, &cmp);
        s_print(cases[k].scn, &s, &cmp);
        assert_int_equal(cmp.differ, 0);
        assert_int_equal(s.keys_mismatch, 0);
        /* 3 s at 5 kHz = 15 000 ticks, less those before the first
         * keyframe (8: a 4-part set, 2 ticks a part) and after a keyframe
         * the e-stop/clear may cost (resumed within a second): > 14 000. */
        assert_true(s.ticks > 14000U);
        if (k == 0U) {
            assert_int_not_equal(run.snap[run.n - 1].tlm.fault, 0);
        }
        if (k == 1U) {
            /* the requests reached the replay as replay_cmd frames: the
             * board went DISARMED, ESTOP, DISARMED, RUNNING; at least one
             * frame per request (4) and the first command: >= 5 */
            printf("replay_cmd frames: %ld\n", s_cmd_frames);
            assert_true(s_cmd_frames >= 5);
            int seen[6] = {0};
            for (long i = 0; i < run.n; ++i) {
                seen[run.snap[i].tlm.sup_state % 6U] = 1;
            }
            assert_true(seen[SUP_DISARMED] && seen[SUP_ESTOP] && seen[SUP_RUNNING]);
        }
        remove(log);
        free(run.snap);
    }
}

/* Records lost between the ISR and the main loop (the firmware's ring
 * full): the sink takes 7 ticks' records out of the ring before the board
 * service's pass sees them. The board side ends its batch, skips a
 * sequence number and takes a keyframe at once, so the laptop loses those
 * ticks and the few until that keyframe is in, and nothing it replays is
 * wrong. */
typedef struct {
    run_t *run;
    long skip_from, skip_n, k;
} gap_t;

static void s_gappy(void *ctx, const sim_tick_t *tk)
{
    gap_t *g = ctx;
    const long k = g->k++;
    if (k >= g->skip_from && k < g->skip_from + g->skip_n) {
        run_t *r = g->run; /* the run's own record still has every tick */
        if (r->n == 0) {
            r->tick0 = tk->tlm->tick;
        }
        r->snap[r->n].tlm = *tk->tlm;
        r->snap[r->n].out = *tk->out;
        r->n++;
        app_tlm_t gone;
        assert_int_equal(tlm_ring_take(&g_app.ring, &gone), 1);
        return;
    }
    s_both(g->run, tk);
}

static void test_lost_records_resync_at_once(void **state)
{
    (void)state;
    char log[] = "/tmp/sma_replay_XXXXXX";
    s_tmp(log);
    static sim_setup_t su;
    char err[256];
    assert_int_equal(sim_setup_init(&su, "fig6.22", err, sizeof err), 0);
    su.duration = 2.0;
    static can_cli_t can;
    memset(&can, 0, sizeof can);
    assert_int_equal(can_cli_opt(&can, "--candump", log), 1);
    assert_int_equal(can_cli_opt(&can, "--stream", "tlm_fd=0,tlm_raw=1"), 1);
    assert_int_equal(can_cli_open(&can, &su), 0);
    run_t run = {&can, s_snaps(), 0, 0};
    gap_t g = {&run, 5001, 7, 0};
    assert_true(sim_run(&su, s_gappy, &g, err, sizeof err) > 0);
    assert_int_equal(can_cli_close(&can), 0);
    cmp_t cmp = {&run, 0, 0, 0, 0};
    const rrx_stats_t s = s_replay(log, -1, &cmp);
    s_print("fig6.22, 7 records lost at tick 5001", &s, &cmp);
    assert_int_equal(cmp.differ, 0);
    assert_int_equal(s.keys_mismatch, 0);
    assert_true(s.seq_gaps >= 1U);
    assert_int_equal(s.keys_loaded, 2U);
    /* the ticks before the first keyframe (a 5-part set, 2 ticks each),
     * the batch cut short, the parameter
     * set sent again (5 parts) and the keyframe (10 parts), 2 ticks each */
    const long lost = (long)s.unreplayed;
    printf("unreplayed %ld ticks (7 never sent)\n", lost);
    assert_true(lost <= 2 * 5 + 3 + 2 * (5 + 10) + 3);
    remove(log);
    free(run.snap);
}

/* The first parameter set of a fresh stream, its part 0 changed by
 * poke (blob byte k is frame byte 4 + k), fed to a replay. */
typedef void (*s_poke_fn)(uint8_t *blob_part0);

static int s_poked_stream(rrx_t *r, s_poke_fn poke)
{
    svc_rawtx_t tx;
    svc_rawtx_init(&tx, 1U);
    static ctl_cfg_t cfg;
    static ctl_params_t params;
    ctl_params_defaults(&params);
    int bad = -1;
    assert_int_equal(ctl_config_compile(&params, &cfg, &bad), PRM_OK);
    ctl_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    ctl_raw_t raw;
    memset(&raw, 0, sizeof raw);
    svc_rawtx_tick_t in = {0U, &raw, &cmd, 1U, &cfg, &params, 1U};
    rrx_init(r, 1U, NULL, NULL);
    int rc = 0;
    for (int t = 0; t < 20 && rc == 0; ++t) {
        svc_frame_t fr[SVC_RAWTX_MAX_FRAMES];
        in.tick = (uint32_t)t; /* consecutive ticks: a jump would count as lost records */
        const int n = svc_rawtx_tick(&tx, &in, fr);
        for (int i = 0; i < n && rc == 0; ++i) {
            if (((fr[i].id >> SMA_NODE_BITS) & 0x3fU) == SMA_FUNC_REPLAY_BLOB && fr[i].data[1] == 0U) {
                poke(&fr[i].data[4]);
            }
            rc = rrx_frame(r, &fr[i]);
        }
    }
    return rc;
}

static void s_poke_size(uint8_t *b)
{
    b[6] ^= 0x01U; /* sizeof(ctl_params_t) */
}

static void s_poke_hash(uint8_t *b)
{
    b[16] ^= 0x01U; /* the hash of the board's compiled set */
}

static void s_poke_kp(uint8_t *b)
{
    const float v = 1e9f; /* force.kp: far outside its row */
    memcpy(&b[SVC_RAWTX_HDR + 4U * (unsigned)CTL_P_FORCE_KP], &v, sizeof v);
}

/* What the laptop refuses: another build's layout (fatal), a set the
 * board compiled differently from the laptop (fatal), and values its own
 * table refuses (counted: the core never runs on them). */
static void test_bad_blobs_refused(void **state)
{
    (void)state;
    rrx_t *r = malloc(sizeof *r);
    assert_non_null(r);
    assert_int_equal(s_poked_stream(r, s_poke_size), -1);
    printf("refused: %s\n", r->err);
    assert_non_null(strstr(r->err, "another layout"));
    assert_int_equal(r->stats.cfgs, 0U);
    assert_int_equal(s_poked_stream(r, s_poke_hash), -1);
    printf("refused: %s\n", r->err);
    assert_non_null(strstr(r->err, "compiled parameter set 1 differently"));
    assert_int_equal(r->stats.cfgs, 0U);
    assert_true(CTL_P_FORCE_KP < (60U - SVC_RAWTX_HDR) / 4U); /* in part 0 */
    assert_int_equal(s_poked_stream(r, s_poke_kp), 0);
    assert_int_equal(r->stats.sets_refused, 1U);
    assert_int_equal(r->stats.cfgs, 0U);
    assert_int_equal(r->err[0], '\0');
    free(r);
}

/* A keyframe whose state the core could not have produced (a review's
 * crafted input: the force PID's integrator at INT64_MAX - 10, which
 * overflowed ctl_pid.c's i_acc + di under UBSan) is refused; the next,
 * valid one is taken and replayed. */
static void test_impossible_state_refused(void **state)
{
    (void)state;
    svc_rawtx_t tx;
    svc_rawtx_init(&tx, 1U);
    svc_rawtx_restart(&tx);
    static ctl_core_t good, bad;
    static ctl_cfg_t cfg;
    static ctl_params_t params;
    ctl_params_defaults(&params);
    int e = -1;
    assert_int_equal(ctl_config_compile(&params, &cfg, &e), PRM_OK);
    ctl_core_init(&good, 0U);
    bad = good;
    bad.ctl.force_pid.i_acc = INT64_MAX - 10;
    assert_true(ctl_core_valid(&good));
    assert_false(ctl_core_valid(&bad));
    ctl_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    ctl_raw_t raw;
    memset(&raw, 0, sizeof raw);
    svc_rawtx_tick_t in = {0U, &raw, &cmd, 1U, &cfg, &params, 1U};
    rrx_t *r = malloc(sizeof *r);
    assert_non_null(r);
    rrx_init(r, 1U, NULL, NULL);
    int keys = 0;
    for (uint32_t t = 0U; t < 200U; ++t) {
        svc_frame_t fr[SVC_RAWTX_MAX_FRAMES];
        in.tick = t;
        const int n = svc_rawtx_tick(&tx, &in, fr);
        for (int i = 0; i < n; ++i) {
            assert_int_equal(rrx_frame(r, &fr[i]), 0);
        }
        if (svc_rawtx_idle(&tx) && keys < 2 && t >= 10U) {
            ctl_core_t *k = (keys == 0) ? &bad : &good;
            k->ctl.tick = t + 1U; /* the state before the next tick */
            k->sup.state = SUP_BOOT;
            assert_int_equal(svc_rawtx_keyframe(&tx, k, &cfg, &params, 1U, &cmd), 0);
            keys++;
        }
    }
    rrx_finish(r);
    printf("keyframes %llu received, %llu refused, %llu started from; %llu ticks\n",
           (unsigned long long)r->stats.keys, (unsigned long long)r->stats.keys_refused,
           (unsigned long long)r->stats.keys_loaded, (unsigned long long)r->stats.ticks);
    assert_int_equal(r->stats.keys_refused, 1U);
    assert_int_equal(r->stats.keys_loaded, 1U);
    /* 200 ticks less the set (10 ticks), the refused keyframe and the good
     * one (10 parts, 2 ticks each, twice): more than 100 remain. */
    assert_true(r->stats.ticks > 100U);
    free(r);
}

/* The part counts tests/socketcan/busload.py's bus load assumes
 * (RAW_KEY_PARTS): a parameter set 5 parts (20 + 224 bytes), a keyframe 10. */
static void test_blob_parts(void **state)
{
    (void)state;
    svc_rawtx_t tx;
    svc_rawtx_init(&tx, 1U);
    static ctl_core_t b;
    static ctl_cfg_t cfg;
    static ctl_params_t params;
    ctl_params_defaults(&params);
    int bad = -1;
    assert_int_equal(ctl_config_compile(&params, &cfg, &bad), PRM_OK);
    ctl_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    ctl_core_init(&b, 0U);
    ctl_raw_t raw;
    memset(&raw, 0, sizeof raw);
    svc_rawtx_tick_t in = {0U, &raw, &cmd, 1U, &cfg, &params, 1U};
    int parts[2] = {0, 0};
    int nparts[2] = {0, 0};
    for (int t = 0; t < 60; ++t) {
        if (t == 20) {
            assert_int_equal(svc_rawtx_keyframe(&tx, &b, &cfg, &params, 1U, &cmd), 0);
            assert_int_equal(svc_rawtx_keyframe(&tx, &b, &cfg, &params, 1U, &cmd), -1); /* busy */
        }
        svc_frame_t fr[SVC_RAWTX_MAX_FRAMES];
        in.tick = (uint32_t)t;
        const int n = svc_rawtx_tick(&tx, &in, fr);
        for (int i = 0; i < n; ++i) {
            if (((fr[i].id >> SMA_NODE_BITS) & 0x3fU) == SMA_FUNC_REPLAY_BLOB) {
                const int kind = fr[i].data[3];
                assert_true(kind == SMA_BLOB_KIND_CONFIG || kind == SMA_BLOB_KIND_KEYFRAME);
                parts[kind]++;
                nparts[kind] = fr[i].data[2];
            }
        }
    }
    printf("parameter set %d parts, keyframe %d parts (%u bytes)\n", nparts[SMA_BLOB_KIND_CONFIG],
           nparts[SMA_BLOB_KIND_KEYFRAME], (unsigned)SVC_RAWTX_BLOB_MAX);
    assert_int_equal(nparts[SMA_BLOB_KIND_CONFIG], 5);
    assert_int_equal(parts[SMA_BLOB_KIND_CONFIG], 5);
    assert_int_equal(nparts[SMA_BLOB_KIND_KEYFRAME], 10);
    assert_int_equal(parts[SMA_BLOB_KIND_KEYFRAME], 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lossless_exact),
        cmocka_unit_test(test_keyframe_ahead_of_samples),
        cmocka_unit_test(test_lost_frame_resyncs),
        cmocka_unit_test(test_lost_records_resync_at_once),
        cmocka_unit_test(test_fault_and_generator),
        cmocka_unit_test(test_bad_blobs_refused),
        cmocka_unit_test(test_impossible_state_refused),
        cmocka_unit_test(test_blob_parts),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
