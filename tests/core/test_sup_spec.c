/* The supervisor (sup_supervisor.c) against its specification: an
 * independent model of docs/safety.md ("States", requirements S1-S5, the
 * "Rotation" paragraph and the "Faults, bounds and measured detection"
 * table), written from the document, not from the C code. Both run side by
 * side over random input streams built to reach every fault, every request
 * in every state, the debounces' ends and the boundary values of every
 * compare. After every tick the firmware must agree with the model on what
 * the specification defines: heater output allowed (and never outside
 * RUNNING with nothing latched, S1/S3), the state, the latched fault set,
 * the first fault, the per-fault counters and the refused-request count;
 * and, measured on the input stream itself (not on the model), every fault
 * whose cause has been present for its table bound must be latched (S2).
 *
 * CI size: SUP_SPEC_RUNS runs of SUP_SPEC_TICKS ticks (12 M ticks, about a
 * second). A long run: SMA_SUP_SPEC_RUNS=300000 (1.2e9 ticks) in the
 * environment, e.g. `SMA_SUP_SPEC_RUNS=300000 ctest --test-dir /tmp/sb -R
 * core/test_sup_spec -V`; SMA_SUP_SPEC_SEED picks another stream. */
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "core_test_util.h"
#include "ctl_config.h"
#include "q.h"
#include "sup_supervisor.h"

#define SUP_SPEC_RUNS 3000U
#define SUP_SPEC_TICKS 4000U

/* The rotation's period P (docs/safety.md, Rotation). */
#define M_P 4U

/* ---- the model: docs/safety.md ---- */

typedef struct {
    uint8_t state;          /* sup_state_t */
    uint8_t first;          /* first latched fault */
    uint8_t seq_seen;       /* last request sequence number taken */
    uint8_t pending;        /* a request that arrived during boot */
    bool started;           /* the first tick after the reset has run */
    uint32_t latched;
    uint16_t counter[SUP_F_COUNT];
    uint16_t refused;
    uint32_t tick;          /* ticks since the reset, the first is 1 */
    /* the last tick's readings (every-tick checks compare with them) */
    int32_t enc_last;
    uint16_t lc_last[2], v_last[2], dac_last[2];
    uint32_t stale_run;     /* consecutive ticks flagged stale */
    uint32_t frozen_run;    /* consecutive ticks with all four codes as the last tick's */
    bool dac_moved;         /* the DAC changed during that run */
    /* consecutive checks (the group's turns) that saw the condition */
    uint32_t open_n[2], short_n[2], hot_n[2], resp_n[2], vsup_n;
    uint32_t ka_seen;       /* the keepalive number the last check saw */
    uint32_t ka_stamp;      /* the tick of that check, or of the arm */
    bool cleared;           /* this tick honoured a clear */
} m_t;

static uint32_t m_bit(unsigned f) { return 1UL << f; }

/* Faults 16 and 17 are latched at boot from the reset's reason. */
static void m_init(m_t *m, uint8_t boot)
{
    memset(m, 0, sizeof *m);
    m->state = SUP_BOOT;
    m->first = SUP_F_NONE;
    static const unsigned f[2] = {SUP_F_WDG_RESET, SUP_F_HARDFAULT};
    for (unsigned i = 0U; i < 2U; ++i) {
        if ((boot & (1U << i)) != 0U) {
            m->latched |= m_bit(f[i]);
            m->counter[f[i]] = 1U;
            if (m->first == SUP_F_NONE) {
                m->first = (uint8_t)f[i];
            }
        }
    }
}

/* k = ceil((w - 1) / P) + 1 consecutive checks for a debounce of w ticks. */
static uint32_t m_checks(uint32_t w)
{
    return (w <= 1U) ? 1U : ((w - 1U + M_P - 1U) / M_P) + 1U;
}

/* The table's bound B(w) = P k. */
static uint32_t m_bound(uint32_t w)
{
    return M_P * m_checks(w);
}

/* The supply reading of a code (the sense's gain, V per code, Q32). */
static int32_t m_vsup(const sup_cfg_t *c, uint16_t code)
{
    return q_sat32(q_rshift64_sym((int64_t)code * c->vsup_gain_q32, 16U));
}

static bool m_supply_out(const sup_cfg_t *c, uint16_t code)
{
    const int32_t v = m_vsup(c, code);
    return (v < c->vsup_min_q16) || (v > c->vsup_max_q16);
}

/* The rows' conditions, per wire. R = -1: no measurable current. */
static bool m_wire_open(const sup_cfg_t *c, int32_t r) { return r > c->r_open_q16; }
static bool m_wire_short(const sup_cfg_t *c, int32_t r) { return r >= 0 && r < c->r_short_q16; }
static bool m_hot(const sup_cfg_t *c, int32_t r, int32_t p)
{
    return r >= 0 && r < c->r_hot_q16 && p > c->p_hot_q22;
}
static bool m_dead(const sup_cfg_t *c, int32_t fm, int32_t p)
{
    return p >= c->p_resp_q22 && fm < c->f_resp_q22;
}
static bool m_over(const sup_cfg_t *c, int32_t f)
{
    return (int64_t)f >= c->fover_q22 || (int64_t)f <= -(int64_t)c->fover_q22;
}
/* The top rail from more than sup.lc_jump below sup.fover (filtered). */
static bool m_lc_open(const sup_cfg_t *c, uint16_t code, int32_t fm, bool started)
{
    return code == 0xFFFFU && started && (int64_t)fm < (int64_t)c->fover_q22 - c->lc_jump_q22;
}
static bool m_enc_bad(const sup_cfg_t *c, int32_t count, int32_t last)
{
    const int64_t d = (int64_t)count - last;
    return d > c->enc_max_step || d < -(int64_t)c->enc_max_step;
}

/* Keepalive: no new number for K ticks since the stamp, while the board
 * may heat (ARMED, RUNNING) or the timeout is latched. */
