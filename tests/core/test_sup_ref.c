/* The supervisor's tick (sup_supervisor.c) against its previous definition,
 * kept here as an exact reference: the round-6 supervisor (commit c0d76b7),
 * its logic unchanged, on its own copy of the state (ref_sup_t, the round-6
 * layout). Both run side by side over random input streams built to reach
 * every fault, every request in every state, the debounces' ends and the
 * boundary values of every compare; after every tick the output and every
 * field of the state must be equal. The supervisor's rewrites for the cost
 * model (docs/firmware.md, ISR cost) are bit-identical to it by this test,
 * not only on the runs the other tests happen to make. */
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "core_test_util.h"
#include "ctl_config.h"
#include "q.h"
#include "sup_supervisor.h"

/* The round-6 state, field for field. */
typedef struct {
    uint8_t state;
    uint8_t first_fault;
    uint8_t req_seq_seen;
    uint8_t req_pending;
    uint32_t latched;
    uint16_t counter[SUP_F_COUNT];
    uint16_t events[SUP_EV_COUNT];
    uint32_t stale_n;
    uint32_t tick;
    int32_t enc_prev;
    uint32_t prev_codes[3];
    uint32_t stuck;
    uint32_t ka_seq;
    uint32_t ka_tick;
    uint32_t wire_open_n[2], wire_short_n[2];
    uint32_t hot_n[2], resp_n[2];
    uint32_t vsup_n;
    uint8_t primed;
} ref_sup_t;

/* ---- the reference: sup_supervisor.c of commit c0d76b7 ---- */

/* The keepalive's age (now - the stamp of the last new sequence number) is
 * held here while it counts: far above any timeout in ticks
 * (sup.keepalive_s 600 s at 20 kHz is 1.2e7), far below the 2^32 at
 * which now - stamp would wrap. */
#define R_AGE_MAX 0x40000000UL

/* ref_sup_t.stuck: the frozen-tick count and the DAC-moved flag. */
#define R_STUCK_N 0x7FFFFFFFUL
#define R_STUCK_MOVED 0x80000000UL


/* Fault f's bit in the latched mask. */
static uint32_t r_bit(sup_fault_t f)
{
    return (uint32_t)1U << (uint32_t)f;
}

static void ref_init(ref_sup_t *s, uint8_t boot_flags)
{
    memset(s, 0, sizeof *s);
    s->state = SUP_BOOT;
    /* A watchdog or hard-fault reset is reported at the next boot and must
     * be cleared on purpose (issue: 'reported at the next boot'). */
    if ((boot_flags & SUP_BOOT_WDG) != 0U) {
        s->latched |= 1UL << SUP_F_WDG_RESET;
        s->first_fault = SUP_F_WDG_RESET;
        s->counter[SUP_F_WDG_RESET] = 1U;
    }
    if ((boot_flags & SUP_BOOT_HARDFAULT) != 0U) {
        s->latched |= 1UL << SUP_F_HARDFAULT;
        if (s->first_fault == SUP_F_NONE) {
            s->first_fault = SUP_F_HARDFAULT;
        }
        s->counter[SUP_F_HARDFAULT] = 1U;
    }
}

static void ref_count_event(ref_sup_t *s, unsigned ev)
{
    if (ev < SUP_EV_COUNT && s->events[ev] != UINT16_MAX) {
        s->events[ev]++;
    }
}

/* Debounce: n counts the consecutive ticks (or checks) cond has held, up
 * to k (the count is only ever compared with k, so it need not go
 * further); returns bit once it has held k of them. k >= 1 (s_checks; the
 * parameter ranges of sup.stale_ticks), so a 0 count never trips. */
static uint32_t r_seen(uint32_t *n, bool cond, uint32_t k, uint32_t bit)
{
    uint32_t v = 0U;
    if (cond) {
        v = *n;
        if (v < k) {
            v++;
        }
    }
    *n = v;
    return (v >= k) ? bit : 0U;
}

/* Encoder step d = count - last beyond sup.enc_max_step, |d| > max, exactly
 * in 32 bits: d + max > 2 max (unsigned) when d fits in 32 bits, else
 * count - last overflowed and |d| >= 2^31 > max. */
static bool r_enc_bad(int32_t count, int32_t last, int32_t max)
{
    const uint32_t e = (uint32_t)count;
    const uint32_t l = (uint32_t)last;
    const uint32_t step = e - l;
    const uint32_t m = (uint32_t)max;
    return ((step + m) > (2U * m)) || ((((e ^ l) & (e ^ step)) & 0x80000000UL) != 0U);
}

/* The 1-tick checks, classified: called only on a tick where the fast
 * test in isr_sup_step saw one of them (or the stale count) not clear, so
 * a healthy tick never pays for the branches. */
