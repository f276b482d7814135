/* Safety supervisor; see sup_supervisor.h. It implements the fault table
 * of docs/safety.md ("Faults, bounds and measured detection") and its
 * states and requests ("States"). Each check states its detection bound in
 * ticks (5 kHz: 1 tick = 0.2 ms), counted from the first tick its cause is
 * present to the tick that cuts the output.
 *
 * isr_sup_step is the one tick, the same sequence on every tick:
 *   1. the 1-tick checks and ADC stale (s_inputs): load cells on a rail,
 *      overforce, e-stop, limits, bus off, ISR overrun, encoder step;
 *   2. ADC stuck (s_stuck), every tick;
 *   3. one group of the rotated checks (s_rotated, P = SUP_ROT_TICKS):
 *        tick % P == 0  wire open/short, both wires
 *                    1  over-temperature, both wires
 *                    2  no response, both wires
 *                    3  keepalive, supply
 *   4. latch this tick's causes, take a request, step the state and decide
 *      the output (s_tail).
 * Every cause is gathered before anything latches, so the tick that
 * detects a fault already returns 0 (docs/safety.md S3), and the output is
 * 1 only in RUNNING with nothing latched. tests/core/test_sup_spec.c runs
 * the tick against a model of docs/safety.md.
 *
 * Cost (docs/firmware.md, "ISR cost": at most 2000 est. cycles per tick in
 * the worst mode). A running board's ticks are healthy ones (past BOOT,
 * nothing present, nothing latched, no request), so the tick is written
 * for that case, check by check: what is clear on a healthy board is
 * merged into one word and one test (the load-cell rails, s_rail; the
 * HAL's flags, the inputs and the link with the stale count; a cause, BOOT
 * or a new request in s_tail) whose rare side is out of line (CTL_COLD); a
 * live board's codes move every tick, so the stuck count's frozen side is
 * the rare one; the group is chosen by two tests of the tick's low bits;
 * the rotated checks' conditions are arithmetic, without a branch per wire,
 * and a group that neither wire trips (for the wire group, none of its
 * four conditions) zeroes its counts without reading them. The rotation
 * itself is for cost: the worst tick pays for one group of rotated checks,
 * not all four.
 *
 * A rotated check with a debounce of W ticks counts checks, not ticks: it
 * trips after k = ceil((W - 1) / P) + 1 consecutive checks that see the
 * condition (sup_cfg_derive). The first and the last of those are
 * (k - 1) P >= W - 1 ticks apart, so the condition was seen at both ends
 * of a W-tick span and at every check in between: a condition shorter than
 * W ticks still never trips, as with a per-tick count. The first check
 * comes at most P - 1 ticks after the condition starts, so the bound is
 *   B(W) = (P - 1) + (k - 1) P + 1 = k P  ticks,
 * W + P - 1 when P divides W - 1, at most W + 2 P - 2 (wire_ticks 5: 8;
 * hot 2500: 2504; resp 10000: 10004). What a check does not see is a
 * condition that comes and goes between two of its turns; that is the
 * price of the rotation, and why the checks that must see every tick stay
 * in every tick. */
#include "sup_supervisor.h"

#include <stdatomic.h>
#include <stdbool.h>
#include <string.h>

#include "ctl_compiler.h"
#include "q.h"

/* The keepalive's age (now - the stamp of the last new sequence number) is
 * held here while it counts: far above any timeout in ticks
 * (sup.keepalive_s 600 s at 20 kHz is 1.2e7), far below the 2^32 at
 * which now - stamp would wrap. */
#define S_AGE_MAX 0x40000000UL

/* sup_t.stuck: the frozen-tick count and the DAC-moved flag. */
#define S_STUCK_N 0x7FFFFFFFU
#define S_STUCK_MOVED 0x80000000U

/* The sides of a test that a healthy tick does not take (a load cell on a
 * rail, a flag or input set, a cause, BOOT or a request) are CTL_COLD and
 * CTL_UNLIKELY (ctl_compiler.h). */

/* Fault f's bit in the latched mask. */
static uint32_t s_bit(sup_fault_t f)
{
    return (uint32_t)1U << (uint32_t)f;
}

