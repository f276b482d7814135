/* Seed corpora for the fuzz targets, made with the firmware's own packers
 * and store (no hand-written bytes): every command message the board takes,
 * in valid frames; parameter requests for every table key; flash images
 * written by cfg_save / cfg_write_record. Run at build time:
 *   gen_seeds OUTDIR    -> OUTDIR/{can_rx,param,cfg_store,replay_rx}/NAME
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cfg_store.h"
#include "ctl_params.h"
#include "fake_flash.h"
#include "svc_cmd.h"
#include "sma_proto.h"
#include "svc_rawtx.h"
#include "svc_stream.h"

#define SEED_NODE 3U

static const char *s_out;
static int s_count;

static void s_write(const char *dir, const char *name, const uint8_t *b, size_t n)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s/%s", s_out, dir, name);
    FILE *f = fopen(path, "wb");
    if (f == NULL || fwrite(b, 1, n, f) != n || fclose(f) != 0) {
        fprintf(stderr, "gen_seeds: %s: %s\n", path, strerror(errno));
        exit(1);
    }
    s_count++;
}

static void s_mkdir(const char *dir)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", s_out, dir);
    if (mkdir(path, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "gen_seeds: mkdir %s: %s\n", path, strerror(errno));
        exit(1);
    }
}

/* can_rx input: [node][bus] then frames [id lo][id hi | fd << 3][len][data]. */
typedef struct {
    uint8_t b[1024];
    size_t n;
} buf_t;

static void s_frame(buf_t *o, uint32_t id, uint8_t len, const uint8_t *data)
{
    o->b[o->n++] = (uint8_t)id;
    o->b[o->n++] = (uint8_t)((id >> 8) & 7U);
    o->b[o->n++] = len;
    memcpy(&o->b[o->n], data, len);
    o->n += len;
}

static void s_can_seeds(void)
{
    s_mkdir("can_rx");
    uint8_t d[64];
    for (uint8_t bus = 0U; bus < 2U; ++bus) {
        buf_t all = {{SEED_NODE, bus}, 2U};
        char name[64];
        for (uint8_t c = 0U; c < SMA_COMMAND__COUNT; ++c) {
            const sma_command_msg_t m = {c};
            buf_t o = {{SEED_NODE, bus}, 2U};
            s_frame(&o, SMA_CAN_ID(SMA_FUNC_COMMAND, SEED_NODE), sma_pack_command(&m, d), d);
            snprintf(name, sizeof name, "command_%u_bus%u", c, bus);
            s_write("can_rx", name, o.b, o.n);
        }
        const sma_bcast_msg_t bc = {SMA_COMMAND_ESTOP};
        s_frame(&all, SMA_BCAST_ID, sma_pack_bcast(&bc, d), d);
        for (uint8_t m = 0U; m < SMA_MODE__COUNT; ++m) {
            const sma_set_mode_msg_t sm = {m};
            s_frame(&all, SMA_CAN_ID(SMA_FUNC_SET_MODE, SEED_NODE), sma_pack_set_mode(&sm, d), d);
        }
        const sma_setpoint_msg_t sp = {(int32_t)(15 * 65536 / 10)}; /* 1.5 N */
        s_frame(&all, SMA_CAN_ID(SMA_FUNC_SETPOINT, SEED_NODE), sma_pack_setpoint(&sp, d), d);
        const sma_waveform_msg_t wf = {SMA_WAVE_SHAPE_SINE, 0U, 256, 512, 1000U, 0U};
        s_frame(&all, SMA_CAN_ID(SMA_FUNC_WAVEFORM, SEED_NODE), sma_pack_waveform(&wf, d), d);
        for (uint8_t s = 0U; s < SMA_STREAM__COUNT; ++s) {
            const sma_stream_rate_msg_t sr = {s, 0U, (uint16_t)(s + 1U)};
            s_frame(&all, SMA_CAN_ID(SMA_FUNC_STREAM_RATE, SEED_NODE), sma_pack_stream_rate(&sr, d),
                    d);
        }
        for (uint8_t op = 0U; op < SMA_PARAM_OP__COUNT; ++op) {
            const sma_param_req_msg_t pr = {(uint8_t)CTL_P_FORCE_KP, op,
                                            svc_key_hash16(ctl_param_defs[CTL_P_FORCE_KP].key),
                                            135.0f};
            s_frame(&all, SMA_CAN_ID(SMA_FUNC_PARAM_REQ, SEED_NODE), sma_pack_param_req(&pr, d), d);
        }
#ifdef SVC_CMD_PEND_CONFIG
        for (uint8_t op = 0U; op < SMA_CFG_OP__COUNT; ++op) {
            const sma_config_req_msg_t cr = {op};
            s_frame(&all, SMA_CAN_ID(SMA_FUNC_CONFIG_REQ, SEED_NODE), sma_pack_config_req(&cr, d),
                    d);
        }
#endif
        snprintf(name, sizeof name, "session_bus%u", bus);
        s_write("can_rx", name, all.b, all.n);
    }
    /* Reported bug (docs/fuzzing.md, Findings): the request queue full of
     * ARMs, then a broadcast DISARM: dropped, yet counted as obeyed. Passes
     * by default, fails at once with SMA_FUZZ_STRICT=1. */
    buf_t q = {{SEED_NODE, 0U}, 2U};
    const sma_command_msg_t arm = {SMA_COMMAND_ARM};
    for (unsigned k = 0U; k < SVC_CMD_REQ_QUEUE; ++k) {
        s_frame(&q, SMA_CAN_ID(SMA_FUNC_COMMAND, SEED_NODE), sma_pack_command(&arm, d), d);
    }
    const sma_bcast_msg_t disarm = {SMA_COMMAND_DISARM};
    s_frame(&q, SMA_BCAST_ID, sma_pack_bcast(&disarm, d), d);
    s_write("can_rx", "bug_bcast_disarm_queue_full", q.b, q.n);
}

