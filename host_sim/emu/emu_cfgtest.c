/* sma_emu config: the configuration store on the emulated board, over CAN
 * as a laptop does it (docs/calibration.md, docs/protocol.md):
 *
 *   1. boot on a stored set (written by cfg_save, as emu_pil.c does), a
 *      parameter SET and a SAVE over CAN, a power cycle, the parameter read
 *      back over CAN: the saved value, the record's sequence one more;
 *   2. the same SAVE cut by a power loss during each of its flash
 *      operations in turn (the erase, every double word): every boot after
 *      it must come up calibrated on a whole set, the old one or the new;
 *   3. the board's identity and node (docs/protocol.md "Boards on a bus"):
 *      IDENTIFY answered with the tree's VERSION, the image's build-id
 *      note and the emulated chip's unique ID register; can.node SET to 7
 *      and saved over CAN at node 1, a power cycle, then the heartbeat,
 *      a GET and IDENTIFY at node 7 and nothing from node 1.
 *
 * Exit 0 when every check holds, 1 otherwise, 2 on bad arguments. */
#include "emu_cfgtest.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cfg_store.h"
#include "ctl_params.h"
#include "emu.h"
#include "emu_elf.h"
#include "hal_flash.h"
#include "sma_proto.h"
#include "svc_stream.h"

#define S_NODE 1U
#define S_CFG_ADDR 0x0807F000UL
#define S_KEY "force.kp"
#define S_NEW 80.0f

typedef struct {
    svc_frame_t f[64];
    uint32_t n;
    uint32_t hb[SMA_NODE_MAX + 1U]; /* heartbeats per node (not kept: 10 Hz) */
} rx_t;

static void s_tx(void *ctx, uint64_t cycle, uint32_t id, uint8_t len, uint8_t fd, uint8_t brs, const uint8_t *data)
{
    (void)cycle, (void)brs;
    rx_t *r = ctx;
    uint8_t node = 0U;
    const int m = sma_msg_lookup(id, &node);
    if (m == (int)SMA_MSG_HEARTBEAT) {
        r->hb[node]++;
        return;
    }
    if ((m != (int)SMA_MSG_PARAM_RSP && m != (int)SMA_MSG_CONFIG_RSP && m != (int)SMA_MSG_IDENTIFY &&
         m != (int)SMA_MSG_UID_LO && m != (int)SMA_MSG_UID_HI) || r->n >= 64U) {
        return;
    }
    svc_frame_t *f = &r->f[r->n++];
    f->id = id;
    f->len = len;
    f->fd = fd;
    memcpy(f->data, data, len);
}

static void s_send_to(emu_t *e, uint8_t node, uint8_t func, const uint8_t *data, uint8_t len)
{
    emu_can_frame_t fr;
    memset(&fr, 0, sizeof fr);
    fr.id = SMA_CAN_ID(func, node);
    fr.len = len;
    memcpy(fr.data, data, len);
    fr.at = e->cycles + 1U;
    (void)emu_can_inject(e, &fr);
}

/* Runs until a frame of message m arrives (or ms pass); 0 and the frame. */
static int s_await(emu_t *e, rx_t *rx, int m, double ms, svc_frame_t *out)
{
    const uint64_t end = e->cycles + (uint64_t)(ms * 1e-3 * (double)EMU_SYSCLK_HZ);
    while (e->stop != EMU_STOP_FAIL && e->cycles < end) {
        (void)emu_run(e, e->cycles + EMU_SYSCLK_HZ / 2000U);
        for (uint32_t i = 0U; i < rx->n; ++i) {
            uint8_t node = 0U;
            if (sma_msg_lookup(rx->f[i].id, &node) == m) {
                *out = rx->f[i];
                memmove(&rx->f[i], &rx->f[i + 1U], (rx->n - i - 1U) * sizeof rx->f[0]);
                rx->n--;
                return 0;
            }
        }
    }
    return -1;
}

static void s_send(emu_t *e, uint8_t func, const uint8_t *data, uint8_t len)
{
    s_send_to(e, S_NODE, func, data, len);
}

static int s_param_at(emu_t *e, rx_t *rx, uint8_t node, const char *key, uint8_t op, float value,
                      float *now)
{
    const int k = prm_find(ctl_param_defs, CTL_P_COUNT, key);
    sma_param_req_msg_t q = {(uint8_t)k, op, svc_key_hash16(key), value};
    uint8_t b[8];
    s_send_to(e, node, SMA_FUNC_PARAM_REQ, b, sma_pack_param_req(&q, b));
    svc_frame_t f;
    sma_param_rsp_msg_t r;
    uint16_t detail = 0U;
    /* A SAVE answers after its flash work: up to about 45 ms. */
    if (s_await(e, rx, (int)SMA_MSG_PARAM_RSP, 200.0, &f) != 0 ||
        sma_unpack_param_rsp(&r, f.data, f.len, &detail) != SMA_PROTO_ERR_OK || r.err != 0U) {
        return -1;
    }
    if (now != NULL) {
        *now = r.value;
    }
    return (f.id & SMA_NODE_MAX) == node ? 0 : -1;
}