void sup_init(sup_t *s, uint8_t boot_flags)
{
    memset(s, 0, sizeof *s);
    s->state = SUP_BOOT;
    /* A watchdog or hard-fault reset is reported at the next boot and must
     * be cleared on purpose (docs/safety.md, faults 16 and 17). */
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

/* k = ceil((W - 1) / P) + 1 checks for a debounce of W ticks (the file
 * comment: the seen span is (k - 1) P >= W - 1 ticks); W <= 1 is one, so
 * k >= 1 always. */
static uint32_t s_checks(uint32_t ticks)
{
    return (ticks <= 1U) ? 1U : (((ticks - 2U) / SUP_ROT_TICKS) + 2U);
}

void sup_cfg_derive(sup_cfg_t *c)
{
    c->wire_checks = s_checks(c->wire_ticks);
    c->hot_checks = s_checks(c->hot_ticks);
    c->resp_checks = s_checks(c->resp_ticks);
    c->fover_m1 = (uint32_t)c->fover_q22 - 1U;
    c->fover_win = (2U * (uint32_t)c->fover_q22) - 1U;
}

void sup_count_event(sup_t *s, unsigned ev)
{
    if (ev < SUP_EV_COUNT && s->events[ev] != UINT16_MAX) {
        s->events[ev]++;
    }
}

/* Debounce: n counts the consecutive ticks (or checks) cond has held, up
 * to k (the count is only ever compared with k, so it need not go
 * further); returns bit once it has held k of them. k >= 1 (s_checks; the
 * parameter ranges of sup.stale_ticks), so a 0 count never trips. */
static uint32_t s_seen(uint32_t *n, bool cond, uint32_t k, uint32_t bit)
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
 * count - last overflowed and |d| >= 2^31 > max (the subtraction's own
 * overflow flag). */
static bool s_enc_bad(int32_t count, int32_t last, int32_t max)
{
    int32_t d;
    const bool wide = __builtin_sub_overflow(count, last, &d);
    const uint32_t m = (uint32_t)max;
    return wide || (((uint32_t)d + m) > (2U * m));
}

/* The load-cell and voltage codes, two to a word. */
static uint32_t s_lc(const ctl_raw_t *raw)
{
    return (uint32_t)raw->lc_code[0] | ((uint32_t)raw->lc_code[1] << 16);
}

static uint32_t s_vw(const ctl_raw_t *raw)
{
    return (uint32_t)raw->v_code[0] | ((uint32_t)raw->v_code[1] << 16);
}

/* Either load-cell code of the pair lc (two 16-bit codes) on a rail, 0 or
 * 0xFFFF: a code with all its 16 bits equal. y = lc ^ (lc << 1) has bit i
 * = bit i ^ bit i - 1, so each half's bits 1-15 are zero exactly for a
 * rail code; with each half's bit 0 cleared (z), a rail half is a zero
 * half, and (z - 0x00010001) & ~z has bit 15 of a half set exactly when
 * that half is zero (a borrow from a zero low half only reaches the high
 * half when the low one already answers). */
static bool s_rail(uint32_t lc)
{
    const uint32_t z = (lc ^ (lc << 1)) & ~0x00010001U;
    return ((z - 0x00010001U) & ~z & 0x80008000U) != 0U;
}

/* Load cells on a rail, bound 1 tick (s_rail found one). A top-rail code
 * reached from below fover - jump in one tick is an open bridge (a real
 * force rises at most ~0.01 N per tick, 50 N/s, thesis 6.3.2); otherwise
 * the top rail is an overforce (thesis B.2: 9 N). The bottom rail is a
 * short (a wire cannot push 9 N). */
CTL_COLD static uint32_t s_rails(const sup_t *s, const sup_cfg_t *c, const sup_in_t *in)
{
    uint32_t cause = 0U;
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        const uint16_t code = in->raw->lc_code[ch];
        if (code == 0U) {
            cause |= s_bit(SUP_F_LC_SHORT);
        } else if (code == 0xFFFFU) {
            if ((s->primed != 0U) &&
                (in->tlm->fm_q22[ch] < q_sub(c->fover_q22, c->lc_jump_q22))) {
                cause |= s_bit(SUP_F_LC_OPEN);
            } else {
                cause |= s_bit(SUP_F_OVERFORCE);
            }
        } else {
            /* a code inside the rails */
        }
    }
    return cause;
}

/* |F| >= fover for the unfiltered force F (so the filter's lag cannot
 * delay the trip): F + fover - 1 outside [0, 2 fover - 2] as an unsigned
 * compare, exact for every int32 F since 0 < fover < 2^31 (sup.fover >=
 * 0.5 N; sup_cfg_derive). */