static bool m_ka_late(const m_t *m, const sup_cfg_t *c)
{
    return c->keepalive_ticks != 0U && (m->tick - m->ka_stamp) >= c->keepalive_ticks;
}

/* A consecutive count: one more while cond holds, else 0. */
static uint32_t m_run(uint32_t n, bool cond) { return cond ? n + 1U : 0U; }

/* The faults a clear does not wait for: events, and the causes that
 * cannot be judged with the heaters off (docs/safety.md, Rotation: a clear
 * is judged on the causes present now). */
#define M_TRANSIENT (m_bit(SUP_F_ENC_GLITCH) | m_bit(SUP_F_WIRE_OPEN) | m_bit(SUP_F_WIRE_SHORT) | \
                     m_bit(SUP_F_OVERTEMP) | m_bit(SUP_F_NO_RESPONSE) |                         \
                     m_bit(SUP_F_ISR_OVERRUN) | m_bit(SUP_F_WDG_RESET) | m_bit(SUP_F_HARDFAULT))

static void m_latch(m_t *m, uint32_t cause)
{
    for (unsigned f = 1U; f < (unsigned)SUP_F_COUNT; ++f) {
        if ((cause & m_bit(f)) != 0U && (m->latched & m_bit(f)) == 0U) {
            if (m->counter[f] != UINT16_MAX) {
                m->counter[f]++;
            }
            if (m->first == SUP_F_NONE) {
                m->first = (uint8_t)f; /* the lowest of a tick's new faults */
            }
        }
    }
    m->latched |= cause;
}

static void m_refuse(m_t *m)
{
    if (m->refused != UINT16_MAX) {
        m->refused++;
    }
}

/* A request acted on; present: the causes present now (for a clear). */
static void m_request(m_t *m, const sup_in_t *in, uint8_t req, uint32_t present)
{
    if (req == SUP_REQ_ESTOP) {
        /* latched as any fault, and counted at every request (latched
         * already or not: docs/safety.md, the counters) */
        if ((m->latched & m_bit(SUP_F_ESTOP)) != 0U && m->counter[SUP_F_ESTOP] != UINT16_MAX) {
            m->counter[SUP_F_ESTOP]++;
        }
        m_latch(m, m_bit(SUP_F_ESTOP));
    } else if (req == SUP_REQ_ARM) {
        if (m->state == SUP_DISARMED && m->latched == 0U && (in->cmd->link & SUP_LINK_UNCAL) == 0U) {
            m->state = SUP_ARMED;
            m->ka_stamp = m->tick;
        } else {
            m_refuse(m);
        }
    } else if (req == SUP_REQ_DISARM) {
        if (m->state == SUP_ARMED || m->state == SUP_RUNNING) {
            m->state = SUP_DISARMED;
        }
    } else if (req == SUP_REQ_CLEAR) {
        if ((m->latched & present & ~M_TRANSIENT) == 0U) {
            m->cleared = true;
            m->latched = 0U;
            m->first = SUP_F_NONE;
            if (m->state == SUP_FAULT || m->state == SUP_ESTOP) {
                m->state = SUP_DISARMED;
            }
        } else {
            m_refuse(m);
        }
    } else {
        /* no request, or a code that is none */
    }
}