/* param input: [key][mode][key_hash LE][value LE]; mode 0x21 = SET with
 * float bits and the key's own hash. */
static void s_param_rec(uint8_t *b, uint8_t key, uint8_t op, float v)
{
    const uint16_t h = key < CTL_P_COUNT ? svc_key_hash16(ctl_param_defs[key].key) : 0U;
    b[0] = key;
    b[1] = (uint8_t)(0x20U | op);
    b[2] = (uint8_t)h;
    b[3] = (uint8_t)(h >> 8);
    memcpy(&b[4], &v, 4U); /* little-endian host */
}

static void s_param_seeds(void)
{
    s_mkdir("param");
    for (int k = 0; k < (int)CTL_P_COUNT; ++k) {
        const prm_def_t *d = &ctl_param_defs[k];
        const float vals[3] = {d->def, d->min, d->max};
        uint8_t b[24];
        for (int i = 0; i < 3; ++i) {
            s_param_rec(&b[8 * i], (uint8_t)k, SMA_PARAM_OP_SET, vals[i]);
        }
        char name[96];
        snprintf(name, sizeof name, "set_%s", d->key);
        s_write("param", name, b, sizeof b);
    }
    uint8_t ops[24];
    s_param_rec(&ops[0], (uint8_t)CTL_P_RAPID_RT, SMA_PARAM_OP_GET, 0.0f);
    s_param_rec(&ops[8], 0U, SMA_PARAM_OP_SAVE, 0.0f);
    s_param_rec(&ops[16], 0U, SMA_PARAM_OP_LOAD_DEFAULTS, 0.0f);
    s_write("param", "ops", ops, sizeof ops);
}

/* Bytes of a page up to its last programmed (not 0xFF) 64-bit word. */
static size_t s_used(const uint8_t *pg)
{
    size_t n = HAL_FLASH_PAGE_SIZE;
    while (n > 0U && pg[n - 1U] == 0xFFU) {
        --n;
    }
    return (n + 7U) / 8U * 8U;
}

/* cfg_store input: [flags][n0][slot 0: n0 words][slot 1] from the fake's
 * pages 0 and 1, as cfg_save / cfg_write_record left them. */
static void s_cfg_write(const char *name, uint8_t flags, const uint8_t *snap)
{
    static uint8_t in[2 + 2 * HAL_FLASH_PAGE_SIZE];
    const size_t n0 = s_used(snap), n1 = s_used(snap + HAL_FLASH_PAGE_SIZE);
    if (n0 / 8U > 255U) {
        fprintf(stderr, "gen_seeds: %s: slot 0 record too long\n", name);
        exit(1);
    }
    in[0] = flags;
    in[1] = (uint8_t)(n0 / 8U);
    memcpy(&in[2], snap, n0);
    memcpy(&in[2 + n0], snap + HAL_FLASH_PAGE_SIZE, n1);
    s_write("cfg_store", name, in, 2U + n0 + n1);
}

