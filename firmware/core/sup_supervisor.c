/* Safety supervisor; see sup_supervisor.h. Each check states its
 * detection bound in ticks (5 kHz: 1 tick = 0.2 ms). */
#include "sup_supervisor.h"

#include <string.h>

#include "q.h"

void sup_init(sup_t *s, uint8_t boot_flags)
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

void sup_count_event(sup_t *s, unsigned ev)
{
    if (ev < SUP_EV_COUNT && s->events[ev] != UINT16_MAX) {
        s->events[ev]++;
    }
}

static void s_cause(sup_t *s, sup_fault_t f)
{
    s->active |= 1UL << f;
}

/* Debounce helper: count consecutive ticks a condition holds (saturating);
 * returns 1 once it has held for n ticks. */
static int s_held(uint16_t *count, int cond, uint16_t n)
{
    if (!cond) {
        *count = 0U;
        return 0;
    }
    if (*count < UINT16_MAX) {
        (*count)++;
    }
    return *count >= n;
}

static int s_held32(uint32_t *count, int cond, uint32_t n)
{
    if (!cond) {
        *count = 0U;
        return 0;
    }
    if (*count < UINT32_MAX) {
        (*count)++;
    }
    return *count >= n;
}

static void s_detect(sup_t *s, const sup_cfg_t *c, const sup_in_t *in)
{
    const ctl_raw_t *raw = in->raw;
    const ctl_cmd_t *cmd = in->cmd;
    const tlm_snapshot_t *tlm = in->tlm;
    for (unsigned ch = 0U; ch < 2U; ++ch) {
        /* Load cells, bound 1 tick: the unfiltered force, so the filter's
         * lag cannot delay the trip (thesis B.2: 9 N). A top-rail code
         * reached from below fover - jump in one tick is an open bridge
         * (a real force rises at most ~0.01 N per tick, 50 N/s, 6.3.2); the
         * bottom rail is a short (a wire cannot push 9 N). */
        if (raw->lc_code[ch] == 0U) {
            s_cause(s, SUP_F_LC_SHORT);
        } else if (raw->lc_code[ch] == 0xFFFFU) {
            if (s->primed != 0U &&
                tlm->fm_q22[ch] < q_sub(c->fover_q22, c->lc_jump_q22)) {
                s_cause(s, SUP_F_LC_OPEN);
            } else {
                s_cause(s, SUP_F_OVERFORCE);
            }
        }
        if (tlm->fraw_q22[ch] >= c->fover_q22 || tlm->fraw_q22[ch] <= -c->fover_q22) {
            s_cause(s, SUP_F_OVERFORCE);
        }
        /* Wire open / short, bound sup.wire_ticks: only while a current
         * large enough to measure R flows. */
        const int32_t r = tlm->r_fresh_q16[ch];
        if (s_held(&s->wire_open_n[ch], r >= 0 && r > c->r_open_q16, c->wire_ticks)) {
            s_cause(s, SUP_F_WIRE_OPEN);
        }
        if (s_held(&s->wire_short_n[ch], r >= 0 && r < c->r_short_q16, c->wire_ticks)) {
            s_cause(s, SUP_F_WIRE_SHORT);
        }
        /* Over-temperature, bound sup.hot_s: the resistance says the wire
         * has transformed (R < Rt, eq. 6.3's threshold) and it is still
         * being driven above the power that is safe indefinitely (Plo,
         * 0.18 A: eq. 6.3 itself caps a hot wire at exactly that), so its
         * temperature can only climb. */
        if (s_held32(&s->hot_n[ch],
                     r >= 0 && r < c->r_hot_q16 && in->p_prev_q22[ch] > c->p_hot_q22,
                     c->hot_ticks)) {
            s_cause(s, SUP_F_OVERTEMP);
        }
        /* No response, bound sup.resp_s: at the datasheet current (0.18 A,
         * 2.92 W for this wire) Flexinol contracts from room temperature in
         * about 1 s (thesis table 6.1); held at >= sup.p_resp for twice
         * that, a wire whose force is still below sup.f_resp is broken or
         * has slipped. (A lower power need not pull at all: a cold wire at
         * 1 W stays below As.) */
        if (s_held32(&s->resp_n[ch],
                     in->p_prev_q22[ch] >= c->p_resp_q22 &&
                         tlm->fm_q22[ch] < c->f_resp_q22,
                     c->resp_ticks)) {
            s_cause(s, SUP_F_NO_RESPONSE);
        }
    }
    /* ADC stale, bound sup.stale_ticks consecutive flags from the HAL. */
    if (s_held(&s->stale_n, (raw->status & SUP_ST_ADC_STALE) != 0U, c->stale_ticks)) {
        s_cause(s, SUP_F_ADC_STALE);
    }
    /* ADC stuck, bound sup.stuck_ticks: every converted code identical to
     * the last for that many ticks while the DAC output changed at least
     * once in the meantime (a live channel moves when the current does: a
     * one-code DAC step changes the wire voltage by ~11 ADC codes). */
    /* Two codes a word (GCC merges each pair into one word load), so the
     * frozen test is two compares and the moving test one. */
    const uint32_t codes[3] = {
        (uint32_t)raw->lc_code[0] | ((uint32_t)raw->lc_code[1] << 16),
        (uint32_t)raw->v_code[0] | ((uint32_t)raw->v_code[1] << 16),
        (uint32_t)in->dac_prev[0] | ((uint32_t)in->dac_prev[1] << 16)};
    if (s->primed != 0U && c->stuck_ticks != 0U) {
        const int frozen = codes[0] == s->prev_codes[0] && codes[1] == s->prev_codes[1];
        const int moving = codes[2] != s->prev_codes[2];
        if (!frozen) {
            s->stuck_n = 0U;
            s->stuck_moved = 0U;
        } else {
            if (s->stuck_n < UINT16_MAX) {
                s->stuck_n++;
            }
            s->stuck_moved |= moving ? 1U : 0U;
        }
        if (s->stuck_n >= c->stuck_ticks && s->stuck_moved != 0U) {
            s_cause(s, SUP_F_ADC_STUCK);
        }
    }
    s->prev_codes[0] = codes[0];
    s->prev_codes[1] = codes[1];
    s->prev_codes[2] = codes[2];
    /* Encoder, bound 1 tick: a step beyond sup.enc_max_step counts. */
    if (s->primed != 0U) {
        const int64_t d = (int64_t)raw->enc_count - (int64_t)s->enc_prev;
        if (d > c->enc_max_step || d < -(int64_t)c->enc_max_step) {
            s_cause(s, SUP_F_ENC_GLITCH);
        }
    }
    s->enc_prev = raw->enc_count;
    /* Inputs, bound 1 tick. */
    if ((raw->din & SUP_DIN_ESTOP) != 0U) {
        s_cause(s, SUP_F_ESTOP);
    }
    if ((raw->din & (SUP_DIN_LIMIT_LO | SUP_DIN_LIMIT_HI)) != 0U) {
        s_cause(s, SUP_F_LIMIT);
    }
    if ((cmd->link & SUP_LINK_BUS_OFF) != 0U) {
        s_cause(s, SUP_F_BUS_OFF);
    }
    if ((raw->status & SUP_ST_ISR_OVERRUN) != 0U) {
        s_cause(s, SUP_F_ISR_OVERRUN);
    }
    /* Keepalive, bound sup.keepalive_s: the main loop bumps keepalive_seq
     * for every keepalive it receives. Latched like a timeout mode:
     * released only by a clear once keepalives flow again. */
    if (cmd->keepalive_seq != s->keepalive_prev) {
        s->keepalive_age = 0U;
    } else if (s->keepalive_age < UINT32_MAX) {
        s->keepalive_age++;
    }
    s->keepalive_prev = cmd->keepalive_seq;
    /* Only a board that may heat needs the laptop: a disarmed board waiting
     * for its first connection does not latch (the age restarts at ARM), a
     * latched timeout stays active until keepalives flow again. */
    if (c->keepalive_ticks != 0U && s->keepalive_age >= c->keepalive_ticks &&
        (s->state == SUP_ARMED || s->state == SUP_RUNNING ||
         (s->latched & (1UL << SUP_F_KEEPALIVE)) != 0U)) {
        s_cause(s, SUP_F_KEEPALIVE);
    }
    /* Supply, bound sup.wire_ticks, where measured. */
    if (c->vsup_max_q16 > 0) {
        const int32_t v = q_sat32(q_rshift64((int64_t)raw->vsup_code * c->vsup_gain_q32, 16U));
        if (s_held(&s->vsup_n, v < c->vsup_min_q16 || v > c->vsup_max_q16, c->wire_ticks)) {
            s_cause(s, SUP_F_SUPPLY);
        }
    }
}