static bool s_over(const sup_cfg_t *c, int32_t f_q22)
{
    return ((uint32_t)f_q22 + c->fover_m1) >= c->fover_win;
}

/* ADC stale, bound sup.stale_ticks consecutive flags from the HAL,
 * counted every tick: stale samples blind the overforce check, so this one
 * is not rotated. The inputs, the link and an overrun, bound 1 tick. */
CTL_COLD static uint32_t s_flags(sup_t *s, const sup_cfg_t *c, const sup_in_t *in)
{
    const ctl_raw_t *raw = in->raw;
    uint32_t cause = s_seen(&s->stale_n, (raw->status & SUP_ST_ADC_STALE) != 0U,
                            c->stale_ticks, s_bit(SUP_F_ADC_STALE));
    if ((raw->din & SUP_DIN_ESTOP) != 0U) {
        cause |= s_bit(SUP_F_ESTOP);
    }
    if ((raw->din & (SUP_DIN_LIMIT_LO | SUP_DIN_LIMIT_HI)) != 0U) {
        cause |= s_bit(SUP_F_LIMIT);
    }
    if ((in->cmd->link & SUP_LINK_BUS_OFF) != 0U) {
        cause |= s_bit(SUP_F_BUS_OFF);
    }
    if ((raw->status & SUP_ST_ISR_OVERRUN) != 0U) {
        cause |= s_bit(SUP_F_ISR_OVERRUN);
    }
    return cause;
}

/* The 1-tick checks and ADC stale: the causes of this tick, or'd (their
 * order does not change the result). The encoder compares with the last
 * tick's count, which isr_sup_step stores after this. On a healthy tick the
 * rails and the flags are two merged tests, both clear, and their
 * check-by-check classifications s_rails and s_flags are not called. */
static uint32_t s_inputs(sup_t *s, const sup_cfg_t *c, const sup_in_t *in)
{
    const ctl_raw_t *raw = in->raw;
    const tlm_snapshot_t *tlm = in->tlm;
    uint32_t cause = 0U;
    if (CTL_UNLIKELY(s_rail(s_lc(raw)))) {
        cause = s_rails(s, c, in);
    }
    /* Overforce, bound 1 tick, either load cell. */
    if (s_over(c, tlm->fraw_q22[0]) || s_over(c, tlm->fraw_q22[1])) {
        cause |= s_bit(SUP_F_OVERFORCE);
    }
    /* The HAL's flags, the inputs and the link: all zero on a healthy
     * board, and so is the stale count (nonzero until a clean tick resets
     * it). */
    const uint32_t flags = ((uint32_t)raw->status & (SUP_ST_ADC_STALE | SUP_ST_ISR_OVERRUN)) |
                           ((uint32_t)raw->din & (SUP_DIN_ESTOP | SUP_DIN_LIMIT_LO |
                                                  SUP_DIN_LIMIT_HI)) |
                           ((uint32_t)in->cmd->link & SUP_LINK_BUS_OFF) | s->stale_n;
    if (CTL_UNLIKELY(flags != 0U)) {
        cause |= s_flags(s, c, in);
    }
    /* Encoder, bound 1 tick: a step beyond sup.enc_max_step counts (not on
     * the first tick: there is no last count). */
    if ((s->primed != 0U) && s_enc_bad(raw->enc_count, s->enc_prev, c->enc_max_step)) {
        cause |= s_bit(SUP_F_ENC_GLITCH);
    }
    return cause;
}

/* The rotated checks' conditions are words whose bit 31 says whether the
 * condition holds, built from saturating differences (QSUB on the M4),
 * whose sign is exact for any operands: a < b iff q_sub(a, b) < 0. The
 * tick tests them without branches per wire and counts them as
 * arithmetic (a taken branch costs a pipeline refill). */
static uint32_t s_lt(int32_t a, int32_t b)
{
    return (uint32_t)q_sub(a, b);
}

/* 0 <= r < lim, for 0 < lim < 2^31 (sup.r_short >= 0.1 ohm, rapid.rt >= 1
 * ohm, both below 2^15 ohm, by their ranges, ctl_params.h): the unsigned
 * compare (uint32_t)r < lim, which keeps R = -1 (a current too small to
 * measure R) from counting. For r >= 0, r - lim lies in (-2^31, 2^31) and
 * its bit 31 is its sign; for r < 0, ~r clears the bit. */