static void s_cfg_seeds(void)
{
    s_mkdir("cfg_store");
    static uint8_t snap[FAKE_FLASH_PAGES * HAL_FLASH_PAGE_SIZE];
    const cfg_store_t st = {{0U, 1U}};
    ctl_params_t p;
    ctl_params_defaults(&p);
    cfg_info_t info;

    fake_flash_init();
    (void)cfg_load(&st, &p, &info);
    if (cfg_save(&st, &p, &info) != CFG_OK) {
        fprintf(stderr, "gen_seeds: cfg_save failed\n");
        exit(1);
    }
    fake_flash_snapshot(snap);
    s_cfg_write("one_record", 4U, snap); /* 4: and the save / reload round trip */

    p.v[CTL_P_FORCE_KP] = 135.0f;
    if (cfg_save(&st, &p, &info) != CFG_OK) {
        fprintf(stderr, "gen_seeds: cfg_save failed\n");
        exit(1);
    }
    fake_flash_snapshot(snap);
    s_cfg_write("two_records", 4U, snap);

    /* A record from another table: one key missing, one unknown. */
    uint32_t h[CTL_P_COUNT];
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        h[i] = cfg_key_hash(ctl_param_defs[i].key);
    }
    h[0] = cfg_key_hash("ctl.unknown_key");
    fake_flash_init();
    if (cfg_write_record(&st, 1, CFG_LAYOUT_VERSION, 7U, h, p.v, (uint16_t)CTL_P_COUNT - 1U) !=
        CFG_OK) {
        fprintf(stderr, "gen_seeds: cfg_write_record failed\n");
        exit(1);
    }
    fake_flash_snapshot(snap);
    s_cfg_write("other_table", 7U, snap);
}

/* replay_rx input: [kind][len][data] per frame (fuzz_replay_rx.c), the
 * board's encoder on 60 ticks of a board at rest: the parameter set, a
 * keyframe, the samples, a keepalive every tick and one command change. */
static void s_replay_seeds(void)
{
    s_mkdir("replay_rx");
    static ctl_core_t b;
    static ctl_cfg_t cfg;
    ctl_params_t p;
    ctl_params_defaults(&p);
    int bad = -1;
    if (ctl_config_compile(&p, &cfg, &bad) != PRM_OK) {
        fprintf(stderr, "gen_seeds: defaults do not compile\n");
        exit(1);
    }
    ctl_core_init(&b, 0U);
    static svc_rawtx_t tx;
    svc_rawtx_init(&tx, 1U);
    svc_rawtx_restart(&tx); /* the stream turned on: a keyframe is wanted */
    ctl_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    ctl_raw_t raw;
    memset(&raw, 0, sizeof raw);
    static uint8_t out[16384];
    size_t n = 0U;
    for (uint32_t t = 0U; t < 60U; ++t) {
        raw.lc_code[0] = (uint16_t)(32768U + (t & 1U));
        raw.lc_code[1] = (uint16_t)(32768U + 3641U);
        cmd.keepalive_seq++;
        if (t == 40U) {
            cmd.mode = 2U;
        }
        const svc_rawtx_tick_t in = {t, &raw, &cmd, 1U, &cfg, &p, 1U};
        svc_frame_t fr[SVC_RAWTX_MAX_FRAMES];
        const int k = svc_rawtx_tick(&tx, &in, fr);
        for (int i = 0; i < k && n + 66U <= sizeof out; ++i) {
            const uint32_t func = (fr[i].id >> SMA_NODE_BITS) & 0x3fU;
            out[n++] = func == SMA_FUNC_TLM_RAW ? 0U : (func == SMA_FUNC_REPLAY_CMD ? 1U : 2U);
            out[n++] = fr[i].len;
            memcpy(&out[n], fr[i].data, fr[i].len);
            n += fr[i].len;
        }
        ctl_out_t o;
        tlm_snapshot_t tlm;
        ctl_cmd_t c = cmd;
        isr_ctl_tick(&b, &cfg, &c, &raw, &o, &tlm);
        /* the state before the next tick, with this tick's command */
        if (svc_rawtx_wants_key(&tx) && svc_rawtx_idle(&tx)) {
            (void)svc_rawtx_keyframe(&tx, &b, &cfg, &p, 1U, &cmd);
        }
    }
    s_write("replay_rx", "stream_60_ticks", out, n);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: gen_seeds OUTDIR\n");
        return 2;
    }
    s_out = argv[1];
    s_mkdir("");
    s_can_seeds();
    s_param_seeds();
    s_cfg_seeds();
    s_replay_seeds();
    printf("gen_seeds: %d seed files in %s\n", s_count, s_out);
    return 0;
}