static void s_latch(sup_t *s)
{
    /* Only the newly latched bits, lowest first (so first_fault is the
     * lowest code of a tick that latches several); nearly every tick has
     * none and costs two loads. */
    uint32_t fresh = s->active & ~s->latched;
    while (fresh != 0U) {
        const unsigned f = (unsigned)__builtin_ctz(fresh);
        fresh &= fresh - 1U;
        if (s->counter[f] != UINT16_MAX) {
            s->counter[f]++;
        }
        if (s->first_fault == SUP_F_NONE) {
            s->first_fault = (uint8_t)f;
        }
    }
    s->latched |= s->active;
}

/* Causes that cannot be re-evaluated with the heaters off (no current, no
 * R) or that are events rather than conditions count as gone: the next arm
 * re-detects them within their bounds. */
#define S_TRANSIENT ((1UL << SUP_F_ENC_GLITCH) | (1UL << SUP_F_WIRE_OPEN) | \
                     (1UL << SUP_F_WIRE_SHORT) | (1UL << SUP_F_OVERTEMP) |  \
                     (1UL << SUP_F_NO_RESPONSE) | (1UL << SUP_F_ISR_OVERRUN) | \
                     (1UL << SUP_F_WDG_RESET) | (1UL << SUP_F_HARDFAULT))