/* One tick: detect, latch, requests, state. Returns heater allowed. */
static uint8_t m_step(m_t *m, const sup_cfg_t *c, const sup_in_t *in)
{
    const ctl_raw_t *raw = in->raw;
    const tlm_snapshot_t *tlm = in->tlm;
    const ctl_cmd_t *cmd = in->cmd;
    m->tick++;
    m->cleared = false;
    uint32_t cause = 0U;
    /* every tick */
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        const uint16_t code = raw->lc_code[ch];
        if (m_over(c, tlm->fraw_q22[ch])) {
            cause |= m_bit(SUP_F_OVERFORCE);
        }
        if (code == 0U) {
            cause |= m_bit(SUP_F_LC_SHORT);
        } else if (m_lc_open(c, code, tlm->fm_q22[ch], m->started)) {
            cause |= m_bit(SUP_F_LC_OPEN);
        } else if (code == 0xFFFFU) {
            cause |= m_bit(SUP_F_OVERFORCE); /* the rail the force reached */
        } else {
            /* inside the rails */
        }
    }
    m->stale_run = m_run(m->stale_run, (raw->status & SUP_ST_ADC_STALE) != 0U);
    if (m->stale_run >= c->stale_ticks) {
        cause |= m_bit(SUP_F_ADC_STALE);
    }
    if (m->started && m_enc_bad(c, raw->enc_count, m->enc_last)) {
        cause |= m_bit(SUP_F_ENC_GLITCH);
    }
    if ((raw->din & SUP_DIN_ESTOP) != 0U) {
        cause |= m_bit(SUP_F_ESTOP);
    }
    if ((raw->din & (SUP_DIN_LIMIT_LO | SUP_DIN_LIMIT_HI)) != 0U) {
        cause |= m_bit(SUP_F_LIMIT);
    }
    if ((cmd->link & SUP_LINK_BUS_OFF) != 0U) {
        cause |= m_bit(SUP_F_BUS_OFF);
    }
    if ((raw->status & SUP_ST_ISR_OVERRUN) != 0U) {
        cause |= m_bit(SUP_F_ISR_OVERRUN);
    }
    /* ADC stuck: every code as the last tick's, the DAC moving */
    const bool frozen = m->started && raw->lc_code[0] == m->lc_last[0] &&
                        raw->lc_code[1] == m->lc_last[1] && raw->v_code[0] == m->v_last[0] &&
                        raw->v_code[1] == m->v_last[1];
    const bool dac_step = in->dac_prev[0] != m->dac_last[0] || in->dac_prev[1] != m->dac_last[1];
    m->dac_moved = frozen && (m->dac_moved || dac_step);
    m->frozen_run = m_run(m->frozen_run, frozen);
    if (c->stuck_ticks != 0U && m->frozen_run >= c->stuck_ticks && m->dac_moved) {
        cause |= m_bit(SUP_F_ADC_STUCK);
    }
    m->enc_last = raw->enc_count;
    memcpy(m->lc_last, raw->lc_code, sizeof m->lc_last);
    memcpy(m->v_last, raw->v_code, sizeof m->v_last);
    memcpy(m->dac_last, in->dac_prev, sizeof m->dac_last);
    /* this tick's group of rotated checks */
    const int32_t *r = tlm->r_fresh_q16;
    const int32_t *p = in->p_prev_q22;
    const uint32_t kw = m_checks(c->wire_ticks);
    switch (m->tick % M_P) {
    case 0U:
        for (unsigned w = 0U; w < 2U; ++w) {
            m->open_n[w] = m_run(m->open_n[w], m_wire_open(c, r[w]));
            m->short_n[w] = m_run(m->short_n[w], m_wire_short(c, r[w]));
            cause |= (m->open_n[w] >= kw) ? m_bit(SUP_F_WIRE_OPEN) : 0U;
            cause |= (m->short_n[w] >= kw) ? m_bit(SUP_F_WIRE_SHORT) : 0U;
        }
        break;
    case 1U:
        for (unsigned w = 0U; w < 2U; ++w) {
            m->hot_n[w] = m_run(m->hot_n[w], m_hot(c, r[w], p[w]));
            cause |= (m->hot_n[w] >= m_checks(c->hot_ticks)) ? m_bit(SUP_F_OVERTEMP) : 0U;
        }
        break;
    case 2U:
        for (unsigned w = 0U; w < 2U; ++w) {
            m->resp_n[w] = m_run(m->resp_n[w], m_dead(c, tlm->fm_q22[w], p[w]));
            cause |= (m->resp_n[w] >= m_checks(c->resp_ticks)) ? m_bit(SUP_F_NO_RESPONSE) : 0U;
        }
        break;
    default:
        if (cmd->keepalive_seq != m->ka_seen) {
            m->ka_seen = cmd->keepalive_seq;
            m->ka_stamp = m->tick;
        } else if (m_ka_late(m, c) &&
                   (m->state == SUP_ARMED || m->state == SUP_RUNNING ||
                    (m->latched & m_bit(SUP_F_KEEPALIVE)) != 0U)) {
            cause |= m_bit(SUP_F_KEEPALIVE);
        } else {
            /* in time, or nothing needs the laptop */
        }
        if (c->vsup_max_q16 > 0) {
            m->vsup_n = m_run(m->vsup_n, m_supply_out(c, raw->vsup_code));
            cause |= (m->vsup_n >= kw) ? m_bit(SUP_F_SUPPLY) : 0U;
        }
        break;
    }
    /* the causes present now, for a clear */
    uint32_t present = cause;
    if (cmd->keepalive_seq == m->ka_seen && m_ka_late(m, c)) {
        present |= m_bit(SUP_F_KEEPALIVE);
    }
    if (c->vsup_max_q16 > 0 && m->vsup_n >= kw && m_supply_out(c, raw->vsup_code)) {
        present |= m_bit(SUP_F_SUPPLY);
    }
    m_latch(m, cause);
    /* requests: one-shot; during boot they wait, an e-stop acts at once */
    uint8_t req = SUP_REQ_NONE;
    if (!m->started) {
        m->seq_seen = cmd->req_seq; /* nothing from before the reset replays */
        m->started = true;
    } else if (cmd->req_seq != m->seq_seen) {
        m->seq_seen = cmd->req_seq;
        req = cmd->req;
    } else {
        /* no new request */
    }
    if (m->state == SUP_BOOT) {
        if (req == SUP_REQ_ESTOP) {
            m_request(m, in, req, present);
        } else if (req != SUP_REQ_NONE) {
            m->pending = req;
        } else {
            /* nothing new */
        }
        if (m->tick >= c->boot_ticks) {
            m->state = SUP_DISARMED;
            const uint8_t q = m->pending;
            m->pending = SUP_REQ_NONE;
            m_request(m, in, q, present);
        }
    } else {
        m_request(m, in, req, present);
    }
    /* the state: a latched fault is FAULT (ESTOP for the e-stop) once
     * booted; ARMED and RUNNING follow the mode */
    if (m->latched != 0U) {
        if (m->state != SUP_BOOT) {
            m->state = ((m->latched & m_bit(SUP_F_ESTOP)) != 0U) ? SUP_ESTOP : SUP_FAULT;
        }
    } else if (m->state == SUP_ARMED || m->state == SUP_RUNNING) {
        m->state = (cmd->mode != 0U) ? SUP_RUNNING : SUP_ARMED;
    } else {
        /* BOOT, DISARMED: only a request moves them */
    }
    return (m->state == SUP_RUNNING) ? 1U : 0U;
}

/* ---- the input streams ---- */


typedef struct {
    ctl_raw_t raw;
    ctl_cmd_t cmd;
    tlm_snapshot_t tlm;
    int32_t p_prev_q22[2];
    uint16_t dac_prev[2];
    uint16_t vsup_ok;  /* a supply code inside the window */
    unsigned kind;     /* the disturbance under way (0: none) */
    unsigned left;     /* its ticks to go */
    bool frozen;       /* the ADC codes hold still (the stuck check counts) */
    bool laptop;       /* keepalives flow */
} env_t;

typedef struct {
    uint64_t rng;
    unsigned latched_by[SUP_F_COUNT]; /* ticks that latched fault f */
    unsigned entered[SUP_ESTOP + 1];  /* ticks that entered each state */
    unsigned clears;                  /* successful clears */
    unsigned ticks;
} gen_t;