static int s_param(emu_t *e, rx_t *rx, uint8_t op, float value, float *now)
{
    return s_param_at(e, rx, S_NODE, S_KEY, op, value, now);
}

/* IDENTIFY at node: its three answer frames from node, 0 and the values. */
static int s_identify(emu_t *e, rx_t *rx, uint8_t node, sma_identify_msg_t *v, uint32_t uid[3])
{
    const sma_command_msg_t q = {SMA_COMMAND_IDENTIFY};
    uint8_t b[8];
    s_send_to(e, node, SMA_FUNC_COMMAND, b, sma_pack_command(&q, b));
    svc_frame_t f[3];
    uint16_t d = 0U;
    sma_uid_lo_msg_t lo;
    sma_uid_hi_msg_t hi;
    if (s_await(e, rx, (int)SMA_MSG_IDENTIFY, 50.0, &f[0]) != 0 ||
        s_await(e, rx, (int)SMA_MSG_UID_LO, 5.0, &f[1]) != 0 ||
        s_await(e, rx, (int)SMA_MSG_UID_HI, 5.0, &f[2]) != 0) {
        return -1;
    }
    for (int i = 0; i < 3; ++i) {
        if ((f[i].id & SMA_NODE_MAX) != node) {
            return -1;
        }
    }
    if (sma_unpack_identify(v, f[0].data, f[0].len, &d) != SMA_PROTO_ERR_OK ||
        sma_unpack_uid_lo(&lo, f[1].data, f[1].len, &d) != SMA_PROTO_ERR_OK ||
        sma_unpack_uid_hi(&hi, f[2].data, f[2].len, &d) != SMA_PROTO_ERR_OK) {
        return -1;
    }
    uid[0] = lo.w0;
    uid[1] = lo.w1;
    uid[2] = hi.w2;
    return 0;
}

/* The image's build id as hal_build_id computes it: the note's first 4
 * descriptor bytes, byte 0 the most significant (0: no note). */
static uint32_t s_image_build_id(const emu_t *e)
{
    const emu_sec_t *n = emu_elf_sec(&e->elf, ".note.gnu.build-id");
    if (n == NULL || n->size < 20U || n->addr < EMU_FLASH_BASE ||
        n->addr + n->size > EMU_FLASH_BASE + EMU_FLASH_SIZE) {
        return 0U;
    }
    const uint8_t *p = &e->flash[n->addr - EMU_FLASH_BASE];
    const uint32_t namesz = (uint32_t)p[0] | ((uint32_t)p[1] << 8);
    const uint32_t at = 12U + ((namesz + 3U) & ~3U);
    if (at + 4U > n->size) {
        return 0U;
    }
    return ((uint32_t)p[at] << 24) | ((uint32_t)p[at + 1U] << 16) | ((uint32_t)p[at + 2U] << 8) | p[at + 3U];
}

static int s_info(emu_t *e, rx_t *rx, sma_config_rsp_msg_t *ci)
{
    sma_config_req_msg_t q = {SMA_CFG_OP_INFO};
    uint8_t b[8];
    s_send(e, SMA_FUNC_CONFIG_REQ, b, sma_pack_config_req(&q, b));
    svc_frame_t f;
    uint16_t detail = 0U;
    if (s_await(e, rx, (int)SMA_MSG_CONFIG_RSP, 50.0, &f) != 0) {
        return -1;
    }
    return sma_unpack_config_rsp(ci, f.data, f.len, &detail) == SMA_PROTO_ERR_OK ? 0 : -1;
}

/* A board powered up on the stored set img, to its main loop and 20 ms on. */
static emu_t *s_board(const char *elf, const char *bin, const uint8_t *img, rx_t *rx, char *err, unsigned errlen)
{
    emu_t *e = calloc(1, sizeof *e);
    if (e == NULL) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    e->idle_shortcut = 1;
    e->per.io.ctx = rx;
    e->per.io.can_tx = s_tx;
    if (emu_open(e, elf, bin) != 0) {
        snprintf(err, errlen, "%s", e->why);
        emu_close(e);
        free(e);
        return NULL;
    }
    memcpy(&e->flash[S_CFG_ADDR - EMU_FLASH_BASE], img, 2U * HAL_FLASH_PAGE_SIZE);
    (void)emu_run(e, e->cycles + EMU_SYSCLK_HZ / 20U);
    return e;
}

