/* Frequency-response sweep; see ctl_sweep.h. Single exit per function
 * (MISRA C:2012 rule 15.5): each validator runs its checks in order and
 * keeps the first failure. */
#include "ctl_sweep.h"

#include <string.h>

void ctl_sweep_init(ctl_sweep_t *s)
{
    (void)memset(s, 0, sizeof *s);
    atomic_init(&s->published, 0U);
    ctl_wave_init(&s->gen);
}

ctl_sweep_err_t ctl_sweep_point(ctl_sweep_t *s, uint8_t idx, uint32_t freq_mhz, uint32_t rate_hz,
                                int32_t amp_q22, uint32_t settle_cycles, uint32_t record_cycles)
{
    ctl_sweep_err_t e = CTL_SWEEP_OK;
    /* f <= rate / 4 (CTL_SWEEP_MIN_PERIOD_TICKS), in mHz: f_mhz * 4 <=
     * rate * 1000, exact in 64 bits. */
    const uint64_t rate_mhz = (uint64_t)rate_hz * 1000U;
    const uint64_t f_mhz = (uint64_t)freq_mhz;
    /* Whole ticks per cycle, rounded to nearest (f = 0 is refused below
     * before the division would be used). */
    const uint64_t period = (f_mhz != 0U) ? ((rate_mhz + (f_mhz / 2U)) / f_mhz) : 0U;
    /* The point's length in ticks must fit the tick-side counters. */
    const uint64_t cycles = (uint64_t)settle_cycles + (uint64_t)record_cycles;
    if ((idx >= CTL_SWEEP_POINTS) || ((idx != 0U) && (idx != s->edit.npt))) {
        e = CTL_SWEEP_E_ORDER;
    } else if (rate_hz == 0U) {
        e = CTL_SWEEP_E_RATE;
    } else if ((f_mhz == 0U) || ((f_mhz * (uint64_t)CTL_SWEEP_MIN_PERIOD_TICKS) > rate_mhz) ||
               (period > 0x80000000U)) {  /* the last: ctl_wave's segment limit */
        e = CTL_SWEEP_E_FREQ;
    } else if ((record_cycles == 0U) || ((cycles * period) > 0xFFFFFFFFU)) {
        e = CTL_SWEEP_E_CYCLES;
    } else if (amp_q22 < 0) {
        e = CTL_SWEEP_E_AMP;
    } else {
        if (idx == 0U) {
            s->edit.npt = 0U;
        }
        ctl_sweep_point_t *p = &s->edit.pt[idx];
        p->period_ticks = (uint32_t)period;
        p->settle_cycles = settle_cycles;
        p->record_cycles = record_cycles;
        p->amp_q22 = amp_q22;
        s->edit.npt = (uint8_t)(idx + 1U);
    }
    return e;
}

ctl_sweep_err_t ctl_sweep_publish(ctl_sweep_t *s, int32_t off_q22)
{
    ctl_sweep_err_t e = CTL_SWEEP_E_EMPTY;
    if (s->edit.npt != 0U) {
        const unsigned next = ctl_pub_idle_slot(&s->published);
        s->edit.off_q22 = off_q22;
        s->prog[next] = s->edit;
        ctl_pub_commit(&s->published, next);
        e = CTL_SWEEP_OK;
    }
    return e;
}

void ctl_sweep_stop(ctl_sweep_t *s)
{
    const unsigned next = ctl_pub_idle_slot(&s->published);
    s->prog[next].npt = 0U;
    ctl_pub_commit(&s->published, next);
}

uint32_t ctl_sweep_point_freq_mhz(const ctl_sweep_t *s, uint8_t idx, uint32_t rate_hz)
{
    uint32_t f = 0U;
    if (idx < s->edit.npt) {
        const uint64_t per = (uint64_t)s->edit.pt[idx].period_ticks;
        f = (uint32_t)((((uint64_t)rate_hz * 1000U) + (per / 2U)) / per);
    }
    return f;
}

/* Program the generator with point s->pt: one SINE segment of one period
 * around off, repeated until the next point replaces it. The tick-side
 * generator picks it up at its next step, from phase 0. Returns 0 if the
 * generator refused it (cannot happen for a point ctl_sweep_point
 * accepted: the period is 4..2^31 ticks); the sweep then stops. */
static int s_start_point(ctl_sweep_t *s, const ctl_sweep_prog_t *p)
{
    const ctl_sweep_point_t *q = &p->pt[s->pt];
    int ok = 0;
    s->cyc = 0U;
    s->k = 0U;
    if ((ctl_wave_segment(&s->gen, 0U, (uint8_t)CTL_WAVE_SINE, q->amp_q22, p->off_q22,
                          q->period_ticks, 0U) == CTL_WAVE_OK) &&
        (ctl_wave_segment(&s->gen, 1U, (uint8_t)CTL_WAVE_OFF, 0, 0, 0U, 0U) == CTL_WAVE_OK)) {
        s->state = (q->settle_cycles != 0U) ? CTL_SWEEP_SETTLING
                                            : CTL_SWEEP_RECORDING;
        ok = 1;
    } else {
        ctl_wave_stop(&s->gen);
    }
    return ok;
}

/* End of a cycle of the point playing: settle -> record, next point, done. */
static void s_cycle_done(ctl_sweep_t *s, const ctl_sweep_prog_t *p)
{
    const ctl_sweep_point_t *q = &p->pt[s->pt];
    s->k = 0U;
    s->cyc++;
    if (s->cyc == q->settle_cycles) {
        s->state = CTL_SWEEP_RECORDING;
    }
    /* settle + record < 2^32 (checked by ctl_sweep_point) */
    if (s->cyc >= (q->settle_cycles + q->record_cycles)) {
        if (((uint32_t)s->pt + 1U) >= (uint32_t)p->npt) {
            s->state = CTL_SWEEP_DONE;
            ctl_wave_stop(&s->gen);
        } else {
            s->pt++;
            if (s_start_point(s, p) == 0) {
                s->state = CTL_SWEEP_DONE;
            }
        }
    }
}

uint8_t isr_ctl_sweep_run(ctl_sweep_t *s, unsigned pub, int32_t *ref_q22, uint8_t *point)
{
    const ctl_sweep_prog_t *p = &s->prog[pub & 1U];
    if ((pub | CTL_PUB_LIVE) != s->seen) {
        /* A new schedule (or a stop): start it from its first point. */
        s->seen = pub;
        s->pt = 0U;
        s->state = CTL_SWEEP_IDLE;
        if ((p->npt == 0U) || (s_start_point(s, p) == 0)) {
            s->state = CTL_SWEEP_IDLE;
            ctl_wave_stop(&s->gen);
        } else {
            s->seen = pub | CTL_PUB_LIVE;
        }
    }
    const ctl_sweep_state_t st = s->state;
    if ((st != CTL_SWEEP_IDLE) && (point != NULL)) {
        *point = s->pt;
    }
    if (st == CTL_SWEEP_DONE) {
        *ref_q22 = p->off_q22;
    } else if (st != CTL_SWEEP_IDLE) {
        int32_t v = p->off_q22;
        (void)isr_ctl_wave_step(&s->gen, &v); /* 1 while the point's program plays */
        *ref_q22 = v;
        if (++s->k >= p->pt[s->pt].period_ticks) {
            s_cycle_done(s, p);
        }
    } else {
        /* IDLE: the setpoint stands, nothing written */
    }
    return (uint8_t)st;
}
