/* Fault injection; see fault.h. */
#include "fault.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sup_supervisor.h"

static const char *const s_names[FLT_KIND_COUNT] = {
    "wire_open_left", "wire_open_right", "wire_short_left", "wire_short_right",
    "loadcell_open_left", "loadcell_open_right", "loadcell_short_left",
    "loadcell_short_right", "adc_stale", "adc_stuck", "encoder_glitch",
    "overforce", "estop", "limit_switch", "keepalive_lost", "bus_off",
    "isr_overrun", "overtemp_left", "overtemp_right", "wire_slip_left",
    "wire_slip_right", "supply_low", "watchdog_reset",
    "clear", "arm", "disarm", "estop_request"};

const char *flt_name(flt_kind_t k)
{
    return (unsigned)k < (unsigned)FLT_KIND_COUNT ? s_names[k] : "unknown";
}

void flt_init(flt_plan_t *p)
{
    memset(p, 0, sizeof *p);
}

int flt_parse(flt_plan_t *p, const char *spec, char *err, size_t errlen)
{
    const char *at = strchr(spec, '@');
    if (at == NULL) {
        snprintf(err, errlen, "--fault '%s': expected NAME@SECONDS[:ARG]", spec);
        return -1;
    }
    const size_t nlen = (size_t)(at - spec);
    int kind = -1;
    for (int k = 0; k < (int)FLT_KIND_COUNT; ++k) {
        if (strlen(s_names[k]) == nlen && strncmp(spec, s_names[k], nlen) == 0) {
            kind = k;
        }
    }
    if (kind < 0) {
        snprintf(err, errlen, "--fault '%s': unknown fault '%.*s' (see 'sma_sim faults')",
                 spec, (int)nlen, spec);
        return -1;
    }
    char *end = NULL;
    errno = 0;
    const double t0 = strtod(at + 1, &end);
    if (end == at + 1 || errno != 0 || !isfinite(t0) || t0 < 0.0 ||
        (*end != '\0' && *end != ':')) {
        snprintf(err, errlen, "--fault '%s': the time must be seconds >= 0", spec);
        return -1;
    }
    double arg = 0.0;
    int has_arg = 0;
    if (*end == ':') {
        const char *a = end + 1;
        errno = 0;
        arg = strtod(a, &end);
        if (end == a || *end != '\0' || errno != 0 || !isfinite(arg) || arg < 0.0) {
            snprintf(err, errlen, "--fault '%s': ARG must be a number >= 0", spec);
            return -1;
        }
        has_arg = 1;
    }
    if (p->n >= FLT_MAX_EVENTS) {
        snprintf(err, errlen, "--fault: more than %d faults", FLT_MAX_EVENTS);
        return -1;
    }
    p->ev[p->n].kind = (flt_kind_t)kind;
    p->ev[p->n].t0 = t0;
    p->ev[p->n].arg = arg;
    p->ev[p->n].has_arg = has_arg;
    p->ev[p->n].spec = spec;
    p->n++;
    return 0;
}

int flt_check_end(const flt_plan_t *p, double duration_s, double rate_hz, char *err,
                  size_t errlen)
{
    const long n_run = lround(duration_s * rate_hz); /* as sim_run counts the ticks */
    /* the same expression as the runner's tick time (sim.c), so that a
     * time written as the last tick's (e.g. 9.9998) compares equal */
    const double last = (double)(n_run - 1) / rate_hz;
    for (int i = 0; i < p->n; ++i) {
        if (n_run <= 0 || p->ev[i].t0 > last) {
            snprintf(err, errlen, "--fault '%s': %g s is past the end of the run (%g s, the "
                     "last tick at %.6g s): it would never strike", p->ev[i].spec,
                     p->ev[i].t0, duration_s, n_run > 0 ? last : 0.0);
            return -1;
        }
    }
    return 0;
}

uint8_t flt_boot_flags(const flt_plan_t *p)
{
    for (int i = 0; i < p->n; ++i) {
        if (p->ev[i].kind == FLT_WATCHDOG_RESET) {
            return SUP_BOOT_WDG;
        }
    }
    return 0U;
}

/* Active at t: from t0 for arg seconds (arg 0: until the end). */
static int s_on(const flt_event_t *e, double t)
{
    /* For these ARG is not a duration. */
    const int arg_is_duration = e->kind != FLT_OVERFORCE && e->kind != FLT_ENC_GLITCH;
    return t >= e->t0 && (!arg_is_duration || e->arg <= 0.0 || t < e->t0 + e->arg);
}

/* One tick at t0 (a glitch, an overrun). */
static int s_once(const flt_event_t *e, double t, double dt)
{
    return t >= e->t0 && t < e->t0 + dt;
}

void flt_currents(const flt_plan_t *p, double t, double i_a[2])
{
    for (int i = 0; i < p->n; ++i) {
        const flt_event_t *e = &p->ev[i];
        if (e->kind == FLT_WIRE_OPEN_L && s_on(e, t)) {
            i_a[0] = 0.0;
        } else if (e->kind == FLT_WIRE_OPEN_R && s_on(e, t)) {
            i_a[1] = 0.0;
        }
    }
}

static uint16_t s_code(double v, double range)
{
    const double c = v / range * 65536.0;
    return c <= 0.0 ? 0U : (c >= 65535.0 ? 65535U : (uint16_t)(c + 0.5));
}