static uint32_t s_below(int32_t r_q16, int32_t lim_q16)
{
    const uint32_t r = (uint32_t)r_q16;
    return ~r & (r - (uint32_t)lim_q16);
}

/* Wire open: R > r_open (which implies R >= 0 for r_open > 0, sup.r_open
 * >= 10 ohm). Wire short: 0 <= R < r_short. */
static uint32_t s_open(const sup_cfg_t *c, int32_t r_q16)
{
    return s_lt(c->r_open_q16, r_q16);
}

static uint32_t s_short(const sup_cfg_t *c, int32_t r_q16)
{
    return s_below(r_q16, c->r_short_q16);
}

/* Over-temperature: the resistance says the wire has transformed (R < Rt,
 * eq. 6.3's threshold) and it is still being driven above the power that
 * is safe indefinitely (Plo, 0.18 A: eq. 6.3 itself caps a hot wire at
 * exactly that), so its temperature can only climb. */
static uint32_t s_hot(const sup_cfg_t *c, int32_t r_q16, int32_t p_q22)
{
    return s_below(r_q16, c->r_hot_q16) & s_lt(c->p_hot_q22, p_q22);
}

/* No response: at the datasheet current (0.18 A, 2.92 W for this wire)
 * Flexinol contracts from room temperature in about 1 s (thesis table
 * 6.1); held at >= sup.p_resp for twice that, a wire whose force is still
 * below sup.f_resp is broken or has slipped. (A lower power need not pull
 * at all: a cold wire at 1 W stays below As.) A healthy wire shows the
 * condition too, at the start of every pull (heated, its force not yet
 * up). */
static uint32_t s_dead(const sup_cfg_t *c, int32_t fm_q22, int32_t p_q22)
{
    return ~s_lt(p_q22, c->p_resp_q22) & s_lt(fm_q22, c->f_resp_q22);
}

/* s_seen's count for a rotated condition (n = cond ? min(n + 1, k) : 0),
 * as arithmetic, and whether either of a pair of counts has reached k.
 * Exact because 1 <= k < 2^30 (s_checks of a uint32 tick count) and a count
 * never exceeds the largest k it was counted against: n < k is the sign of
 * n - k, n >= k the sign of k - 1 - n. */
static uint32_t s_next(uint32_t n, uint32_t cond, uint32_t k)
{
    return (n + ((n - k) >> 31)) & (0U - (cond >> 31));
}

static uint32_t s_reached(uint32_t v0, uint32_t v1, uint32_t k)
{
    return ((k - 1U - v0) | (k - 1U - v1)) >> 31;
}

/* Both wires' counts of a rotated check; fault f once either reaches k.
 * Neither wire showing the condition, the tick of a healthy board, zeroes
 * both counts without reading them (s_next's value then, whatever n). */
static uint32_t s_counts(uint32_t n[2], uint32_t cond0, uint32_t cond1, uint32_t k, uint32_t f)
{
    uint32_t hit = 0U;
    if (((cond0 | cond1) >> 31) == 0U) {
        n[0] = 0U;
        n[1] = 0U;
    } else {
        const uint32_t v0 = s_next(n[0], cond0, k);
        const uint32_t v1 = s_next(n[1], cond1, k);
        n[0] = v0;
        n[1] = v1;
        hit = s_reached(v0, v1, k) << f;
    }
    return hit;
}

/* Group 0. Wire open / short, bound B(sup.wire_ticks) = 8: only while a
 * current large enough to measure R flows. The four conditions are one
 * test: a healthy board shows none, and then all four counts are zero
 * (s_counts' value for them). */
static uint32_t s_wire(sup_t *s, const sup_cfg_t *c, const int32_t *r_q16)
{
    const uint32_t o0 = s_open(c, r_q16[0]);
    const uint32_t o1 = s_open(c, r_q16[1]);
    const uint32_t h0 = s_short(c, r_q16[0]);
    const uint32_t h1 = s_short(c, r_q16[1]);
    uint32_t hit = 0U;
    if (CTL_LIKELY((((o0 | o1) | (h0 | h1)) >> 31) == 0U)) {
        s->wire_open_n[0] = 0U;
        s->wire_open_n[1] = 0U;
        s->wire_short_n[0] = 0U;
        s->wire_short_n[1] = 0U;
    } else {
        hit = s_counts(s->wire_open_n, o0, o1, c->wire_checks, (uint32_t)SUP_F_WIRE_OPEN) |
              s_counts(s->wire_short_n, h0, h1, c->wire_checks, (uint32_t)SUP_F_WIRE_SHORT);
    }
    return hit;
}