static uint32_t r_inputs(ref_sup_t *s, const sup_cfg_t *c, const sup_in_t *in)
{
    const ctl_raw_t *raw = in->raw;
    const tlm_snapshot_t *tlm = in->tlm;
    uint32_t cause = 0U;
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        /* Load cells, bound 1 tick: the unfiltered force, so the filter's
         * lag cannot delay the trip (thesis B.2: 9 N). A top-rail code
         * reached from below fover - jump in one tick is an open bridge
         * (a real force rises at most ~0.01 N per tick, 50 N/s, 6.3.2); the
         * bottom rail is a short (a wire cannot push 9 N). */
        if (raw->lc_code[ch] == 0U) {
            cause |= r_bit(SUP_F_LC_SHORT);
        } else if (raw->lc_code[ch] == 0xFFFFU) {
            if ((s->primed != 0U) &&
                (tlm->fm_q22[ch] < q_sub(c->fover_q22, c->lc_jump_q22))) {
                cause |= r_bit(SUP_F_LC_OPEN);
            } else {
                cause |= r_bit(SUP_F_OVERFORCE);
            }
        } else {
            /* a code inside the rails: only the force test below */
        }
        if ((tlm->fraw_q22[ch] >= c->fover_q22) || (tlm->fraw_q22[ch] <= -c->fover_q22)) {
            cause |= r_bit(SUP_F_OVERFORCE);
        }
    }
    /* ADC stale, bound sup.stale_ticks consecutive flags from the HAL,
     * counted every tick: stale samples blind the overforce check, so this
     * one is not rotated. (The fast test comes here while the count is
     * nonzero, so the clean tick that resets it does too.) */
    cause |= r_seen(&s->stale_n, (raw->status & SUP_ST_ADC_STALE) != 0U, c->stale_ticks,
                    r_bit(SUP_F_ADC_STALE));
    /* Encoder, bound 1 tick: a step beyond sup.enc_max_step counts (not on
     * the first tick: there is no last count). */
    if ((s->primed != 0U) && r_enc_bad(raw->enc_count, s->enc_prev, c->enc_max_step)) {
        cause |= r_bit(SUP_F_ENC_GLITCH);
    }
    /* Inputs, bound 1 tick. */
    if ((raw->din & SUP_DIN_ESTOP) != 0U) {
        cause |= r_bit(SUP_F_ESTOP);
    }
    if ((raw->din & (SUP_DIN_LIMIT_LO | SUP_DIN_LIMIT_HI)) != 0U) {
        cause |= r_bit(SUP_F_LIMIT);
    }
    if ((in->cmd->link & SUP_LINK_BUS_OFF) != 0U) {
        cause |= r_bit(SUP_F_BUS_OFF);
    }
    if ((raw->status & SUP_ST_ISR_OVERRUN) != 0U) {
        cause |= r_bit(SUP_F_ISR_OVERRUN);
    }
    return cause;
}

/* Both wires' counts of a rotated check. Each group first tests whether
 * any wire shows its condition, as one expression (GCC chains the compares
 * with IT), and counts only then: on a healthy board a group is that test
 * and a double store of the zero counts. */
static uint32_t r_pair(uint32_t n[2], bool cond0, bool cond1, uint32_t k, uint32_t bit)
{
    uint32_t cause = 0U;
    if ((!cond0 && !cond1)) {
        n[0] = 0U;
        n[1] = 0U;
    } else {
        cause = r_seen(&n[0], cond0, k, bit) | r_seen(&n[1], cond1, k, bit);
    }
    return cause;
}

/* A current too small to measure R gives R = -1, which must not count:
 * R >= 0 && R < r is the one unsigned compare (uint32_t)R < r for r > 0,
 * and R > r_open implies R >= 0 for r_open > 0 (sup.r_short >= 0.1 ohm,
 * rapid.rt >= 1 ohm, sup.r_open >= 10 ohm by their ranges, ctl_params.h). */
static bool r_below(int32_t r_q16, int32_t lim_q16)
{
    return (uint32_t)r_q16 < (uint32_t)lim_q16;
}

/* Group 0. Wire open / short, bound B(sup.wire_ticks) = 8: only while a
 * current large enough to measure R flows. */
static uint32_t r_wire(ref_sup_t *s, const sup_cfg_t *c, const tlm_snapshot_t *tlm)
{
    const int32_t r0 = tlm->r_fresh_q16[0];
    const int32_t r1 = tlm->r_fresh_q16[1];
    uint32_t cause = 0U;
    if (((r0 <= c->r_open_q16) && (r1 <= c->r_open_q16) &&
                  !r_below(r0, c->r_short_q16) && !r_below(r1, c->r_short_q16))) {
        s->wire_open_n[0] = 0U;
        s->wire_open_n[1] = 0U;
        s->wire_short_n[0] = 0U;
        s->wire_short_n[1] = 0U;
    } else {
        cause = r_pair(s->wire_open_n, r0 > c->r_open_q16, r1 > c->r_open_q16, c->wire_checks,
                       r_bit(SUP_F_WIRE_OPEN)) |
                r_pair(s->wire_short_n, r_below(r0, c->r_short_q16), r_below(r1, c->r_short_q16),
                       c->wire_checks, r_bit(SUP_F_WIRE_SHORT));
    }
    return cause;
}

/* Group 1. Over-temperature, bound B(sup.hot_s x rate) = 2504: the
 * resistance says the wire has transformed (R < Rt, eq. 6.3's threshold)
 * and it is still being driven above the power that is safe indefinitely
 * (Plo, 0.18 A: eq. 6.3 itself caps a hot wire at exactly that), so its
 * temperature can only climb. */