static uint32_t s_u32(gen_t *g) { return (uint32_t)(tu_rand(&g->rng) >> 32); }
/* 1 in n */
static bool s_one_in(gen_t *g, uint32_t n) { return (s_u32(g) % n) == 0U; }
static int32_t s_small(gen_t *g, int32_t span)
{
    return (int32_t)(s_u32(g) % (2U * (uint32_t)span + 1U)) - span;
}

/* A value around a threshold of the compare that reads it: the threshold
 * itself and its neighbours, the int32 ends, -1 (R not measurable), 0, or
 * anything. */
static int32_t s_near(gen_t *g, int32_t t)
{
    switch (s_u32(g) % 8U) {
    case 0U: return t;
    case 1U: return (t == INT32_MIN) ? t : t - 1;
    case 2U: return (t == INT32_MAX) ? t : t + 1;
    case 3U: return (int32_t)((uint32_t)t + (uint32_t)s_small(g, 1000));
    case 4U: return (s_u32(g) & 1U) ? INT32_MAX : INT32_MIN;
    case 5U: return (s_u32(g) & 1U) ? -1 : 0;
    case 6U: return (int32_t)((0U - (uint32_t)t) + (uint32_t)s_small(g, 2));
    default: return (int32_t)s_u32(g);
    }
}

static uint16_t s_code(gen_t *g)
{
    static const uint16_t edge[] = {0U, 1U, 2U, 0x7FFFU, 0x8000U, 0xFFFDU, 0xFFFEU, 0xFFFFU};
    return (s_u32(g) & 1U) ? edge[s_u32(g) % 8U] : (uint16_t)s_u32(g);
}

/* A random configuration: the compiled defaults with the debounces short
 * (so that they end inside a run), sometimes the keepalive and the supply
 * window on, every threshold anywhere in its range. The stream switches
 * between two of them as a new parameter set would; the second keeps the
 * first's debounce lengths (s_same_counts), because docs/safety.md defines
 * a debounce of a fixed length, not one whose length changes under way. */
static void s_cfg(gen_t *g, sup_cfg_t *c)
{
    ctl_cfg_t cfg;
    tu_default_cfg(&cfg);
    *c = cfg.sup;
    c->fover_q22 = (int32_t)(2097152U + s_u32(g) % (uint32_t)(9 * 4194304)); /* 0.5..9.5 N */
    c->lc_jump_q22 = (int32_t)(209715U + s_u32(g) % (uint32_t)(9 * 4194304));
    c->stale_ticks = (uint16_t)(1U + s_u32(g) % 4U);
    static const uint16_t stuck[] = {0U, 1U, 2U, 3U, 7U, 40U};
    c->stuck_ticks = stuck[s_u32(g) % 6U];
    c->enc_max_step = (int32_t)(1U + ((s_u32(g) & 1U) ? s_u32(g) % 50U : s_u32(g) % 10000U));
    c->wire_ticks = (uint16_t)(1U + s_u32(g) % 9U);
    c->r_short_q16 = (int32_t)(6554U + s_u32(g) % (uint32_t)(60 * 65536));
    c->r_open_q16 = c->r_short_q16 + (int32_t)(2 * 65536 + s_u32(g) % (uint32_t)(400 * 65536));
    c->r_hot_q16 = (int32_t)(65536U + s_u32(g) % (uint32_t)(300 * 65536));
    c->p_hot_q22 = (int32_t)(419430U + s_u32(g) % (uint32_t)(10 * 4194304));
    c->hot_ticks = 1U + s_u32(g) % 30U;
    c->p_resp_q22 = (int32_t)(41943U + s_u32(g) % (uint32_t)(10 * 4194304));
    c->f_resp_q22 = (int32_t)(s_u32(g) % (uint32_t)(5 * 4194304));
    c->resp_ticks = 1U + s_u32(g) % 30U;
    c->keepalive_ticks = (s_u32(g) & 1U) ? 0U : 1U + s_u32(g) % 60U;
    c->vsup_gain_q32 = (int32_t)(4295U + s_u32(g) % 42949673U); /* 1e-6..0.01 V/code */
    if (s_u32(g) & 1U) {
        c->vsup_min_q16 = 0;
        c->vsup_max_q16 = 0;
    } else {
        c->vsup_min_q16 = (s_u32(g) & 1U) ? 0 : (int32_t)(s_u32(g) % (uint32_t)(30 * 65536));
        c->vsup_max_q16 = c->vsup_min_q16 + 1 + (int32_t)(s_u32(g) % (uint32_t)(50 * 65536));
    }
    c->boot_ticks = (uint16_t)(1U + s_u32(g) % 20U);
    sup_cfg_derive(c);
}

/* Configuration b with a's debounce lengths and boot time. */
static void s_same_counts(sup_cfg_t *b, const sup_cfg_t *a)
{
    b->stale_ticks = a->stale_ticks;
    b->stuck_ticks = a->stuck_ticks;
    b->wire_ticks = a->wire_ticks;
    b->hot_ticks = a->hot_ticks;
    b->resp_ticks = a->resp_ticks;
    b->keepalive_ticks = a->keepalive_ticks;
    b->boot_ticks = a->boot_ticks;
    sup_cfg_derive(b);
}

/* The supply reading of a code, as the supervisor forms it. */
static int32_t s_vsup(const sup_cfg_t *c, uint16_t code)
{
    return q_sat32(q_rshift64_sym((int64_t)code * c->vsup_gain_q32, 16U));
}

/* A healthy board for configuration c: forces well inside the overforce
 * window, codes off the rails, R between the short and open thresholds and
 * not hot, no power that asks for a response, the supply in its window. */