static void s_request(sup_t *s, uint8_t req, uint8_t link)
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
            (link & SUP_LINK_UNCAL) == 0U) {
            s->state = SUP_ARMED;
            s->keepalive_age = 0U;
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
        if ((s->latched & s->active & ~S_TRANSIENT) == 0U) {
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

uint8_t isr_sup_step(sup_t *s, const sup_cfg_t *c, const sup_in_t *in)
{
    const ctl_cmd_t *cmd = in->cmd;
    const int mode_active = cmd->mode != 0U;
    s->active = 0U;
    s_detect(s, c, in);
    s->primed = 1U;
    s_latch(s);

    uint8_t req = SUP_REQ_NONE;
    if (s->req_synced == 0U) {
        /* The first tick after a reset adopts the main loop's sequence
         * number without acting on it: a request from before the reset is
         * never replayed. */
        s->req_seq_seen = cmd->req_seq;
        s->req_synced = 1U;
    } else if (cmd->req_seq != s->req_seq_seen) {
        s->req_seq_seen = cmd->req_seq;
        req = cmd->req;
    }
    if (s->state == SUP_BOOT) {
        /* Requests that arrive while the filters prime wait for the end of
         * boot (an e-stop acts at once). */
        if (req == SUP_REQ_ESTOP) {
            s_request(s, req, cmd->link);
        } else if (req != SUP_REQ_NONE) {
            s->req_pending = req;
        }
        if (++s->tick >= c->boot_ticks) {
            s->state = SUP_DISARMED;
            req = s->req_pending;
            s->req_pending = SUP_REQ_NONE;
        } else {
            req = SUP_REQ_NONE;
        }
    }
    if (req != SUP_REQ_NONE) {
        s_request(s, req, cmd->link);
    }
    if (s->latched != 0U && s->state != SUP_BOOT) {
        s->state = ((s->latched & (1UL << SUP_F_ESTOP)) != 0U) ? SUP_ESTOP : SUP_FAULT;
    } else if (s->state == SUP_ARMED && mode_active) {
        s->state = SUP_RUNNING;
    } else if (s->state == SUP_RUNNING && !mode_active) {
        s->state = SUP_ARMED;
    }
    return (s->state == SUP_RUNNING && s->latched == 0U) ? 1U : 0U;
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