static uint32_t r_hot(ref_sup_t *s, const sup_cfg_t *c, const int32_t *r_q16, const int32_t *p_q22)
{
    const bool hot0 = r_below(r_q16[0], c->r_hot_q16) && (p_q22[0] > c->p_hot_q22);
    const bool hot1 = r_below(r_q16[1], c->r_hot_q16) && (p_q22[1] > c->p_hot_q22);
    return r_pair(s->hot_n, hot0, hot1, c->hot_checks, r_bit(SUP_F_OVERTEMP));
}

/* Group 2. No response, bound B(sup.resp_s x rate) = 10004: at the
 * datasheet current (0.18 A, 2.92 W for this wire) Flexinol contracts from
 * room temperature in about 1 s (thesis table 6.1); held at >= sup.p_resp
 * for twice that, a wire whose force is still below sup.f_resp is broken
 * or has slipped. (A lower power need not pull at all: a cold wire at 1 W
 * stays below As.) */
static uint32_t r_resp(ref_sup_t *s, const sup_cfg_t *c, const int32_t *fm_q22,
                       const int32_t *p_q22)
{
    const bool dead0 = (p_q22[0] >= c->p_resp_q22) && (fm_q22[0] < c->f_resp_q22);
    const bool dead1 = (p_q22[1] >= c->p_resp_q22) && (fm_q22[1] < c->f_resp_q22);
    return r_pair(s->resp_n, dead0, dead1, c->resp_checks, r_bit(SUP_F_NO_RESPONSE));
}

/* Keepalive: no new keepalive_seq for sup.keepalive_s (0 = off), counted
 * from the check (or the arm) that last saw one. Only a board that may
 * heat needs the laptop: a disarmed board waiting for its first
 * connection does not latch (the age restarts at ARM), a latched timeout
 * stays active until keepalives flow again. */
static bool r_keepalive(const ref_sup_t *s, const sup_cfg_t *c, uint32_t now)
{
    return (c->keepalive_ticks != 0U) && ((now - s->ka_tick) >= c->keepalive_ticks) &&
           ((s->state == (uint8_t)SUP_ARMED) || (s->state == (uint8_t)SUP_RUNNING) ||
            ((s->latched & r_bit(SUP_F_KEEPALIVE)) != 0U));
}

/* Supply voltage outside [sup.vsup_min, sup.vsup_max], where measured. */
static bool r_supply_out(const sup_cfg_t *c, const ctl_raw_t *raw)
{
    const int32_t v = q_sat32(q_rshift64((int64_t)raw->vsup_code * c->vsup_gain_q32, 16U));
    return (v < c->vsup_min_q16) || (v > c->vsup_max_q16);
}

/* Group 3. Keepalive, bound P ceil(K / P) + P - 1 = 503 ticks after the
 * last keepalive for K = sup.keepalive_s x rate = 500: the check sees the
 * new sequence number up to P - 1 ticks late and stamps its own tick, and
 * the timeout comes at the first check K or more ticks after that stamp
 * (this group's turns are P apart). It never comes before K ticks without
 * a keepalive (the stamp is no earlier than the keepalive), and comes
 * K..K + P - 1 ticks after an arm (which stamps its own tick). Supply,
 * bound B(sup.wire_ticks) = 8. */
static uint32_t r_signals(ref_sup_t *s, const sup_cfg_t *c, const sup_in_t *in, uint32_t now)
{
    uint32_t cause = 0U;
    const uint32_t seq = in->cmd->keepalive_seq;
    if (seq != s->ka_seq) {
        s->ka_seq = seq;
        s->ka_tick = now;
    } else if (r_keepalive(s, c, now)) {
        cause |= r_bit(SUP_F_KEEPALIVE);
        /* While latched this fires at every turn: hold the age below
         * R_AGE_MAX so that now - ka_tick cannot wrap and release it. */
        if ((now - s->ka_tick) > R_AGE_MAX) {
            s->ka_tick = now - R_AGE_MAX;
        }
    } else {
        /* keepalives flow, or none is needed now (an unlatched timeout
         * while disarmed: the arm restamps the age) */
    }
    if (c->vsup_max_q16 > 0) {
        cause |= r_seen(&s->vsup_n, r_supply_out(c, in->raw), c->wire_checks,
                        r_bit(SUP_F_SUPPLY));
    }
    return cause;
}

static void r_latch(ref_sup_t *s, uint32_t cause)
{
    /* Only the newly latched bits, lowest first (so first_fault is the
     * lowest code of a tick that latches several). */
    uint32_t fresh = cause & ~s->latched;
    while (fresh != 0U) {
        const unsigned f = (unsigned)__builtin_ctz(fresh);
        fresh &= fresh - 1U;
        if (s->counter[f] != UINT16_MAX) {
            s->counter[f]++;
        }
        if (s->first_fault == (uint8_t)SUP_F_NONE) {
            s->first_fault = (uint8_t)f;
        }
    }
    s->latched |= cause;
}

/* Causes that cannot be re-evaluated with the heaters off (no current, no
 * R) or that are events rather than conditions count as gone: the next arm
 * re-detects them within their bounds. */