static void s_env_heal(env_t *e, const sup_cfg_t *c)
{
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        e->raw.lc_code[ch] = (uint16_t)(30000U + 1000U * ch);
        e->raw.v_code[ch] = (uint16_t)(3000U + 500U * ch);
        e->tlm.fraw_q22[ch] = 1048576 - 2097152 * (int32_t)ch;
        e->tlm.fm_q22[ch] = 1048576;
        e->tlm.r_fresh_q16[ch] = (c->r_short_q16 / 2) + (c->r_open_q16 / 2);
        e->p_prev_q22[ch] = 0;
    }
    e->raw.status = 0U;
    e->raw.din = 0U;
    e->cmd.link = 0U;
    e->laptop = true;
    e->frozen = false;
    /* the lowest code at or above the window's middle */
    const int32_t mid = (c->vsup_min_q16 / 2) + (c->vsup_max_q16 / 2);
    uint32_t lo = 0U, hi = 0xFFFFU;
    while (lo < hi) {
        const uint32_t m = (lo + hi) / 2U;
        if (s_vsup(c, (uint16_t)m) < mid) {
            lo = m + 1U;
        } else {
            hi = m;
        }
    }
    e->vsup_ok = (uint16_t)lo;
    e->raw.vsup_code = e->vsup_ok;
}

/* A duration: one tick, around a debounce's end, or anything up to 60. */
static unsigned s_len(gen_t *g, unsigned k)
{
    switch (s_u32(g) % 4U) {
    case 0U: return 1U;
    case 1U: return k + (unsigned)(s_u32(g) % 3U);
    case 2U: return (k > 1U) ? k - 1U : 1U;
    default: return 1U + s_u32(g) % 60U;
    }
}

/* Start disturbance kind on a random wire (or both). */
static void s_disturb(gen_t *g, env_t *e, const sup_cfg_t *c)
{
    const unsigned ch = s_u32(g) % 3U; /* 2: both */
    const unsigned lo = (ch == 1U) ? 1U : 0U, hi = (ch == 0U) ? 0U : 1U;
    e->kind = 1U + s_u32(g) % 15U;
    e->left = s_len(g, 4U);
    for (unsigned w = lo; w <= hi; ++w) {
        switch (e->kind) {
        case 1U: e->raw.lc_code[w] = s_code(g); break;
        case 2U: e->tlm.fraw_q22[w] = s_near(g, c->fover_q22); break;
        case 3U:
            e->raw.lc_code[w] = 0xFFFFU;
            e->tlm.fm_q22[w] = s_near(g, q_sub(c->fover_q22, c->lc_jump_q22));
            break;
        case 4U:
            e->raw.status = (uint8_t)(s_u32(g) & 0xFFU);
            e->left = s_len(g, c->stale_ticks);
            break;
        case 5U: e->raw.din = (uint8_t)(s_u32(g) & 0xFFU); break;
        case 6U: e->cmd.link = (uint8_t)(s_u32(g) & 0xFFU); break;
        case 7U: {
            const int32_t m = c->enc_max_step;
            const int32_t d = (s_u32(g) & 1U) ? m + s_small(g, 1) : -m + s_small(g, 1);
            e->raw.enc_count = s_one_in(g, 8U)
                                   ? s_near(g, INT32_MAX)
                                   : (int32_t)((uint32_t)e->raw.enc_count + (uint32_t)d);
            e->left = 1U;
            break;
        }
        case 8U:
            e->tlm.r_fresh_q16[w] = s_near(g, c->r_open_q16);
            e->left = s_len(g, c->wire_ticks);
            break;
        case 9U:
            e->tlm.r_fresh_q16[w] = s_near(g, c->r_short_q16);
            e->left = s_len(g, c->wire_ticks);
            break;
        case 10U:
            e->tlm.r_fresh_q16[w] = s_near(g, c->r_hot_q16);
            e->p_prev_q22[w] = s_near(g, c->p_hot_q22);
            e->left = s_len(g, c->hot_ticks);
            break;
        case 11U:
            e->p_prev_q22[w] = s_near(g, c->p_resp_q22);
            e->tlm.fm_q22[w] = s_near(g, c->f_resp_q22);
            e->left = s_len(g, c->resp_ticks);
            break;
        case 12U: e->frozen = true; e->left = s_len(g, c->stuck_ticks + 1U); break;
        case 13U: e->laptop = false; e->left = s_len(g, c->keepalive_ticks); break;
        case 14U: e->raw.vsup_code = s_code(g); e->left = s_len(g, c->wire_ticks); break;
        default: e->raw.v_code[w] = s_code(g); break;
        }
    }
}

/* One tick's inputs: a healthy board that now and then suffers one
 * disturbance (a value at or around the threshold that reads it, held for
 * one tick, around its debounce or longer), with live ADC noise, a moving
 * DAC and encoder, and requests that mostly make sense in the state the
 * board is in (so that it runs), sometimes not. */
static void s_env_step(gen_t *g, env_t *e, const sup_cfg_t *c, uint8_t state)
{
    if (e->kind != 0U) {
        if (--e->left == 0U) {
            e->kind = 0U;
            s_env_heal(e, c);
        }
    } else if (s_one_in(g, 200U)) {
        s_disturb(g, e, c);
    } else if (s_one_in(g, 2000U)) {
        s_env_heal(e, c); /* e.g. after a change of parameter set */
    }
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        if (!e->frozen) {
            e->raw.lc_code[ch] ^= 1U;
            e->raw.v_code[ch] ^= (uint16_t)(1U + (s_u32(g) & 1U));
        }
        if (s_one_in(g, 20U)) {
            e->dac_prev[ch] = (uint16_t)(e->dac_prev[ch] + (uint16_t)s_small(g, 2));
        }
        if (s_one_in(g, 5U)) {
            e->tlm.fm_q22[ch] ^= 1;
        }
    }
    if (e->kind != 7U) {
        e->raw.enc_count = (int32_t)((uint32_t)e->raw.enc_count + (uint32_t)s_small(g, 1));
    }
    if (s_one_in(g, 300U)) {
        e->cmd.mode = (s_u32(g) & 1U) ? (uint8_t)(s_u32(g) % 5U) : 1U;
    }
    if (s_one_in(g, 30U)) {
        uint8_t q;
        const uint32_t x = s_u32(g) % 16U;
        if (x < 11U) {
            q = (state == SUP_DISARMED) ? SUP_REQ_ARM
                : (state == SUP_FAULT || state == SUP_ESTOP) ? SUP_REQ_CLEAR
                : (x < 2U) ? SUP_REQ_DISARM : SUP_REQ_NONE;
        } else {
            static const uint8_t req[] = {SUP_REQ_ESTOP, SUP_REQ_CLEAR, SUP_REQ_ARM,
                                          SUP_REQ_DISARM, 9U};
            q = req[x - 11U];
        }
        if (q != SUP_REQ_NONE || s_one_in(g, 4U)) {
            e->cmd.req = q;
            e->cmd.req_seq++;
        }
    }
    if (e->laptop && s_one_in(g, 4U)) {
        e->cmd.keepalive_seq++;
    }
    if (s_one_in(g, 10000U)) {
        e->cmd.keepalive_seq = s_u32(g);
    }
    e->cmd.ref_q22 = (int32_t)s_u32(g); /* not read */
}

