/* Frequency-response sweep; see ctl_sweep.h. Single exit per function
 * (MISRA C:2012 rule 15.5): each validator runs its checks in order and
 * keeps the first failure. */
#include "ctl_sweep.h"

#include <string.h>

void ctl_sweep_init(ctl_sweep_t *s)
{
    (void)memset(s, 0, sizeof *s);
    atomic_init(&s->published, 0U);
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
               (period > 0x80000000U)) {  /* the last: keeps inc_q32 >= 2 */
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
        p->amp_q22 = amp_q22;
        /* The generator's SINE constants (ctl_wave_segment) for a segment
         * of period ticks, 4 <= period <= 2^31: inc = floor(2^32 / period)
         * is 2 .. 2^30, and (period - 1) inc <= 2^32 - inc, so the 32-bit
         * product is exact. The point lasts settle + record cycles, below
         * 2^32 since (settle + record) period < 2^32 (checked above). */
        p->inc_q32 = (uint32_t)(0x100000000ULL / period);
        p->ph_last_q32 = ((uint32_t)period - 1U) * p->inc_q32;
        p->end_cycles = (uint32_t)cycles;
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

/* Point s->pt of p starts: its first cycle, phase 0. */
static void s_start_point(ctl_sweep_t *s, const ctl_sweep_prog_t *p)
{
    const ctl_sweep_point_t *q = &p->pt[s->pt];
    s->cur = q;
    s->cyc = 0U;
    s->ph_q32 = 0U;
    s->state = (q->settle_cycles != 0U) ? CTL_SWEEP_SETTLING : CTL_SWEEP_RECORDING;
}

/* The last tick of a cycle of the point playing has played: settle ->
 * record, the next point of the schedule published as pub, or done (the
 * reference then holds off). */
static void s_cycle_done(ctl_sweep_t *s, unsigned pub)
{
    const ctl_sweep_point_t *q = s->cur;
    const uint32_t cyc = s->cyc + 1U;   /* <= end_cycles < 2^32 */
    s->cyc = cyc;
    s->ph_q32 = 0U;
    if (cyc == q->settle_cycles) {
        s->state = CTL_SWEEP_RECORDING;
    }
    if (cyc >= q->end_cycles) {
        const ctl_sweep_prog_t *p = &s->prog[pub & 1U];
        if (((uint32_t)s->pt + 1U) >= (uint32_t)p->npt) {
            s->state = CTL_SWEEP_DONE;
        } else {
            s->pt++;
            s_start_point(s, p);
        }
    }
}

/* Tick: the point's constants are read through s->cur (set by
 * s_start_point), the program's header only when a schedule starts or a
 * point ends. A tick is the generator's SINE step (isr_ctl_wave_step: the
 * value, one phase add); a cycle's last tick adds a few loads and stores,
 * a point change a few more. *point is the point this tick played. */
uint8_t isr_ctl_sweep_run(ctl_sweep_t *s, unsigned pub, int32_t *ref_q22, uint8_t *point)
{
    if ((pub | CTL_PUB_LIVE) != s->seen) {
        /* A new schedule (or a stop): start it from its first point. */
        const ctl_sweep_prog_t *p = &s->prog[pub & 1U];
        s->seen = pub;
        s->pt = 0U;
        s->state = CTL_SWEEP_IDLE;
        if (p->npt != 0U) {
            s->off_q22 = p->off_q22;
            s_start_point(s, p);
            s->seen = pub | CTL_PUB_LIVE;
        }
    }
    const ctl_sweep_state_t st = s->state;
    if ((st != CTL_SWEEP_IDLE) && (point != NULL)) {
        *point = s->pt;
    }
    if (st == CTL_SWEEP_DONE) {
        *ref_q22 = s->off_q22;
    } else if (st != CTL_SWEEP_IDLE) {
        const ctl_sweep_point_t *q = s->cur;
        const uint32_t ph = s->ph_q32;
        *ref_q22 = q_add(s->off_q22, ctl_wave_sine(q->amp_q22, ph));
        if (ph != q->ph_last_q32) {
            s->ph_q32 = ph + q->inc_q32;
        } else {
            s_cycle_done(s, pub);
        }
    } else {
        /* IDLE: the setpoint stands, nothing written */
    }
    return (uint8_t)st;
}