#define R_TRANSIENT ((1UL << SUP_F_ENC_GLITCH) | (1UL << SUP_F_WIRE_OPEN) | \
                     (1UL << SUP_F_WIRE_SHORT) | (1UL << SUP_F_OVERTEMP) |  \
                     (1UL << SUP_F_NO_RESPONSE) | (1UL << SUP_F_ISR_OVERRUN) | \
                     (1UL << SUP_F_WDG_RESET) | (1UL << SUP_F_HARDFAULT))

/* The causes present now, for a clear: this tick's every-tick causes and
 * group (cause), and the rotated conditions that are not transient,
 * evaluated on this tick's data: keepalive (no new sequence number since
 * the last check, and the timeout reached) and supply (out of its window
 * now, and for the debounce at the last checks). */
static uint32_t r_present(const ref_sup_t *s, const sup_cfg_t *c, const sup_in_t *in,
                          uint32_t cause)
{
    uint32_t p = cause;
    if ((in->cmd->keepalive_seq == s->ka_seq) && r_keepalive(s, c, s->tick)) {
        p |= r_bit(SUP_F_KEEPALIVE);
    }
    if ((c->vsup_max_q16 > 0) && (s->vsup_n >= c->wire_checks) && r_supply_out(c, in->raw)) {
        p |= r_bit(SUP_F_SUPPLY);
    }
    return p;
}

static void r_request(ref_sup_t *s, const sup_cfg_t *c, const sup_in_t *in, uint8_t req,
                      uint32_t cause)
{
    switch (req) {
    case SUP_REQ_ESTOP:
        s->latched |= 1UL << SUP_F_ESTOP;
        if (s->counter[SUP_F_ESTOP] != UINT16_MAX) {
            s->counter[SUP_F_ESTOP]++;
        }
        if (s->first_fault == SUP_F_NONE) {
            s->first_fault = SUP_F_ESTOP;
        }
        break;
    case SUP_REQ_ARM:
        if (s->state == SUP_DISARMED && s->latched == 0U &&
            (in->cmd->link & SUP_LINK_UNCAL) == 0U) {
            s->state = SUP_ARMED;
            s->ka_tick = s->tick; /* the keepalive age restarts at the arm */
        } else {
            ref_count_event(s, SUP_EV_REQ_REFUSED);
        }
        break;
    case SUP_REQ_DISARM:
        if (s->state == SUP_ARMED || s->state == SUP_RUNNING) {
            s->state = SUP_DISARMED;
        }
        break;
    case SUP_REQ_CLEAR:
        /* Only once every latched cause has gone; never re-arms. */
        if ((s->latched & r_present(s, c, in, cause) & ~R_TRANSIENT) == 0U) {
            s->latched = 0U;
            s->first_fault = SUP_F_NONE;
            if (s->state == SUP_FAULT || s->state == SUP_ESTOP) {
                s->state = SUP_DISARMED;
            }
        } else {
            ref_count_event(s, SUP_EV_REQ_REFUSED);
        }
        break;
    default:
        break;
    }
}

/* A new request outside BOOT. */
static void r_requests(ref_sup_t *s, const sup_cfg_t *c, const sup_in_t *in, uint32_t cause)
{
    s->req_seq_seen = in->cmd->req_seq;
    r_request(s, c, in, in->cmd->req, cause);
}

/* A BOOT tick: requests that arrive while the filters prime wait for the
 * end of boot (an e-stop acts at once). */
static void r_boot(ref_sup_t *s, const sup_cfg_t *c, const sup_in_t *in, uint32_t cause)
{
    const ctl_cmd_t *cmd = in->cmd;
    uint8_t req = (uint8_t)SUP_REQ_NONE;
    if (s->primed == 0U) {
        /* The first tick after a reset adopts the main loop's sequence
         * number without acting on it: a request from before the reset is
         * never replayed. */
        s->req_seq_seen = cmd->req_seq;
        s->primed = 1U;
    } else if (cmd->req_seq != s->req_seq_seen) {
        s->req_seq_seen = cmd->req_seq;
        req = cmd->req;
    } else {
        /* no new request */
    }
    if (req == (uint8_t)SUP_REQ_ESTOP) {
        r_request(s, c, in, req, cause);
    } else if (req != (uint8_t)SUP_REQ_NONE) {
        s->req_pending = req;
    } else {
        /* nothing new */
    }
    if (s->tick >= c->boot_ticks) {
        s->state = (uint8_t)SUP_DISARMED;
        req = s->req_pending;
        s->req_pending = (uint8_t)SUP_REQ_NONE;
        if (req != (uint8_t)SUP_REQ_NONE) {
            r_request(s, c, in, req, cause);
        }
    }
}

/* The rest of a tick that latches, boots, has a request or a latched
 * fault: latch, requests, then the state and the output decision. */