static int s_boot_after(emu_t *e, rx_t *rx)
{
    rx->n = 0U;
    emu_power_cycle(e);
    (void)emu_run(e, e->cycles + EMU_SYSCLK_HZ / 20U);
    return e->stop == EMU_STOP_FAIL ? -1 : 0;
}

/* 3. Identity, then can.node 7 saved, a power cycle, the board at node 7. */
static int s_node_test(const char *elf, const char *bin, const uint8_t *img, rx_t *rx)
{
    char err[1024] = "";
    emu_t *e = s_board(elf, bin, img, rx, err, sizeof err);
    if (e == NULL) {
        printf("config: FAIL: %s\n", err);
        return 1;
    }
    sma_identify_msg_t v;
    uint32_t uid[3] = {0U, 0U, 0U}, want[3];
    emu_default_uid(want);
    unsigned ver[3] = {0U, 0U, 0U};
    const int ok_v = sscanf(SMA_VERSION, "%u.%u.%u", &ver[0], &ver[1], &ver[2]) == 3;
    const uint32_t build = s_image_build_id(e);
    const int ok_id = s_identify(e, rx, S_NODE, &v, uid) == 0;
    const int pass_id = ok_id && ok_v && v.ver_major == ver[0] && v.ver_minor == ver[1] &&
                        v.ver_patch == ver[2] && v.proto == SMA_PROTO_VERSION && build != 0U &&
                        v.build_id == build && memcmp(uid, want, sizeof uid) == 0;
    printf("config: IDENTIFY at node %u: version %u.%u.%u (tree %s), protocol %u, build %08x (image %08x), "
           "uid %08X%08X%08X: %s\n",
           S_NODE, ok_id ? v.ver_major : 0U, ok_id ? v.ver_minor : 0U, ok_id ? v.ver_patch : 0U, SMA_VERSION,
           ok_id ? v.proto : 0U, ok_id ? v.build_id : 0U, build, uid[2], uid[1], uid[0],
           pass_id ? "PASS" : "FAIL");
    const uint8_t to = 7U;
    float set = 0.0f, got = 0.0f;
    const int ok1 = s_param_at(e, rx, S_NODE, "can.node", SMA_PARAM_OP_SET, (float)to, &set) == 0 &&
                    s_param(e, rx, SMA_PARAM_OP_SAVE, 0.0f, NULL) == 0 && s_boot_after(e, rx) == 0;
    memset(rx->hb, 0, sizeof rx->hb);
    (void)emu_run(e, e->cycles + EMU_SYSCLK_HZ / 4U); /* 250 ms: 2 heartbeats or more */
    const uint32_t hb_new = rx->hb[to], hb_old = rx->hb[S_NODE];
    const int ok2 = ok1 && s_param_at(e, rx, to, "can.node", SMA_PARAM_OP_GET, 0.0f, &got) == 0 &&
                    s_identify(e, rx, to, &v, uid) == 0;
    const int pass_node = ok2 && set == (float)to && got == (float)to && hb_new >= 2U && hb_old == 0U &&
                          memcmp(uid, want, sizeof uid) == 0;
    printf("config: can.node set to %u and saved at node %u, power cycle: heartbeats from node %u: %u, "
           "from node %u: %u; GET can.node at node %u = %g; IDENTIFY answered: %s\n",
           to, S_NODE, to, hb_new, S_NODE, hb_old, to, (double)got, pass_node ? "PASS" : "FAIL");
    if ((!pass_id || !pass_node) && e->stop == EMU_STOP_FAIL) {
        printf("config: the board trapped: %s\n", e->why);
    }
    emu_close(e);
    free(e);
    return (!pass_id) + (!pass_node);
}