static void s_in(env_t *e, sup_in_t *in)
{
    in->raw = &e->raw;
    in->cmd = &e->cmd;
    in->tlm = &e->tlm;
    in->p_prev_q22 = e->p_prev_q22;
    in->dac_prev = e->dac_prev;
}

/* ---- the bounds, measured on the stream ---- */

/* How long each fault's cause has been present, tick by tick, from the
 * stream alone (docs/safety.md's table: "counted from the first tick the
 * cause is present"); per wire for the rotated checks. */
typedef struct {
    uint32_t held[SUP_F_COUNT][2];
    uint32_t ka_last;   /* the tick of the last keepalive or arm */
    bool ka_armed;      /* ARMED or RUNNING at every tick since */
    bool started;
    int32_t enc_last;
    uint16_t lc_last[2], v_last[2], dac_last[2];
    bool moved;
} b_t;

/* The table's bound for fault f, in ticks. */
static uint32_t b_bound(const sup_cfg_t *c, unsigned f)
{
    switch (f) {
    case SUP_F_ADC_STALE: return c->stale_ticks;
    case SUP_F_ADC_STUCK: return (uint32_t)c->stuck_ticks + 1U;
    case SUP_F_WIRE_OPEN:
    case SUP_F_WIRE_SHORT:
    case SUP_F_SUPPLY: return m_bound(c->wire_ticks);
    case SUP_F_OVERTEMP: return m_bound(c->hot_ticks);
    case SUP_F_NO_RESPONSE: return m_bound(c->resp_ticks);
    case SUP_F_KEEPALIVE: {
        const uint32_t k = c->keepalive_ticks;
        return M_P * ((k + M_P - 1U) / M_P) + M_P - 1U;
    }
    default: return 1U;
    }
}

/* This tick's causes, per wire (bit w of the answer). */
static unsigned b_cause(const b_t *b, const sup_cfg_t *c, const sup_in_t *in, unsigned f)
{
    const ctl_raw_t *raw = in->raw;
    const tlm_snapshot_t *tlm = in->tlm;
    unsigned any = 0U;
    for (unsigned w = 0U; w < 2U; ++w) {
        const uint16_t code = raw->lc_code[w];
        const int32_t r = tlm->r_fresh_q16[w];
        const int32_t p = in->p_prev_q22[w];
        bool on;
        switch (f) {
        case SUP_F_OVERFORCE:
            on = m_over(c, tlm->fraw_q22[w]) ||
                 (code == 0xFFFFU && !m_lc_open(c, code, tlm->fm_q22[w], b->started));
            break;
        case SUP_F_LC_OPEN: on = m_lc_open(c, code, tlm->fm_q22[w], b->started); break;
        case SUP_F_LC_SHORT: on = code == 0U; break;
        case SUP_F_ADC_STALE: on = (raw->status & SUP_ST_ADC_STALE) != 0U; break;
        case SUP_F_ENC_GLITCH: on = b->started && m_enc_bad(c, raw->enc_count, b->enc_last); break;
        case SUP_F_WIRE_OPEN: on = m_wire_open(c, r); break;
        case SUP_F_WIRE_SHORT: on = m_wire_short(c, r); break;
        case SUP_F_OVERTEMP: on = m_hot(c, r, p); break;
        case SUP_F_NO_RESPONSE: on = m_dead(c, tlm->fm_q22[w], p); break;
        case SUP_F_LIMIT: on = (raw->din & (SUP_DIN_LIMIT_LO | SUP_DIN_LIMIT_HI)) != 0U; break;
        case SUP_F_ESTOP: on = (raw->din & SUP_DIN_ESTOP) != 0U; break;
        case SUP_F_BUS_OFF: on = (in->cmd->link & SUP_LINK_BUS_OFF) != 0U; break;
        case SUP_F_ISR_OVERRUN: on = (raw->status & SUP_ST_ISR_OVERRUN) != 0U; break;
        case SUP_F_SUPPLY: on = c->vsup_max_q16 > 0 && m_supply_out(c, raw->vsup_code); break;
        default: on = false; break; /* stuck and keepalive: b_step */
        }
        any |= on ? (1U << w) : 0U;
    }
    return any;
}

/* One tick of the stream: update the held counts; fail if a fault held
 * for its bound is not latched after the tick (s: the firmware after it,
 * lat0: its latched set before); worst[f]: the longest detection of f
 * (ticks from the first with the cause to the latching one). A clear (cleared)
 * restarts every count at the next tick: a transient fault is cleared with
 * its cause still present and is detected again within its bound. */