static uint8_t r_tail(ref_sup_t *s, const sup_cfg_t *c, const sup_in_t *in, uint32_t cause)
{
    if (cause != 0U) {
        r_latch(s, cause);
    }
    if (s->state == (uint8_t)SUP_BOOT) {
        r_boot(s, c, in, cause);
    } else if (in->cmd->req_seq != s->req_seq_seen) {
        r_requests(s, c, in, cause);
    } else {
        /* no request */
    }
    uint8_t st = s->state;
    if (s->latched != 0U) {
        if (st != (uint8_t)SUP_BOOT) {
            st = ((s->latched & r_bit(SUP_F_ESTOP)) != 0U) ? (uint8_t)SUP_ESTOP
                                                           : (uint8_t)SUP_FAULT;
        }
    } else if ((st == (uint8_t)SUP_ARMED) || (st == (uint8_t)SUP_RUNNING)) {
        st = (in->cmd->mode != 0U) ? (uint8_t)SUP_RUNNING : (uint8_t)SUP_ARMED;
    } else {
        /* BOOT, DISARMED: no transition without a request */
    }
    s->state = st;
    return (st == (uint8_t)SUP_RUNNING) ? 1U : 0U;
}

static uint8_t ref_step(ref_sup_t *s, const sup_cfg_t *c, const sup_in_t *in)
{
    const ctl_raw_t *raw = in->raw;
    const ctl_cmd_t *cmd = in->cmd;
    const tlm_snapshot_t *tlm = in->tlm;
    const uint32_t now = s->tick + 1U;
    s->tick = now;

    /* The 1-tick checks as one chain of tests, each clear on a healthy
     * tick: HAL flags (stale, overrun) and inputs (e-stop, limits) in one
     * word; the stale count (nonzero until a clean tick resets it); bus-off;
     * either load-cell code on a rail (code - 1 >= 0xFFFE unsigned: 0 or
     * 0xFFFF); either unfiltered force with |F| >= fover (F + fover - 1
     * outside [0, 2 fover - 2] unsigned; fover >= 0.5 N); the encoder step
     * (s_enc_bad). */
    const uint32_t lc = (uint32_t)raw->lc_code[0] | ((uint32_t)raw->lc_code[1] << 16);
    const uint32_t flags = (uint32_t)raw->status | ((uint32_t)raw->din << 8);
    const uint32_t fm1 = c->fover_m1;
    const uint32_t fwin = c->fover_win;
    uint32_t cause = 0U;
    if ((((flags & (SUP_ST_ADC_STALE | SUP_ST_ISR_OVERRUN |
                    (((uint32_t)SUP_DIN_ESTOP | (uint32_t)SUP_DIN_LIMIT_LO |
                      (uint32_t)SUP_DIN_LIMIT_HI)
                     << 8U))) |
          s->stale_n) != 0U) ||
        ((cmd->link & SUP_LINK_BUS_OFF) != 0U) ||
        (((lc & 0xFFFFU) - 1U) >= 0xFFFEU) || (((lc >> 16) - 1U) >= 0xFFFEU) ||
        (((uint32_t)tlm->fraw_q22[0] + fm1) >= fwin) ||
        (((uint32_t)tlm->fraw_q22[1] + fm1) >= fwin) ||
        r_enc_bad(raw->enc_count, s->enc_prev, c->enc_max_step)) {
        cause = r_inputs(s, c, in);
    }
    s->enc_prev = raw->enc_count;

    /* ADC stuck, bound sup.stuck_ticks + 1 = 501, every tick: every
     * converted code identical to the last tick's for that many ticks
     * while the DAC output changed at least once in the meantime (a live
     * channel moves when the current does: a one-code DAC step changes the
     * wire voltage by ~11 ADC codes). Not rotated: a sample every P ticks
     * cannot see a change and its return in between (a DAC dithering by a
     * code every tick, say). On a live board the codes change every tick
     * and the check is one store. */
    const uint32_t vw = (uint32_t)raw->v_code[0] | ((uint32_t)raw->v_code[1] << 16);
    const uint32_t dw = (uint32_t)in->dac_prev[0] | ((uint32_t)in->dac_prev[1] << 16);
    if (((lc ^ s->prev_codes[0]) | (vw ^ s->prev_codes[1])) != 0U) {
        s->stuck = 0U;
    } else if ((s->primed != 0U) && (c->stuck_ticks != 0U)) {
        uint32_t n = s->stuck & R_STUCK_N;
        uint32_t moved = s->stuck & R_STUCK_MOVED;
        if (n < c->stuck_ticks) {
            n++;
        }
        if (dw != s->prev_codes[2]) {
            moved = R_STUCK_MOVED;
        }
        s->stuck = n | moved;
        if ((n >= c->stuck_ticks) && (moved != 0U)) {
            cause |= r_bit(SUP_F_ADC_STUCK);
        }
    } else {
        /* the first tick, or the check is off */
    }
    s->prev_codes[0] = lc;
    s->prev_codes[1] = vw;
    s->prev_codes[2] = dw;

    /* This tick's group of rotated checks. */
    switch (now & (SUP_ROT_TICKS - 1U)) {
    case 0U:
        cause |= r_wire(s, c, tlm);
        break;
    case 1U:
        cause |= r_hot(s, c, tlm->r_fresh_q16, in->p_prev_q22);
        break;
    case 2U:
        cause |= r_resp(s, c, tlm->fm_q22, in->p_prev_q22);
        break;
    default:
        cause |= r_signals(s, c, in, now);
        break;
    }

    /* A healthy tick latches nothing, is past BOOT, has no new request and
     * nothing latched: then the state only follows the mode (ARMED to
     * RUNNING and back; DISARMED stays). */
    const uint8_t st = s->state;
    uint8_t allowed;
    if ((cause != 0U) || (st == (uint8_t)SUP_BOOT) || (cmd->req_seq != s->req_seq_seen) ||
        (s->latched != 0U)) {
        allowed = r_tail(s, c, in, cause);
    } else {
        uint8_t next = st;
        if ((uint8_t)(st - (uint8_t)SUP_ARMED) <= 1U) {
            next = (cmd->mode != 0U) ? (uint8_t)SUP_RUNNING : (uint8_t)SUP_ARMED;
        }
        s->state = next;
        allowed = (next == (uint8_t)SUP_RUNNING) ? 1U : 0U;
    }
    return allowed;
}


