/* The logs of processor-in-the-loop runs (emu_pil.h): a candump log read
 * as the laptop's frames, and the tlm_fd telemetry of a board's log by tick
 * for the comparison. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_dump.h"
#include "emu_pil.h"
#include "sma_proto.h"

int pil_read_candump(const char *path, double rate_hz, pil_frame_t **out, uint32_t *n, char *err,
                     unsigned errlen)
{
    *out = NULL;
    *n = 0U;
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, errlen, "--rx %s: cannot open it", path);
        return -1;
    }
    pil_script_t s = {NULL, 0U, 0U};
    char line[512];
    long lineno = 0;
    double t0 = -1.0;
    int rc = 0;
    while (rc == 0 && fgets(line, sizeof line, f) != NULL) {
        ++lineno;
        double t = 0.0;
        svc_frame_t fr;
        const int k = can_dump_parse(line, &t, &fr);
        if (k < 0) {
            snprintf(err, errlen, "--rx %s:%ld: not a candump log line (record one with candump -l)", path, lineno);
            rc = -1;
            break;
        }
        if (k == 0) {
            continue;
        }
        if (t0 < 0.0) {
            t0 = t;
        }
        const double ticks = (t - t0) * rate_hz;
        if (!(ticks >= 0.0) || ticks > 4e9) {
            snprintf(err, errlen, "--rx %s:%ld: time %.6f before the log's start", path, lineno, t);
            rc = -1;
            break;
        }
        if (pil_script_push(&s, (uint32_t)ticks, 0U, fr.data, fr.len) != 0) {
            snprintf(err, errlen, "out of memory");
            rc = -1;
            break;
        }
        s.f[s.n - 1U].f = fr;
    }
    fclose(f);
    if (rc != 0) {
        free(s.f);
        return -1;
    }
    *out = s.f;
    *n = s.n;
    return 0;
}

/* The tlm_fd samples of a candump log by tick (2 a frame; the frame's
 * sequence number places it, gaps counted). */
pil_tlm_t *pil_read_tlm(const char *path, uint32_t nticks, uint64_t *frames, uint32_t *gaps)
{
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        return NULL;
    }
    pil_tlm_t *t = calloc(nticks + 2U, sizeof *t);
    char line[512];
    long seq0 = -1, last = -1;
    uint32_t base = 0U, k = 0U; /* k: frames since the first, the 16-bit sequence unwrapped */
    while (t != NULL && fgets(line, sizeof line, f) != NULL) {
        double ts;
        svc_frame_t fr;
        uint8_t node = 0U;
        if (can_dump_parse(line, &ts, &fr) != 1 || sma_msg_lookup(fr.id, &node) != (int)SMA_MSG_TLM_FD) {
            continue;
        }
        sma_tlm_fd_msg_t m;
        uint16_t detail = 0U;
        if (sma_unpack_tlm_fd(&m, fr.data, fr.len, &detail) != SMA_PROTO_ERR_OK) {
            continue;
        }
        (*frames)++;
        if (seq0 < 0) {
            seq0 = m.seq;
            base = m.tick; /* the first frame's first tick (low 8 bits) */
        } else {
            const uint32_t step = (uint32_t)((m.seq - (uint16_t)last) & 0xFFFFU);
            if (step != 1U) {
                (*gaps)++;
            }
            k += step;
        }
        last = m.seq;
        for (uint32_t i = 0U; i < 2U; ++i) {
            const uint32_t tick = base + 2U * k + i;
            if (tick < nticks) {
                t[tick].s = m.s[i];
                t[tick].mode = m.mode;
                t[tick].fault = m.fault;
                t[tick].have = 1U;
            }
        }
    }
    fclose(f);
    return t;
}

const char *pil_first_field(const pil_tlm_t *a, const pil_tlm_t *b, long *va, long *vb)
{
#define S_F(name)                                                                                    \
    if (a->s.name != b->s.name) {                                                                    \
        *va = (long)a->s.name;                                                                       \
        *vb = (long)b->s.name;                                                                       \
        return #name;                                                                                \
    }
    S_F(f_ref) S_F(fm_l) S_F(fm_r) S_F(fraw_l) S_F(fraw_r) S_F(theta) S_F(theta_ref) S_F(r_l) S_F(r_r)
    S_F(pmax_l) S_F(pmax_r) S_F(p_l) S_F(p_r) S_F(p_diff) S_F(p_as) S_F(p_ao) S_F(i_l) S_F(i_r) S_F(limits)
#undef S_F
    if (a->mode != b->mode || a->fault != b->fault) {
        *va = (long)a->mode * 100 + a->fault;
        *vb = (long)b->mode * 100 + b->fault;
        return "mode*100+fault";
    }
    return NULL;
}