static void b_step(b_t *b, const sup_cfg_t *c, const sup_in_t *in, const sup_t *s,
                   uint32_t lat0, uint32_t tick, unsigned run, uint32_t *worst, bool cleared)
{
    const ctl_raw_t *raw = in->raw;
    for (unsigned f = 1U; f < (unsigned)SUP_F_COUNT; ++f) {
        const unsigned on = b_cause(b, c, in, f);
        for (unsigned w = 0U; w < 2U; ++w) {
            b->held[f][w] = ((on >> w) & 1U) ? b->held[f][w] + 1U : 0U;
        }
    }
    /* stuck: held from the first tick of the frozen value, while the DAC
     * has moved since */
    const bool frozen = b->started && memcmp(raw->lc_code, b->lc_last, sizeof b->lc_last) == 0 &&
                        memcmp(raw->v_code, b->v_last, sizeof b->v_last) == 0;
    const bool dac = memcmp(in->dac_prev, b->dac_last, sizeof b->dac_last) != 0;
    b->moved = frozen && (b->moved || dac);
    b->held[SUP_F_ADC_STUCK][0] = frozen ? b->held[SUP_F_ADC_STUCK][0] + 1U : 0U;
    const uint32_t stuck_held = (b->moved && c->stuck_ticks != 0U)
                                    ? b->held[SUP_F_ADC_STUCK][0] + 1U : 0U;
    for (unsigned f = 1U; f < (unsigned)SUP_F_COUNT && !cleared; ++f) {
        uint32_t h = (b->held[f][0] > b->held[f][1]) ? b->held[f][0] : b->held[f][1];
        if (f == (unsigned)SUP_F_ADC_STUCK) {
            h = stuck_held;
        } else if (f == (unsigned)SUP_F_KEEPALIVE) {
            h = (b->ka_armed && c->keepalive_ticks != 0U) ? tick - b->ka_last : 0U;
        } else if (f == (unsigned)SUP_F_WDG_RESET || f == (unsigned)SUP_F_HARDFAULT) {
            h = 0U;
        } else {
            /* the held count itself */
        }
        if ((s->latched & ~lat0 & m_bit(f)) != 0U && h > worst[f]) {
            worst[f] = h;
        }
        if (h >= b_bound(c, f) && (s->latched & m_bit(f)) == 0U) {
            print_error("run %u tick %u: %s held %u ticks (bound %u) and not latched\n", run,
                        (unsigned)tick, sup_fault_name(f), (unsigned)h,
                        (unsigned)b_bound(c, f));
            fail();
        }
    }
    b->started = true;
    b->enc_last = raw->enc_count;
    memcpy(b->lc_last, raw->lc_code, sizeof b->lc_last);
    memcpy(b->v_last, raw->v_code, sizeof b->v_last);
    memcpy(b->dac_last, in->dac_prev, sizeof b->dac_last);
    if (cleared) {
        memset(b->held, 0, sizeof b->held);
        b->moved = false;
    }
}

/* The keepalive's time runs from the last new number or arm (fresh) while
 * the board stays ARMED or RUNNING (armed, after the tick). */
static void b_keepalive(b_t *b, uint32_t tick, bool fresh, bool armed)
{
    if (fresh) {
        b->ka_last = tick;
        b->ka_armed = armed;
    } else if (!armed) {
        b->ka_armed = false;
    } else {
        /* the time runs on */
    }
}

/* ---- the comparison ---- */

typedef struct {
    gen_t g;
    unsigned req_in[8][SUP_ESTOP + 1]; /* requests acted on, by kind and state */
    uint32_t worst[SUP_F_COUNT];       /* the longest detection of each fault */
} cov_t;

static void s_agree(const sup_t *s, const m_t *m, uint8_t out, uint8_t mout, unsigned run,
                    unsigned t)
{
    const bool ok = out == mout && s->state == m->state && s->latched == m->latched &&
                    s->first_fault == m->first &&
                    memcmp(s->counter, m->counter, sizeof m->counter) == 0 &&
                    s->events[SUP_EV_REQ_REFUSED] == m->refused;
    /* S1/S3: output only in RUNNING with nothing latched */
    const bool safe = out == 0U || (s->state == SUP_RUNNING && s->latched == 0U);
    if (!ok || !safe) {
        print_error("run %u tick %u: firmware out %u state %u latched %08x first %u refused %u; "
                    "spec out %u state %u latched %08x first %u refused %u\n",
                    run, t, out, s->state, (unsigned)s->latched, s->first_fault,
                    s->events[SUP_EV_REQ_REFUSED], mout, m->state, (unsigned)m->latched,
                    m->first, m->refused);
        for (unsigned f = 0U; f < (unsigned)SUP_F_COUNT; ++f) {
            if (s->counter[f] != m->counter[f]) {
                print_error("counter %s: firmware %u, spec %u\n", sup_fault_name(f),
                            s->counter[f], m->counter[f]);
            }
        }
        fail();
    }
}