/* ---- the harness ---- */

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
} s_env_t;

typedef struct {
    uint64_t rng;
    unsigned latched_by[SUP_F_COUNT]; /* ticks that latched fault f */
    unsigned entered[SUP_ESTOP + 1];  /* ticks that entered each state */
    unsigned clears;                  /* successful clears */
    unsigned ticks;
} s_gen_t;

static uint32_t s_u32(s_gen_t *g) { return (uint32_t)(tu_rand(&g->rng) >> 32); }
/* 1 in n */
static bool s_one_in(s_gen_t *g, uint32_t n) { return (s_u32(g) % n) == 0U; }
static int32_t s_small(s_gen_t *g, int32_t span)
{
    return (int32_t)(s_u32(g) % (2U * (uint32_t)span + 1U)) - span;
}

/* A value around a threshold of the compare that reads it: the threshold
 * itself and its neighbours, the int32 ends, -1 (R not measurable), 0, or
 * anything. */
static int32_t s_near(s_gen_t *g, int32_t t)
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

static uint16_t s_code(s_gen_t *g)
{
    static const uint16_t edge[] = {0U, 1U, 2U, 0x7FFFU, 0x8000U, 0xFFFDU, 0xFFFEU, 0xFFFFU};
    return (s_u32(g) & 1U) ? edge[s_u32(g) % 8U] : (uint16_t)s_u32(g);
}

/* A random configuration: the compiled defaults with the debounces short
 * (so that they end inside a run), sometimes the keepalive and the supply
 * window on, every threshold anywhere in its range. */
static void s_cfg(s_gen_t *g, sup_cfg_t *c)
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

/* The supply reading of a code, as the supervisor forms it. */
static int32_t s_vsup(const sup_cfg_t *c, uint16_t code)
{
    return q_sat32(q_rshift64((int64_t)code * c->vsup_gain_q32, 16U));
}

/* A healthy board for configuration c: forces well inside the overforce
 * window, codes off the rails, R between the short and open thresholds and
 * not hot, no power that asks for a response, the supply in its window. */
static void s_env_heal(s_env_t *e, const sup_cfg_t *c)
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
static unsigned s_len(s_gen_t *g, unsigned k)
{
    switch (s_u32(g) % 4U) {
    case 0U: return 1U;
    case 1U: return k + (unsigned)(s_u32(g) % 3U);
    case 2U: return (k > 1U) ? k - 1U : 1U;
    default: return 1U + s_u32(g) % 60U;
    }
}

/* Start disturbance kind on a random wire (or both). */
static void s_disturb(s_gen_t *g, s_env_t *e, const sup_cfg_t *c)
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
static void s_env_step(s_gen_t *g, s_env_t *e, const sup_cfg_t *c, const ref_sup_t *r)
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
        if (x < 12U) {
            q = (r->state == SUP_DISARMED) ? SUP_REQ_ARM
                : (r->state == SUP_FAULT || r->state == SUP_ESTOP) ? SUP_REQ_CLEAR
                : (x < 2U) ? SUP_REQ_DISARM : SUP_REQ_NONE;
        } else {
            static const uint8_t req[] = {SUP_REQ_ESTOP, SUP_REQ_CLEAR, SUP_REQ_ARM, 9U};
            q = req[x - 12U];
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

static void s_in(s_env_t *e, sup_in_t *in)
{
    in->raw = &e->raw;
    in->cmd = &e->cmd;
    in->tlm = &e->tlm;
    in->p_prev_q22 = e->p_prev_q22;
    in->dac_prev = e->dac_prev;
}

/* Every field of the state, by name: the new layout may differ. */
static void s_same(const sup_t *s, const ref_sup_t *r, unsigned run, unsigned t)
{
    bool ok = (s->state == r->state) && (s->first_fault == r->first_fault) &&
              (s->req_seq_seen == r->req_seq_seen) && (s->req_pending == r->req_pending) &&
              (s->latched == r->latched) &&
              (memcmp(s->counter, r->counter, sizeof r->counter) == 0) &&
              (memcmp(s->events, r->events, sizeof r->events) == 0) &&
              (s->stale_n == r->stale_n) && (s->tick == r->tick) &&
              (s->enc_prev == r->enc_prev) && (s->prev_codes[0] == r->prev_codes[0]) &&
              (s->prev_codes[1] == r->prev_codes[1]) && (s->prev_codes[2] == r->prev_codes[2]) &&
              (s->stuck == r->stuck) && (s->ka_seq == r->ka_seq) && (s->ka_tick == r->ka_tick) &&
              (s->primed == r->primed) && (s->vsup_n == r->vsup_n);
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        ok = ok && (s->wire_open_n[ch] == r->wire_open_n[ch]) &&
             (s->wire_short_n[ch] == r->wire_short_n[ch]) && (s->hot_n[ch] == r->hot_n[ch]) &&
             (s->resp_n[ch] == r->resp_n[ch]);
    }
    if (!ok) {
        print_error("run %u tick %u: state differs (state %u/%u latched %08x/%08x tick %u/%u "
                    "stuck %08x/%08x stale %u/%u)\n",
                    run, t, s->state, r->state, (unsigned)s->latched, (unsigned)r->latched,
                    (unsigned)s->tick, (unsigned)r->tick, (unsigned)s->stuck,
                    (unsigned)r->stuck, (unsigned)s->stale_n, (unsigned)r->stale_n);
        fail();
    }
}