/* Group 1. Over-temperature, bound B(sup.hot_s x rate) = 2504. */
static uint32_t s_overtemp(sup_t *s, const sup_cfg_t *c, const int32_t *r_q16,
                           const int32_t *p_q22)
{
    return s_counts(s->hot_n, s_hot(c, r_q16[0], p_q22[0]), s_hot(c, r_q16[1], p_q22[1]),
                   c->hot_checks, (uint32_t)SUP_F_OVERTEMP);
}

/* Group 2. No response, bound B(sup.resp_s x rate) = 10004. */
static uint32_t s_resp(sup_t *s, const sup_cfg_t *c, const int32_t *fm_q22, const int32_t *p_q22)
{
    return s_counts(s->resp_n, s_dead(c, fm_q22[0], p_q22[0]), s_dead(c, fm_q22[1], p_q22[1]),
                   c->resp_checks, (uint32_t)SUP_F_NO_RESPONSE);
}

/* Keepalive: no new keepalive_seq for sup.keepalive_s (0 = off), counted
 * from the check (or the arm) that last saw one. Only a board that may
 * heat needs the laptop: a disarmed board waiting for its first
 * connection does not latch (the age restarts at ARM), a latched timeout
 * stays active until keepalives flow again. */
static bool s_keepalive(const sup_t *s, const sup_cfg_t *c, uint32_t now)
{
    return (c->keepalive_ticks != 0U) && ((now - s->ka_tick) >= c->keepalive_ticks) &&
           ((s->state == (uint8_t)SUP_ARMED) || (s->state == (uint8_t)SUP_RUNNING) ||
            ((s->latched & s_bit(SUP_F_KEEPALIVE)) != 0U));
}

/* Supply voltage outside [sup.vsup_min, sup.vsup_max], where measured. */
static bool s_supply_out(const sup_cfg_t *c, const ctl_raw_t *raw)
{
    const int32_t v = q_sat32(q_rshift64_sym((int64_t)raw->vsup_code * c->vsup_gain_q32, 16U));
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
static uint32_t s_signals(sup_t *s, const sup_cfg_t *c, const sup_in_t *in, uint32_t now)
{
    uint32_t cause = 0U;
    const uint32_t seq = in->cmd->keepalive_seq;
    if (seq != s->ka_seq) {
        s->ka_seq = seq;
        s->ka_tick = now;
    } else if (s_keepalive(s, c, now)) {
        cause |= s_bit(SUP_F_KEEPALIVE);
        /* While latched this fires at every turn: hold the age below
         * S_AGE_MAX so that now - ka_tick cannot wrap and release it. */
        if ((now - s->ka_tick) > S_AGE_MAX) {
            s->ka_tick = now - S_AGE_MAX;
        }
    } else {
        /* keepalives flow, or none is needed now (an unlatched timeout
         * while disarmed: the arm restamps the age) */
    }
    if (c->vsup_max_q16 > 0) {
        cause |= s_seen(&s->vsup_n, s_supply_out(c, in->raw), c->wire_checks,
                        s_bit(SUP_F_SUPPLY));
    }
    return cause;
}

static void s_latch(sup_t *s, uint32_t cause)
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
#define S_TRANSIENT ((1UL << SUP_F_ENC_GLITCH) | (1UL << SUP_F_WIRE_OPEN) | \
                     (1UL << SUP_F_WIRE_SHORT) | (1UL << SUP_F_OVERTEMP) |  \
                     (1UL << SUP_F_NO_RESPONSE) | (1UL << SUP_F_ISR_OVERRUN) | \
                     (1UL << SUP_F_WDG_RESET) | (1UL << SUP_F_HARDFAULT))

/* The causes present now, for a clear: this tick's every-tick causes and
 * group (cause), and the rotated conditions that are not transient,
 * evaluated on this tick's data: keepalive (no new sequence number since
 * the last check, and the timeout reached) and supply (out of its window
 * now, and for the debounce at the last checks). */
