/* libFuzzer target: the laptop's side of the replay stream
 * (host_sim/replay_rx.c, docs/protocol.md "Replay stream"), which takes
 * frames off a bus nobody vouches for and reruns the control core on what
 * they carry: keyframes hold the core's whole state as bytes, so a
 * corrupted or hostile one hands isr_ctl_tick a state the board never had.
 *
 * Input: [frame]...; each frame is [kind][len][min(len, 64) data bytes].
 * kind bits 0..1: 0 tlm_raw, 1 replay_cmd, 2 replay_blob, 3 the function
 * in bits 2..6; bit 7: another node. len is the frame's length as given
 * (up to 64), also where the input ends before it. The seeds (gen_seeds)
 * are a whole valid stream made by the board's encoder (svc_rawtx):
 * parameter set, keyframe, samples.
 *
 * Invariants, besides no crash and no undefined behaviour (ASan, UBSan):
 *   - every snapshot emitted is a replayed tick: emitted == stats.ticks,
 *     and no more ticks than samples received (3 per tlm_raw frame);
 *   - another node's frames change nothing (the stats stay as they were);
 *   - once the decoder reports a fatal error, every later frame returns -1
 *     and nothing more is emitted.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fz_common.h"
#include "replay_rx.h"

#define FZ_NODE 1U

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static unsigned long s_emitted;

static void s_emit(void *ctx, const tlm_snapshot_t *tlm, const ctl_out_t *out)
{
    (void)ctx;
    (void)tlm;
    (void)out;
    s_emitted++;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static rrx_t r;
    rrx_init(&r, FZ_NODE, s_emit, NULL);
    s_emitted = 0UL;
    unsigned long raw_frames = 0UL;
    int fatal = 0;
    size_t i = 0U;
    while (i + 2U <= size) {
        const uint8_t kind = data[i];
        const uint8_t len = data[i + 1U] > 64U ? 64U : data[i + 1U];
        i += 2U;
        svc_frame_t f;
        memset(&f, 0, sizeof f);
        const uint8_t n = (size - i) < len ? (uint8_t)(size - i) : len;
        memcpy(f.data, data + i, n);
        i += n;
        f.len = data[i - n - 1U]; /* the raw length byte: lengths no driver delivers too */
        if (f.len > 64U) {
            f.len = 64U;
        }
        static const uint8_t funcs[3] = {SMA_FUNC_TLM_RAW, SMA_FUNC_REPLAY_CMD, SMA_FUNC_REPLAY_BLOB};
        const uint8_t func = (kind & 3U) < 3U ? funcs[kind & 3U] : (uint8_t)((kind >> 2) & 0x1fU);
        const uint8_t node = (kind & 0x80U) != 0U ? (uint8_t)(FZ_NODE + 1U) : (uint8_t)FZ_NODE;
        f.id = SMA_CAN_ID(func, node);
        f.fd = 1U;
        const rrx_stats_t before = r.stats;
        const unsigned long emitted_before = s_emitted;
        const int rc = rrx_frame(&r, &f);
        if (fatal) {
            FZ_CHECK(rc == -1, "a frame after a fatal error returned %d", rc);
            FZ_CHECK(s_emitted == emitted_before, "snapshots emitted after a fatal error");
        }
        if (rc != 0) {
            fatal = 1;
            FZ_CHECK(r.err[0] != '\0', "rrx_frame failed without a reason");
        }
        if (node != FZ_NODE) {
            FZ_CHECK(memcmp(&before, &r.stats, sizeof before) == 0,
                     "another node's frame changed the replay's counters");
        }
        if (node == FZ_NODE && func == SMA_FUNC_TLM_RAW && f.len == SMA_LEN_TLM_RAW) {
            raw_frames++;
        }
        FZ_CHECK(s_emitted == r.stats.ticks, "%lu snapshots emitted, %llu ticks counted",
                 s_emitted, (unsigned long long)r.stats.ticks);
    }
    if (!fatal) {
        rrx_finish(&r);
    }
    FZ_CHECK(s_emitted == r.stats.ticks, "%lu snapshots emitted, %llu ticks counted", s_emitted,
             (unsigned long long)r.stats.ticks);
    FZ_CHECK(r.stats.ticks <= 3UL * raw_frames, "%llu ticks from %lu tlm_raw frames",
             (unsigned long long)r.stats.ticks, raw_frames);
    return 0;
}