int emu_cfgtest(const char *elf, const char *bin, const uint8_t *img, int quiet)
{
    char err[1024] = "";
    rx_t *rx = calloc(1, sizeof *rx);
    int fails = 0;
    /* 1. SET, SAVE, power cycle, GET. */
    emu_t *e = s_board(elf, bin, img, rx, err, sizeof err);
    if (e == NULL || rx == NULL) {
        printf("config: FAIL: %s\n", err);
        free(rx);
        return 1;
    }
    sma_config_rsp_msg_t c0, c1;
    float v0 = 0.0f, v1 = 0.0f, v2 = 0.0f;
    const int ok1 = s_info(e, rx, &c0) == 0 && s_param(e, rx, SMA_PARAM_OP_GET, 0.0f, &v0) == 0 &&
                    s_param(e, rx, SMA_PARAM_OP_SET, S_NEW, &v1) == 0 &&
                    s_param(e, rx, SMA_PARAM_OP_SAVE, 0.0f, NULL) == 0 && s_boot_after(e, rx) == 0 &&
                    s_param(e, rx, SMA_PARAM_OP_GET, 0.0f, &v2) == 0 && s_info(e, rx, &c1) == 0;
    const int pass1 = ok1 && c0.calibrated == 1U && v1 == S_NEW && v2 == S_NEW && c1.calibrated == 1U &&
                      c1.seq == c0.seq + 1U && c1.live_slot != c0.live_slot;
    printf("config: save and power cycle: %s %g before, set %g, after the power cycle %g; record seq %u slot %u -> "
           "seq %u slot %u, calibrated %u: %s\n",
           S_KEY, (double)v0, (double)v1, (double)v2, ok1 ? c0.seq : 0U, ok1 ? c0.live_slot : 0U,
           ok1 ? c1.seq : 0U, ok1 ? c1.live_slot : 0U, ok1 ? c1.calibrated : 0U, pass1 ? "PASS" : "FAIL");
    if (!pass1 && e->stop == EMU_STOP_FAIL) {
        printf("config: the board trapped: %s\n", e->why);
    }
    fails += !pass1;
    emu_close(e);
    free(e);

    /* 2. The SAVE cut at each of its flash operations. */
    uint32_t ops = 0U, old_n = 0U, new_n = 0U, bad_n = 0U;
    for (uint32_t k = 0U; k < 512U; ++k) {
        rx->n = 0U;
        e = s_board(elf, bin, img, rx, err, sizeof err);
        if (e == NULL) {
            printf("config: FAIL: %s\n", err);
            free(rx);
            return 1;
        }
        int done = s_param(e, rx, SMA_PARAM_OP_SET, S_NEW, NULL) != 0;
        const int kk = prm_find(ctl_param_defs, CTL_P_COUNT, S_KEY);
        sma_param_req_msg_t q = {(uint8_t)kk, SMA_PARAM_OP_SAVE, svc_key_hash16(S_KEY), 0.0f};
        uint8_t b[8];
        s_send(e, SMA_FUNC_PARAM_REQ, b, sma_pack_param_req(&q, b));
        /* Run until the k-th operation (0: the erase) is in flight, then
         * cut the power half-way through it. */
        const uint64_t end = e->cycles + EMU_SYSCLK_HZ / 5U;
        int cut = 0;
        while (!done && e->stop != EMU_STOP_FAIL && e->cycles < end) {
            const uint32_t n = e->per.flash_erases + e->per.flash_programs;
            if (n == k + 1U && e->per.flash_op != 0U) {
                const uint64_t half = e->cycles + (e->per.flash_busy_until - e->cycles) / 2U;
                (void)emu_run(e, half);
                cut = 1;
                break;
            }
            if (n > k + 1U || (n == k && e->per.flash_op == 0U && rx->n > 0U)) {
                break;
            }
            (void)emu_run(e, e->cycles + 200U);
        }
        if (!cut) {
            ops = k;
            emu_close(e);
            free(e);
            break; /* the save has fewer operations: every one was cut */
        }
        float v = 0.0f;
        sma_config_rsp_msg_t ci;
        const int ok = s_boot_after(e, rx) == 0 && s_param(e, rx, SMA_PARAM_OP_GET, 0.0f, &v) == 0 &&
                       s_info(e, rx, &ci) == 0 && ci.calibrated == 1U;
        if (ok && v == S_NEW) {
            new_n++;
        } else if (ok && fabsf(v - ctl_param_defs[kk].def) < 1e-6f) {
            old_n++;
        } else {
            bad_n++;
            printf("config: cut at flash operation %u: boot %s, %s = %g, calibrated %u%s%s\n", k,
                   ok ? "ok" : "FAILED", S_KEY, (double)v, ok ? ci.calibrated : 0U,
                   e->stop == EMU_STOP_FAIL ? ": " : "", e->stop == EMU_STOP_FAIL ? e->why : "");
        }
        if (!quiet && (k % 10U) == 9U) {
            fprintf(stderr, "config: power cut at flash operations 0..%u done\n", k);
        }
        emu_close(e);
        free(e);
    }
    const int pass2 = ops > 1U && bad_n == 0U && old_n + new_n == ops;
    printf("config: a SAVE of %u flash operations (1 erase, %u double words) cut at each: %u boots on the old set, "
           "%u on the new, %u on neither: %s\n",
           ops, ops > 0U ? ops - 1U : 0U, old_n, new_n, bad_n, pass2 ? "PASS" : "FAIL");
    fails += !pass2;
    rx->n = 0U;
    fails += s_node_test(elf, bin, img, rx);
    free(rx);
    printf("config: %s\n", fails == 0 ? "PASS" : "FAIL");
    fflush(stdout);
    return fails == 0 ? 0 : 1;
}