static uint32_t s_present(const sup_t *s, const sup_cfg_t *c, const sup_in_t *in,
                          uint32_t cause)
{
    uint32_t p = cause;
    if ((in->cmd->keepalive_seq == s->ka_seq) && s_keepalive(s, c, s->tick)) {
        p |= s_bit(SUP_F_KEEPALIVE);
    }
    if ((c->vsup_max_q16 > 0) && (s->vsup_n >= c->wire_checks) && s_supply_out(c, in->raw)) {
        p |= s_bit(SUP_F_SUPPLY);
    }
    return p;
}

static void s_request(sup_t *s, const sup_cfg_t *c, const sup_in_t *in, uint8_t req,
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
            sup_count_event(s, SUP_EV_REQ_REFUSED);
        }
        break;
    case SUP_REQ_DISARM:
        if (s->state == SUP_ARMED || s->state == SUP_RUNNING) {
            s->state = SUP_DISARMED;
        }
        break;
    case SUP_REQ_CLEAR:
        /* Only once every latched cause has gone; never re-arms. */
        if ((s->latched & s_present(s, c, in, cause) & ~S_TRANSIENT) == 0U) {
            s->latched = 0U;
            s->first_fault = SUP_F_NONE;
            if (s->state == SUP_FAULT || s->state == SUP_ESTOP) {
                s->state = SUP_DISARMED;
            }
        } else {
            sup_count_event(s, SUP_EV_REQ_REFUSED);
        }
        break;
    default:
        break;
    }
}

/* A new request outside BOOT. */
static void s_requests(sup_t *s, const sup_cfg_t *c, const sup_in_t *in, uint32_t cause)
{
    s->req_seq_seen = in->cmd->req_seq;
    s_request(s, c, in, in->cmd->req, cause);
}

/* A BOOT tick: requests that arrive while the filters prime wait for the
 * end of boot (an e-stop acts at once). */
static void s_boot(sup_t *s, const sup_cfg_t *c, const sup_in_t *in, uint32_t cause)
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
        s_request(s, c, in, req, cause);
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
            s_request(s, c, in, req, cause);
        }
    }
}

/* What changes the latched set or acts on a request: latch this tick's
 * causes, then a BOOT tick or a new request. Out of line: a healthy tick
 * has none of it. */
CTL_COLD static void s_events(sup_t *s, const sup_cfg_t *c, const sup_in_t *in, uint32_t cause)
{
    if (cause != 0U) {
        s_latch(s, cause);
    }
    if (s->state == (uint8_t)SUP_BOOT) {
        s_boot(s, c, in, cause);
    } else if (in->cmd->req_seq != s->req_seq_seen) {
        s_requests(s, c, in, cause);
    } else {
        /* no request */
    }
}

/* The end of a tick: latch, requests, then the state and the output
 * decision. */