static void s_run(cov_t *v, unsigned run, unsigned ticks)
{
    gen_t *g = &v->g;
    sup_cfg_t cfgs[2];
    s_cfg(g, &cfgs[0]);
    s_cfg(g, &cfgs[1]);
    s_same_counts(&cfgs[1], &cfgs[0]);
    unsigned ci = 0U;
    env_t e;
    memset(&e, 0, sizeof e);
    e.cmd.mode = 1U;
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        e.dac_prev[ch] = 380U;
    }
    s_env_heal(&e, &cfgs[ci]);
    sup_t s;
    m_t m;
    b_t b;
    const uint8_t boot = (uint8_t)(s_one_in(g, 4U) ? (s_u32(g) & 3U) : 0U);
    sup_init(&s, boot);
    m_init(&m, boot);
    memset(&b, 0, sizeof b);
    s_agree(&s, &m, 0U, 0U, run, 0U);
    uint32_t tick = 0U; /* ticks since the last reset */
    for (unsigned t = 1U; t <= ticks; ++t) {
        if (t == 1U || s_one_in(g, 3000U)) {
            /* a reset: the first ticks after it, sometimes on a bad input
             * (the checks against the last tick must skip the first) */
            if (t != 1U) {
                const uint8_t bf = (uint8_t)(s_u32(g) & 3U);
                sup_init(&s, bf);
                m_init(&m, bf);
                memset(&b, 0, sizeof b);
                tick = 0U;
            }
            if (s_u32(g) & 1U) {
                s_disturb(g, &e, &cfgs[ci]);
            } else if (s_u32(g) & 1U) {
                /* codes that equal the zeroed last codes of a reset */
                memset(e.raw.lc_code, 0, sizeof e.raw.lc_code);
                memset(e.raw.v_code, 0, sizeof e.raw.v_code);
                e.frozen = true;
                e.kind = 12U;
                e.left = 3U;
            }
        }
        if (s_one_in(g, 3000U)) {
            ci ^= 1U; /* a new parameter set */
        }
        const sup_cfg_t *c = &cfgs[ci];
        const uint32_t ka0 = e.cmd.keepalive_seq;
        const uint8_t rs0 = e.cmd.req_seq;
        s_env_step(g, &e, c, m.state);
        sup_in_t in;
        s_in(&e, &in);
        tick++;
        const uint32_t lat0 = m.latched;
        const uint8_t st0 = m.state;
        if (rs0 != e.cmd.req_seq && st0 != SUP_BOOT) {
            v->req_in[(e.cmd.req < 8U) ? e.cmd.req : 7U][st0]++;
        }
        const uint8_t out = isr_sup_step(&s, c, &in);
        const uint8_t mout = m_step(&m, c, &in);
        s_agree(&s, &m, out, mout, run, t);
        const bool armed = m.state == SUP_ARMED || m.state == SUP_RUNNING;
        b_keepalive(&b, tick, ka0 != e.cmd.keepalive_seq || (st0 == SUP_DISARMED && armed),
                    armed);
        b_step(&b, c, &in, &s, lat0, tick, run, v->worst, m.cleared);
        for (unsigned f = 0U; f < (unsigned)SUP_F_COUNT; ++f) {
            if (((m.latched & ~lat0) >> f) & 1U) {
                g->latched_by[f]++;
            }
        }
        if (m.state != st0 && m.state <= SUP_ESTOP) {
            g->entered[m.state]++;
        }
        if (m.cleared) {
            g->clears++;
        }
        if (s_one_in(g, 5000U)) {
            const unsigned ev = s_u32(g) % 3U; /* one out of range */
            sup_count_event(&s, ev);
            if (ev == SUP_EV_REQ_REFUSED) {
                m_refuse(&m);
            }
        }
        g->ticks++;
    }
}

static unsigned s_env(const char *name, unsigned dflt)
{
    const char *v = getenv(name);
    return (v != NULL && *v != '\0') ? (unsigned)strtoul(v, NULL, 0) : dflt;
}

static void test_against_spec(void **state)
{
    (void)state;
    static cov_t v;
    memset(&v, 0, sizeof v);
    v.g.rng = 0x9E3779B97F4A7C15ULL ^ (uint64_t)s_env("SMA_SUP_SPEC_SEED", 0U);
    const unsigned runs = s_env("SMA_SUP_SPEC_RUNS", SUP_SPEC_RUNS);
    for (unsigned run = 0U; run < runs; ++run) {
        s_run(&v, run, SUP_SPEC_TICKS);
    }
    print_message("%u ticks as specified; latched by fault:", v.g.ticks);
    for (unsigned f = 1U; f < (unsigned)SUP_F_COUNT; ++f) {
        print_message(" %s %u", sup_fault_name(f), v.g.latched_by[f]);
    }
    print_message("\nstates entered:");
    for (unsigned st = 0U; st <= (unsigned)SUP_ESTOP; ++st) {
        print_message(" %s %u", sup_state_name(st), v.g.entered[st]);
    }
    print_message("; clears %u\nrequests acted on (arm, disarm, clear, estop) by state:",
                  v.g.clears);
    for (unsigned st = SUP_DISARMED; st <= (unsigned)SUP_ESTOP; ++st) {
        print_message(" %s %u/%u/%u/%u", sup_state_name(st), v.req_in[SUP_REQ_ARM][st],
                      v.req_in[SUP_REQ_DISARM][st], v.req_in[SUP_REQ_CLEAR][st],
                      v.req_in[SUP_REQ_ESTOP][st]);
    }
    print_message("\nlongest detection, ticks from the cause (bounds: docs/safety.md):");
    for (unsigned f = 1U; f < (unsigned)SUP_F_COUNT; ++f) {
        /* (the keepalive's time ends with the state it needs, at the
         * latching tick: its bound is checked, its detection not printed) */
        if (f != (unsigned)SUP_F_KEEPALIVE && f != (unsigned)SUP_F_WDG_RESET &&
            f != (unsigned)SUP_F_HARDFAULT) {
            print_message(" %s %u", sup_fault_name(f), (unsigned)v.worst[f]);
        }
    }
    print_message("\n");
    /* The streams reach every fault the tick can latch (watchdog and hard
     * fault come from sup_init's boot flags), every state, every request
     * in every state and the clear. */
    for (unsigned f = 1U; f < (unsigned)SUP_F_COUNT; ++f) {
        if (f != (unsigned)SUP_F_WDG_RESET && f != (unsigned)SUP_F_HARDFAULT) {
            assert_true(v.g.latched_by[f] >= 20U);
        }
    }
    for (unsigned st = 1U; st <= (unsigned)SUP_ESTOP; ++st) {
        assert_true(v.g.entered[st] >= 100U);
        for (unsigned q = SUP_REQ_ARM; q <= SUP_REQ_ESTOP; ++q) {
            assert_true(v.req_in[q][st] >= 10U);
        }
    }
    assert_true(v.g.clears >= 100U);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_against_spec),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