static void s_run(s_gen_t *g, unsigned run, unsigned ticks)
{
    sup_cfg_t cfgs[2];
    s_cfg(g, &cfgs[0]);
    s_cfg(g, &cfgs[1]);
    unsigned ci = 0U;
    s_env_t e;
    memset(&e, 0, sizeof e);
    e.cmd.mode = 1U;
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        e.dac_prev[ch] = 380U;
    }
    s_env_heal(&e, &cfgs[ci]);
    sup_t s;
    ref_sup_t r;
    const uint8_t boot = (uint8_t)(s_one_in(g, 4U) ? (s_u32(g) & 3U) : 0U);
    sup_init(&s, boot);
    ref_init(&r, boot);
    s_same(&s, &r, run, 0U);
    for (unsigned t = 1U; t <= ticks; ++t) {
        if (t == 1U || s_one_in(g, 3000U)) {
            /* a reset: the first ticks after it, sometimes on a bad input
             * (the checks against the last tick must skip the first) */
            if (t != 1U) {
                const uint8_t bf = (uint8_t)(s_u32(g) & 3U);
                sup_init(&s, bf);
                ref_init(&r, bf);
            }
            if (s_u32(g) & 1U) {
                s_disturb(g, &e, &cfgs[ci]);
            } else if (s_u32(g) & 1U) {
                /* codes that equal the state's zeroed last codes */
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
        s_env_step(g, &e, c, &r);
        sup_in_t in;
        s_in(&e, &in);
        const uint32_t lat0 = r.latched;
        const uint8_t st0 = r.state;
        const uint8_t a = isr_sup_step(&s, c, &in);
        const uint8_t b = ref_step(&r, c, &in);
        if (a != b) {
            print_error("run %u tick %u: output %u, reference %u\n", run, t, a, b);
            fail();
        }
        s_same(&s, &r, run, t);
        for (unsigned f = 0U; f < (unsigned)SUP_F_COUNT; ++f) {
            if (((r.latched & ~lat0) >> f) & 1U) {
                g->latched_by[f]++;
            }
        }
        if (r.state != st0 && r.state <= SUP_ESTOP) {
            g->entered[r.state]++;
        }
        if (lat0 != 0U && r.latched == 0U) {
            g->clears++;
        }
        if (s_one_in(g, 5000U)) {
            const unsigned ev = s_u32(g) % 3U; /* one out of range */
            sup_count_event(&s, ev);
            ref_count_event(&r, ev);
            s_same(&s, &r, run, t);
        }
        g->ticks++;
    }
}

static void test_against_reference(void **state)
{
    (void)state;
    s_gen_t g;
    memset(&g, 0, sizeof g);
    g.rng = 0x9E3779B97F4A7C15ULL;
    const unsigned runs = 3000U, ticks = 4000U;
    for (unsigned run = 0U; run < runs; ++run) {
        s_run(&g, run, ticks);
    }
    print_message("%u ticks bit-identical; latched by fault:", g.ticks);
    for (unsigned f = 1U; f < (unsigned)SUP_F_COUNT; ++f) {
        print_message(" %s %u", sup_fault_name(f), g.latched_by[f]);
    }
    print_message("\nstates entered:");
    for (unsigned st = 0U; st <= (unsigned)SUP_ESTOP; ++st) {
        print_message(" %s %u", sup_state_name(st), g.entered[st]);
    }
    print_message("; clears %u\n", g.clears);
    /* The streams reach every fault the tick can latch (watchdog and hard
     * fault come from sup_init's boot flags), every state and the clear. */
    for (unsigned f = 1U; f < (unsigned)SUP_F_COUNT; ++f) {
        if (f != (unsigned)SUP_F_WDG_RESET && f != (unsigned)SUP_F_HARDFAULT) {
            assert_true(g.latched_by[f] >= 20U);
        }
    }
    for (unsigned st = 1U; st <= (unsigned)SUP_ESTOP; ++st) {
        assert_true(g.entered[st] >= 100U);
    }
    assert_true(g.clears >= 100U);
}

/* Both supervisors running on a healthy board (the default parameters). */
static void s_running(sup_cfg_t *c, s_env_t *e, sup_t *s, ref_sup_t *r)
{
    ctl_cfg_t cfg;
    tu_default_cfg(&cfg);
    *c = cfg.sup;
    memset(e, 0, sizeof *e);
    e->cmd.mode = 1U;
    e->dac_prev[0] = 380U;
    e->dac_prev[1] = 381U;
    s_env_heal(e, c);
    sup_init(s, 0U);
    ref_init(r, 0U);
    for (unsigned t = 0U; t <= (unsigned)c->boot_ticks + 1U; ++t) {
        if (t == (unsigned)c->boot_ticks) {
            e->cmd.req = SUP_REQ_ARM;
            e->cmd.req_seq++;
        }
        e->raw.lc_code[0] ^= 1U;
        e->raw.v_code[0] ^= 1U;
        sup_in_t in;
        s_in(e, &in);
        assert_int_equal(isr_sup_step(s, c, &in), ref_step(r, c, &in));
    }
    assert_int_equal(r->state, SUP_RUNNING);
    s_same(s, r, 0U, 0U);
}

/* One tick of both from the same state on the inputs e. */
static void s_one(const sup_cfg_t *c, const s_env_t *e, const sup_t *s0, const ref_sup_t *r0,
                  unsigned id)
{
    sup_t s = *s0;
    ref_sup_t r = *r0;
    s_env_t x = *e;
    sup_in_t in;
    s_in(&x, &in);
    assert_int_equal(isr_sup_step(&s, c, &in), ref_step(&r, c, &in));
    s_same(&s, &r, id, 1U);
}

/* The 1-tick chain's edges, one tick from a running state in each phase of
 * the rotation: every load-cell code in one half against the edge codes in
 * the other (the rail test's zero halves and the borrow between them), the
 * unfiltered force around +-fover and at the int32 ends, encoder steps
 * around +-sup.enc_max_step and across the int32 ends (the subtraction's
 * overflow). A test that passed a tick it must not would leave the
 * reference's latch unmatched. */
static void test_chain_edges(void **state)
{
    (void)state;
    static const uint16_t edge[] = {0U,      1U,      2U,      0x7FFFU, 0x8000U,
                                    0xFFFDU, 0xFFFEU, 0xFFFFU, 30000U};
    sup_cfg_t c;
    s_env_t e;
    sup_t s0;
    ref_sup_t r0;
    s_running(&c, &e, &s0, &r0);
    for (unsigned ph = 0U; ph < SUP_ROT_TICKS; ++ph) {
        for (uint32_t code = 0U; code <= 0xFFFFU; ++code) {
            for (size_t j = 0U; j < sizeof edge / sizeof edge[0]; ++j) {
                s_env_t x = e;
                x.raw.lc_code[0] = (uint16_t)code;
                x.raw.lc_code[1] = edge[j];
                s_one(&c, &x, &s0, &r0, code);
                x.raw.lc_code[0] = edge[j];
                x.raw.lc_code[1] = (uint16_t)code;
                s_one(&c, &x, &s0, &r0, code);
            }
        }
        const int32_t fo = c.fover_q22;
        const int32_t fs[] = {fo - 2, fo - 1, fo, fo + 1, -fo - 1, -fo, -fo + 1, -fo + 2,
                              0, INT32_MAX, INT32_MIN, INT32_MIN + 1};
        for (size_t i = 0U; i < sizeof fs / sizeof fs[0]; ++i) {
            for (unsigned ch = 0U; ch < 2U; ++ch) {
                s_env_t x = e;
                x.tlm.fraw_q22[ch] = fs[i];
                s_one(&c, &x, &s0, &r0, (unsigned)i);
            }
        }
        const int32_t m = c.enc_max_step;
        const int32_t prev[] = {INT32_MIN, INT32_MIN + 1, -1, 0, 1, INT32_MAX - 1, INT32_MAX};
        const int32_t step[] = {-m - 1, -m, -m + 1, -1, 0, 1, m - 1, m, m + 1};
        for (size_t i = 0U; i < sizeof prev / sizeof prev[0]; ++i) {
            sup_t s1 = s0;
            ref_sup_t r1 = r0;
            s1.enc_prev = prev[i];
            r1.enc_prev = prev[i];
            for (size_t j = 0U; j < sizeof step / sizeof step[0]; ++j) {
                s_env_t x = e;
                x.raw.enc_count = (int32_t)((uint32_t)prev[i] + (uint32_t)step[j]);
                s_one(&c, &x, &s1, &r1, (unsigned)j);
            }
            for (size_t j = 0U; j < sizeof prev / sizeof prev[0]; ++j) {
                s_env_t x = e;
                x.raw.enc_count = prev[j];
                s_one(&c, &x, &s1, &r1, (unsigned)j);
            }
        }
        /* the next phase: one healthy tick on */
        e.raw.lc_code[0] ^= 1U;
        sup_in_t in;
        s_in(&e, &in);
        assert_int_equal(isr_sup_step(&s0, &c, &in), ref_step(&r0, &c, &in));
        s_same(&s0, &r0, ph, 2U);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_against_reference),
        cmocka_unit_test(test_chain_edges),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