void flt_raw(flt_plan_t *p, double t, double rate_hz, const double i_a_cmd[2],
             double v_range, ctl_raw_t *raw)
{
    const double dt = 1.0 / rate_hz * 0.999;
    for (int i = 0; i < p->n; ++i) {
        const flt_event_t *e = &p->ev[i];
        if (!s_on(e, t)) {
            if (e->kind == FLT_ADC_STUCK) {
                p->stuck_taken = 0;
            }
            continue;
        }
        switch (e->kind) {
        case FLT_WIRE_OPEN_L:
        case FLT_WIRE_OPEN_R: {
            /* The current source drives into its compliance limit: the
             * sense reads the rail whenever current is commanded. */
            const int ch = e->kind == FLT_WIRE_OPEN_R;
            raw->v_code[ch] = i_a_cmd[ch] > 0.0 ? 65535U : 0U;
            break;
        }
        case FLT_WIRE_SHORT_L:
        case FLT_WIRE_SHORT_R: {
            const int ch = e->kind == FLT_WIRE_SHORT_R;
            raw->v_code[ch] = s_code(i_a_cmd[ch] * 1.0, v_range); /* 1 ohm */
            break;
        }
        case FLT_OVERTEMP_L:
        case FLT_OVERTEMP_R: {
            /* The resistance of a wire well past Af (81 ohm, fig. 6.12). */
            const int ch = e->kind == FLT_OVERTEMP_R;
            raw->v_code[ch] = s_code(i_a_cmd[ch] * 81.0, v_range);
            break;
        }
        case FLT_LC_OPEN_L:
            raw->lc_code[0] = 65535U;
            break;
        case FLT_LC_OPEN_R:
            raw->lc_code[1] = 65535U;
            break;
        case FLT_LC_SHORT_L:
            raw->lc_code[0] = 0U;
            break;
        case FLT_LC_SHORT_R:
            raw->lc_code[1] = 0U;
            break;
        case FLT_SLIP_L:
            raw->lc_code[0] = 32768U; /* the wire carries no tension */
            break;
        case FLT_SLIP_R:
            raw->lc_code[1] = 32768U;
            break;
        case FLT_OVERFORCE: {
            /* An external pull on the left cell rising at ARG N/s (default
             * 50 N/s, the fastest force rate of the bed, 6.3.2) until the
             * ADC's rail: a real overload, not an open bridge. */
            const double rate_n_s = e->has_arg ? e->arg : 50.0;
            const double extra = rate_n_s * (t - e->t0);
            const double c = raw->lc_code[0] + extra / (18.0 / 65536.0);
            raw->lc_code[0] = c >= 65535.0 ? 65535U : (uint16_t)c;
            break;
        }
        case FLT_ADC_STALE:
            raw->status |= SUP_ST_ADC_STALE;
            break;
        case FLT_ADC_STUCK:
            if (!p->stuck_taken) {
                p->stuck_codes[0] = raw->lc_code[0];
                p->stuck_codes[1] = raw->lc_code[1];
                p->stuck_codes[2] = raw->v_code[0];
                p->stuck_codes[3] = raw->v_code[1];
                p->stuck_taken = 1;
            }
            raw->lc_code[0] = p->stuck_codes[0];
            raw->lc_code[1] = p->stuck_codes[1];
            raw->v_code[0] = p->stuck_codes[2];
            raw->v_code[1] = p->stuck_codes[3];
            break;
        case FLT_ENC_GLITCH:
            if (s_once(e, t, dt)) {
                raw->enc_count += e->has_arg ? (int32_t)e->arg : 1000;
            }
            break;
        case FLT_ISR_OVERRUN:
            if (s_once(e, t, dt)) {
                raw->status |= SUP_ST_ISR_OVERRUN;
            }
            break;
        case FLT_ESTOP:
            raw->din |= SUP_DIN_ESTOP;
            break;
        case FLT_LIMIT:
            raw->din |= SUP_DIN_LIMIT_HI;
            break;
        case FLT_SUPPLY_LOW:
            raw->vsup_code = 1000U; /* 1 V at the default 1 mV/code */
            break;
        default:
            break;
        }
    }
}

void flt_cmd(flt_plan_t *p, double t, double rate_hz, int operator_keepalive, ctl_cmd_t *cmd,
             uint8_t *req, uint8_t *bus_off)
{
    const double dt = 1.0 / rate_hz * 0.999;
    int keepalive = 1;
    *req = (uint8_t)SUP_REQ_NONE;
    *bus_off = 0U;
    for (int i = 0; i < p->n; ++i) {
        const flt_event_t *e = &p->ev[i];
        if (e->kind == FLT_KEEPALIVE_LOST && s_on(e, t)) {
            keepalive = 0;
        } else if (e->kind == FLT_BUS_OFF && s_on(e, t)) {
            *bus_off = 1U;
        } else if (e->kind >= FLT_REQ_CLEAR && s_once(e, t, dt)) {
            static const uint8_t reqs[] = {SUP_REQ_CLEAR, SUP_REQ_ARM, SUP_REQ_DISARM,
                                           SUP_REQ_ESTOP};
            *req = reqs[e->kind - FLT_REQ_CLEAR];
        }
    }
    /* The virtual operator's keepalives: one per tick unless lost (on a
     * bus they come in KEEPALIVE frames instead). */
    if (keepalive && operator_keepalive) {
        cmd->keepalive_seq++;
    }
}