static uint8_t s_tail(sup_t *s, const sup_cfg_t *c, const sup_in_t *in, uint32_t cause)
{
    /* One test for the three (a cause, BOOT, a new request), so that the
     * tick without any takes one branch. */
    if (CTL_UNLIKELY((cause | ((s->state == (uint8_t)SUP_BOOT) ? 1U : 0U) |
                  ((uint32_t)in->cmd->req_seq ^ (uint32_t)s->req_seq_seen)) != 0U)) {
        s_events(s, c, in, cause);
    }
    uint8_t st = s->state;
    if (CTL_UNLIKELY(s->latched != 0U)) {
        if (st != (uint8_t)SUP_BOOT) {
            st = ((s->latched & s_bit(SUP_F_ESTOP)) != 0U) ? (uint8_t)SUP_ESTOP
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

/* The DAC codes of the previous tick, two to a word. */
static uint32_t s_dac(const sup_in_t *in)
{
    return (uint32_t)in->dac_prev[0] | ((uint32_t)in->dac_prev[1] << 16);
}

/* ADC stuck, a tick with every code frozen: the count n = min(n + 1, k) and
 * the DAC-moved flag (bit 31 of d | -d, d nonzero when the DAC codes
 * changed since the last tick), as arithmetic; n <= k <= 65535
 * (sup.stuck_ticks is 16-bit), so n < k is the sign of n - k. */
static uint32_t s_stuck_next(uint32_t stuck, uint32_t k, uint32_t d)
{
    uint32_t n = stuck & S_STUCK_N;
    n += (n - k) >> 31;
    return n | ((stuck | d | (0U - d)) & S_STUCK_MOVED);
}

/* ... and the fault, once n >= k (the sign of k - 1 - n) with the flag set:
 * bit 31 of the result. */
static uint32_t s_stuck_trip(uint32_t stuck, uint32_t k)
{
    const uint32_t n = stuck & S_STUCK_N;
    return (k - 1U - n) & stuck;
}

/* This tick's group of rotated checks, check by check. */
static uint32_t s_rotated(sup_t *s, const sup_cfg_t *c, const sup_in_t *in, uint32_t now)
{
    const tlm_snapshot_t *tlm = in->tlm;
    uint32_t cause;
    /* The group now % P by its two bits: two tests for any group (a
     * compare chain on now % P takes up to three). */
    _Static_assert(SUP_ROT_TICKS == 4U, "four groups, chosen by the tick's two low bits");
    if ((now & 2U) == 0U) {
        if ((now & 1U) == 0U) {
            cause = s_wire(s, c, tlm->r_fresh_q16);
        } else {
            cause = s_overtemp(s, c, tlm->r_fresh_q16, in->p_prev_q22);
        }
    } else if ((now & 1U) == 0U) {
        cause = s_resp(s, c, tlm->fm_q22, in->p_prev_q22);
    } else {
        cause = s_signals(s, c, in, now);
    }
    return cause;
}

/* ADC stuck, bound sup.stuck_ticks + 1 = 501, every tick: every
 * converted code identical to the last tick's for that many ticks while
 * the DAC output changed at least once in the meantime (a live channel
 * moves when the current does: a one-code DAC step changes the wire
 * voltage by ~11 ADC codes). Not rotated: a sample every P ticks cannot
 * see a change and its return in between (a DAC dithering by a code every
 * tick, say). Not on the first tick: there are no last codes. */
static uint32_t s_stuck(sup_t *s, const sup_cfg_t *c, const sup_in_t *in)
{
    const uint32_t lc = s_lc(in->raw);
    const uint32_t vw = s_vw(in->raw);
    const uint32_t dw = s_dac(in);
    uint32_t cause = 0U;
    uint32_t stuck = 0U;
    /* A live board's codes move every tick: the frozen side is the rare
     * one. */
    if (CTL_UNLIKELY(((lc ^ s->prev_codes[0]) | (vw ^ s->prev_codes[1])) == 0U)) {
        stuck = s->stuck;
        if ((s->primed != 0U) && (c->stuck_ticks != 0U)) {
            stuck = s_stuck_next(stuck, c->stuck_ticks, dw ^ s->prev_codes[2]);
            cause = s_stuck_trip(stuck, c->stuck_ticks) >> (31U - (uint32_t)SUP_F_ADC_STUCK);
        } else {
            /* the first tick, or the check is off: the count stays */
        }
    }
    s->stuck = stuck;
    s->prev_codes[0] = lc;
    s->prev_codes[1] = vw;
    s->prev_codes[2] = dw;
    return cause;
}

/* One tick (the file comment): the 1-tick checks, ADC stuck, this tick's
 * group of rotated checks, then latch, requests and the state. The tick
 * counter advances first (the group is now % P, the keepalive's age is
 * counted against now); the checks run before anything latches, so their
 * causes cut this tick's output; primed is still 0 on the first tick after
 * sup_init (s_boot sets it in s_tail), so the checks that compare with the
 * last tick (encoder, stuck, the open bridge) skip that tick. */
uint8_t isr_sup_step(sup_t *s, const sup_cfg_t *c, const sup_in_t *in)
{
    const uint32_t now = s->tick + 1U;
    s->tick = now;
    uint32_t cause = s_inputs(s, c, in);
    s->enc_prev = in->raw->enc_count;
    cause |= s_stuck(s, c, in);
    cause |= s_rotated(s, c, in, now);
    return s_tail(s, c, in, cause);
}

const char *sup_fault_name(unsigned code)
{
    static const char *const names[SUP_F_COUNT] = {
        "none", "overforce", "loadcell_open", "loadcell_short", "adc_stale",
        "adc_stuck", "encoder_glitch", "wire_open", "wire_short", "overtemp",
        "no_response", "limit_switch", "estop", "keepalive_lost", "bus_off",
        "isr_overrun", "watchdog_reset", "hardfault_reset", "supply"};
    return code < (unsigned)SUP_F_COUNT ? names[code] : "unknown";
}

const char *sup_state_name(unsigned state)
{
    static const char *const names[] = {"boot", "disarmed", "armed", "running",
                                        "fault", "estop"};
    return state < sizeof names / sizeof names[0] ? names[state] : "unknown";
}
