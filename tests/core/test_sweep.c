/* The board's frequency-response sweep (ctl_sweep.c, thesis 4.2.2): the
 * frequencies, amplitudes and durations played against the schedule, the
 * phase continuity at point changes, the settle/record states, the
 * double-buffered hand-over, and refused schedules changing nothing; the
 * `sweep` frame's handler (firmware/service/svc_sweep_rx.c) from packed
 * frames; the tick bit-identical to the one that programmed a waveform
 * generator at each point change, over random schedules. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "core_test_util.h"
#include "ctl_sweep.h"
#include "svc_sweep_rx.h"

#define Q22(x) ((int32_t)lround((x) * 4194304.0))
#define TO_D(q) ((double)(q) / 4194304.0)
#define RATE 5000U
#define PI 3.14159265358979323846

/* Bound on the generated value against the closed form: ctl_wave's sine
 * table interpolation error 4.7e-6 of the amplitude (ctl_wave.c) plus the
 * Q22/Q30 rounding, 2 LSB of Q22 (as tests/core/test_wave.c), plus the
 * phase step's truncation (inc = floor(2^32 / per)): the phase lags by
 * less than per / 2^32 of a cycle at the end of a cycle, worth
 * amp * 2 pi * per / 2^32. */
static double s_bound(double amp, uint32_t per)
{
    return 4.7e-6 * fabs(amp) + 2.0 / 4194304.0 + fabs(amp) * 2.0 * PI * per / 4294967296.0;
}

/* The fig. 4.12 schedule's shape (tools/sysid/make_sweep.py): 4.2.2's
 * a + b sin(wt), b growing with f; few cycles so the test stays short. */
typedef struct {
    double f_hz, amp_w;
    uint32_t settle, record;
} pt_t;

static const pt_t s_pts[] = {
    {0.5, 0.05, 1U, 2U}, {3.0, 0.2, 3U, 4U}, {7.0, 0.3, 0U, 5U}, {100.0, 0.47, 40U, 30U},
};
#define NPTS (sizeof s_pts / sizeof s_pts[0])

static void s_load(ctl_sweep_t *s, double off)
{
    ctl_sweep_init(s);
    for (uint8_t i = 0; i < NPTS; ++i) {
        assert_int_equal(ctl_sweep_point(s, i, (uint32_t)lround(s_pts[i].f_hz * 1000.0), RATE,
                                         Q22(s_pts[i].amp_w), s_pts[i].settle, s_pts[i].record),
                         CTL_SWEEP_OK);
    }
    assert_int_equal(ctl_sweep_publish(s, Q22(off)), CTL_SWEEP_OK);
}

/* Every point: duration (settle + record) whole cycles of round(rate/f)
 * ticks; values off + amp sin(2 pi k / period); states SETTLING then
 * RECORDING; peak amplitude; phase continuous across point changes; DONE
 * holds off. */
static void test_schedule_played(void **state)
{
    (void)state;
    const double off = 0.588235; /* W: fig4.12's a (1 N / 1.7 N/W) */
    static ctl_sweep_t s;
    s_load(&s, off);
    double prev = off;
    for (uint8_t i = 0; i < NPTS; ++i) {
        const pt_t *p = &s_pts[i];
        const uint32_t per = (uint32_t)lround((double)RATE / p->f_hz);
        /* reported frequency: rate / period, mHz (3 Hz -> 1667 ticks) */
        const double f_played = (double)RATE / per;
        assert_int_equal(ctl_sweep_point_freq_mhz(&s, i, RATE), (uint32_t)lround(f_played * 1000.0));
        assert_true(fabs(f_played - p->f_hz) <= p->f_hz * p->f_hz / (2.0 * RATE) + 1e-12);
        const uint32_t n = per * (p->settle + p->record);
        double peak = 0.0, worst = 0.0;
        /* The largest tick-to-tick change of the sine is amp * 2 pi / per;
         * at a point change the command must move no more than that. */
        const double slope = p->amp_w * 2.0 * PI / per;
        uint32_t ups = 0U;
        double last = 0.0;
        for (uint32_t k = 0; k < n; ++k) {
            int32_t r = 0;
            uint8_t pt = 255U;
            const uint8_t st = isr_ctl_sweep_step(&s, &r, &pt);
            assert_int_equal(pt, i);
            assert_int_equal(st, (k < per * p->settle) ? CTL_SWEEP_SETTLING : CTL_SWEEP_RECORDING);
            const double v = TO_D(r);
            /* closed form of the Q22 values the board holds */
            const double want = TO_D(Q22(off)) + TO_D(Q22(p->amp_w)) * sin(2.0 * PI * (double)(k % per) / per);
            worst = fmax(worst, fabs(v - want));
            peak = fmax(peak, fabs(v - off));
            if (k == 0U) {
                /* continuity: starts at phase 0, where the last point ended */
                assert_true(fabs(v - off) <= s_bound(p->amp_w, per));
                assert_true(fabs(v - prev) <= slope + s_bound(p->amp_w, per));
            }
            if (k > 0U && last - off <= 0.0 && v - off > 0.0) {
                ups++;
            }
            last = v;
            prev = v;
        }
        assert_true(worst <= s_bound(p->amp_w, per));
        /* period a multiple of 4 ticks here except 3 and 7 Hz: the peak
         * is within the sampling of the crest, 1 - cos(2 pi / per). */
        assert_true(peak <= p->amp_w + s_bound(p->amp_w, per));
        assert_true(peak >= p->amp_w * cos(2.0 * PI / per) - s_bound(p->amp_w, per));
        /* upward crossings of the mean: one per cycle after the first
         * sample (which sits on the mean) */
        assert_int_equal(ups, p->settle + p->record);
    }
    for (int k = 0; k < 100; ++k) {
        int32_t r = 0;
        uint8_t pt = 255U;
        assert_int_equal(isr_ctl_sweep_step(&s, &r, &pt), CTL_SWEEP_DONE);
        assert_int_equal(r, Q22(off));
        assert_int_equal(pt, NPTS - 1U);
    }
}

/* Bad schedules are refused with their reason and change nothing: the
 * schedule being received keeps its points, the one playing plays on. */
static void test_refusals(void **state)
{
    (void)state;
    static ctl_sweep_t s;
    ctl_sweep_init(&s);
    assert_int_equal(ctl_sweep_publish(&s, Q22(0.5)), CTL_SWEEP_E_EMPTY);
    assert_int_equal(ctl_sweep_point(&s, 0, 1000U, RATE, Q22(0.1), 1U, 2U), CTL_SWEEP_OK);
    ctl_sweep_prog_t before = s.edit;
    const unsigned pub = atomic_load(&s.published);
    /* f above rate / 4: 1250.001 Hz at 5 kHz; rate / 4 itself is allowed */
    assert_int_equal(ctl_sweep_point(&s, 1, 1250001U, RATE, Q22(0.1), 1U, 2U), CTL_SWEEP_E_FREQ);
    assert_int_equal(ctl_sweep_point(&s, 1, 0U, RATE, Q22(0.1), 1U, 2U), CTL_SWEEP_E_FREQ);
    /* zero record cycles, and a point longer than 2^32 ticks */
    assert_int_equal(ctl_sweep_point(&s, 1, 1000U, RATE, Q22(0.1), 5U, 0U), CTL_SWEEP_E_CYCLES);
    assert_int_equal(ctl_sweep_point(&s, 1, 100U, RATE, Q22(0.1), 0U, 100000U), CTL_SWEEP_E_CYCLES);
    assert_int_equal(ctl_sweep_point(&s, 1, 1000U, RATE, -1, 1U, 2U), CTL_SWEEP_E_AMP);
    assert_int_equal(ctl_sweep_point(&s, 1, 1000U, 0U, Q22(0.1), 1U, 2U), CTL_SWEEP_E_RATE);
    /* out of sequence, and beyond the table */
    assert_int_equal(ctl_sweep_point(&s, 2, 1000U, RATE, Q22(0.1), 1U, 2U), CTL_SWEEP_E_ORDER);
    assert_int_equal(ctl_sweep_point(&s, CTL_SWEEP_POINTS, 1000U, RATE, Q22(0.1), 1U, 2U),
                     CTL_SWEEP_E_ORDER);
    assert_memory_equal(&before, &s.edit, sizeof before);
    assert_int_equal(atomic_load(&s.published), pub);
    /* the boundary cases that are valid */
    assert_int_equal(ctl_sweep_point(&s, 1, 1250000U, RATE, Q22(0.1), 0U, 1U), CTL_SWEEP_OK);
    assert_int_equal(s.edit.pt[1].period_ticks, CTL_SWEEP_MIN_PERIOD_TICKS);
    assert_int_equal(ctl_sweep_point(&s, 2, 100U, RATE, 0, 0U, 85899U), CTL_SWEEP_OK);
    assert_int_equal(s.edit.npt, 3U);
    /* Nothing plays until published. */
    int32_t r = 1234;
    uint8_t pt = 7U;
    assert_int_equal(isr_ctl_sweep_step(&s, &r, &pt), CTL_SWEEP_IDLE);
    assert_int_equal(r, 1234);
    assert_int_equal(pt, 7U);
}

/* A new schedule replaces the one playing from its first point, phase 0;
 * stop hands the reference back to the setpoint. */
static void test_handover_and_stop(void **state)
{
    (void)state;
    static ctl_sweep_t s;
    s_load(&s, 1.0);
    int32_t r = 0;
    uint8_t pt = 0U;
    /* 0.5 Hz point: 1 settle cycle of 10000 ticks, then recording */
    for (int k = 0; k < 12345; ++k) {
        (void)isr_ctl_sweep_step(&s, &r, &pt);
    }
    /* main loop builds a new one meanwhile: playing goes on unchanged */
    assert_int_equal(ctl_sweep_point(&s, 0, 10000U, RATE, Q22(0.25), 0U, 3U), CTL_SWEEP_OK);
    assert_int_equal(isr_ctl_sweep_step(&s, &r, &pt), CTL_SWEEP_RECORDING);
    assert_int_equal(pt, 0U);
    const double want0 = 1.0 + 0.05 * sin(2.0 * PI * 2345.0 / 10000.0);
    assert_true(fabs(TO_D(r) - want0) <= s_bound(0.05, 10000U));
    assert_int_equal(ctl_sweep_publish(&s, Q22(2.0)), CTL_SWEEP_OK);
    for (uint32_t k = 0; k < 1500U; ++k) {
        assert_int_equal(isr_ctl_sweep_step(&s, &r, &pt), CTL_SWEEP_RECORDING);
        assert_int_equal(pt, 0U);
        const double want = 2.0 + 0.25 * sin(2.0 * PI * (double)(k % 500U) / 500.0);
        assert_true(fabs(TO_D(r) - want) <= s_bound(0.25, 500U));
    }
    assert_int_equal(isr_ctl_sweep_step(&s, &r, &pt), CTL_SWEEP_DONE);
    ctl_sweep_stop(&s);
    r = 99;
    assert_int_equal(isr_ctl_sweep_step(&s, &r, &pt), CTL_SWEEP_IDLE);
    assert_int_equal(r, 99);
}

/* The control rate the handler is told (test_rx_frames changes it). */
static uint32_t s_rx_rate = RATE;

/* One frame through the generated pack/unpack, then the handler. */
static sma_proto_err_t s_frame(ctl_sweep_t *s, uint8_t point, uint16_t settle, double f_hz,
                               double amp, uint16_t record, int32_t off_q22, uint8_t *pub,
                               uint16_t *detail)
{
    sma_sweep_msg_t m = {point, settle, (uint16_t)lround(f_hz * 100.0),
                         (uint16_t)lround(amp * 4096.0), record};
    uint8_t buf[8];
    uint16_t d = 0U;
    assert_int_equal(sma_pack_sweep(&m, buf), SMA_LEN_SWEEP);
    sma_sweep_msg_t back;
    assert_int_equal(sma_unpack_sweep(&back, buf, SMA_LEN_SWEEP, &d), SMA_PROTO_ERR_OK);
    return svc_sweep_rx(s, &back, s_rx_rate, off_q22, pub, detail);
}

/* Bus units to the core (0.01 Hz, Q12 amplitude), the end frame publishing
 * around the setpoint, refusals with their signal index, and stop. */
static void test_rx_frames(void **state)
{
    (void)state;
    static ctl_sweep_t s;
    ctl_sweep_init(&s);
    uint8_t pub = 9U;
    uint16_t det = 9U;
    assert_int_equal(s_frame(&s, 0, 2, 10.0, 0.25, 3, 0, &pub, &det), SMA_PROTO_ERR_OK);
    assert_int_equal(pub, 0U);
    assert_int_equal(s.edit.pt[0].period_ticks, 500U);
    assert_int_equal(s.edit.pt[0].amp_q22, Q22(0.25));
    /* The frame reaches 655.35 Hz, below rate / 4 at 5 kHz; at a 2 kHz
     * control rate 500.01 Hz is above rate / 4 and refused, 500 Hz is not. */
    s_rx_rate = 2000U;
    assert_int_equal(s_frame(&s, 1, 0, 500.01, 0.1, 3, 0, &pub, &det), SMA_PROTO_ERR_RANGE);
    assert_int_equal(det, SVC_SWEEP_SIG_FREQ);
    assert_int_equal(s.edit.npt, 1U);
    assert_int_equal(s_frame(&s, 0, 0, 500.0, 0.1, 3, 0, &pub, &det), SMA_PROTO_ERR_OK);
    assert_int_equal(s.edit.pt[0].period_ticks, 4U);
    s_rx_rate = RATE;
    assert_int_equal(s_frame(&s, 0, 2, 10.0, 0.25, 3, 0, &pub, &det), SMA_PROTO_ERR_OK);
    assert_int_equal(s_frame(&s, 1, 0, 0.0, 0.1, 3, 0, &pub, &det), SMA_PROTO_ERR_RANGE);
    assert_int_equal(det, SVC_SWEEP_SIG_FREQ);
    /* 0.01 Hz x 65535 cycles = 3.3e10 ticks > 2^32 */
    assert_int_equal(s_frame(&s, 1, 0, 0.01, 0.1, 65535, 0, &pub, &det), SMA_PROTO_ERR_RANGE);
    assert_int_equal(det, SVC_SWEEP_SIG_RECORD);
    assert_int_equal(s_frame(&s, 3, 0, 1.0, 0.1, 3, 0, &pub, &det), SMA_PROTO_ERR_STATE);
    /* an end frame that is not at the end of what was received */
    assert_int_equal(s_frame(&s, 2, 0, 0.0, 0.0, 0, Q22(0.6), &pub, &det), SMA_PROTO_ERR_STATE);
    assert_int_equal(pub, 0U);
    assert_int_equal(s.edit.npt, 1U);
    int32_t r = 77;
    uint8_t pt = 0U;
    assert_int_equal(isr_ctl_sweep_step(&s, &r, &pt), CTL_SWEEP_IDLE);
    /* end: plays around the setpoint handed in (a = 0.6 W) */
    assert_int_equal(s_frame(&s, 1, 0, 0.0, 0.0, 0, Q22(0.6), &pub, &det), SMA_PROTO_ERR_OK);
    assert_int_equal(pub, 1U);
    assert_int_equal(isr_ctl_sweep_step(&s, &r, &pt), CTL_SWEEP_SETTLING);
    assert_int_equal(r, Q22(0.6));
    for (int k = 1; k < 125; ++k) {
        (void)isr_ctl_sweep_step(&s, &r, &pt);
    }
    /* a quarter period of 10 Hz (125 ticks) later: the crest */
    (void)isr_ctl_sweep_step(&s, &r, &pt);
    assert_true(fabs(TO_D(r) - (0.6 + 0.25)) <= s_bound(0.25, 500U));
    /* point 0 with record 0: stop */
    assert_int_equal(s_frame(&s, 0, 0, 0.0, 0.0, 0, 0, &pub, &det), SMA_PROTO_ERR_OK);
    r = 5;
    assert_int_equal(isr_ctl_sweep_step(&s, &r, &pt), CTL_SWEEP_IDLE);
    assert_int_equal(r, 5);
}

/* The tick as it was before its point constants moved to the main loop,
 * kept as the reference: at each point change it programs a waveform
 * generator (ctl_wave.h) with one SINE segment of one period, repeated,
 * through ctl_wave_segment (the 64-bit division and the program copy the
 * tick no longer does), plays the generator every tick with the mean as
 * the value it writes over, and counts the ticks of a cycle against the
 * period itself. The schedule is the model's own copy of what the main
 * loop accepted. The new tick must agree with it on every tick: state,
 * point and reference. */
typedef struct {
    uint32_t per, settle, record;
    int32_t amp;
} mpt_t;

typedef struct {
    mpt_t pt[CTL_SWEEP_POINTS];
    uint8_t npt;
    int32_t off;
} msched_t;

typedef struct {
    msched_t sched;    /* the schedule published last (npt 0: a stop) */
    uint8_t fresh;     /* published since the model's last tick */
    ctl_wave_t gen;
    uint8_t state, pt;
    uint32_t cyc, k;
} model_t;

static void s_m_start_point(model_t *m)
{
    const mpt_t *q = &m->sched.pt[m->pt];
    m->cyc = 0U;
    m->k = 0U;
    assert_int_equal(ctl_wave_segment(&m->gen, 0U, CTL_WAVE_SINE, q->amp, m->sched.off, q->per, 0U),
                     CTL_WAVE_OK);
    assert_int_equal(ctl_wave_segment(&m->gen, 1U, CTL_WAVE_OFF, 0, 0, 0U, 0U), CTL_WAVE_OK);
    m->state = (q->settle != 0U) ? CTL_SWEEP_SETTLING : CTL_SWEEP_RECORDING;
}

static uint8_t s_m_step(model_t *m, int32_t *ref, uint8_t *point)
{
    if (m->fresh != 0U) {
        m->fresh = 0U;
        m->pt = 0U;
        m->state = CTL_SWEEP_IDLE;
        if (m->sched.npt == 0U) {
            ctl_wave_stop(&m->gen);
        } else {
            s_m_start_point(m);
        }
    }
    const uint8_t st = m->state;
    if (st != CTL_SWEEP_IDLE) {
        *point = m->pt;
    }
    if (st == CTL_SWEEP_DONE) {
        *ref = m->sched.off;
    } else if (st != CTL_SWEEP_IDLE) {
        int32_t v = m->sched.off;
        (void)isr_ctl_wave_step(&m->gen, &v);
        *ref = v;
        const mpt_t *q = &m->sched.pt[m->pt];
        if (++m->k >= q->per) {
            m->k = 0U;
            m->cyc++;
            if (m->cyc == q->settle) {
                m->state = CTL_SWEEP_RECORDING;
            }
            if (m->cyc >= q->settle + q->record) {
                if (m->pt + 1U >= m->sched.npt) {
                    m->state = CTL_SWEEP_DONE;
                    ctl_wave_stop(&m->gen);
                } else {
                    m->pt++;
                    s_m_start_point(m);
                }
            }
        }
    }
    return st;
}

static uint64_t s_rng = 0x2545F4914F6CDD1DULL;

static uint32_t s_rand(void)
{
    return tu_xorshift32(&s_rng);
}

/* Means and amplitudes: small, any, and the int32 extremes (off + b sin
 * saturates at both ends). */
static int32_t s_rand_off(void)
{
    switch (s_rand() % 5U) {
    case 0: return INT32_MAX;
    case 1: return INT32_MIN;
    case 2: return (int32_t)s_rand();
    default: return (int32_t)(s_rand() % 8388609U) - 4194304;
    }
}

static int32_t s_rand_amp(void)
{
    switch (s_rand() % 5U) {
    case 0: return INT32_MAX;
    case 1: return 0;
    case 2: return (int32_t)(s_rand() >> 1);
    default: return (int32_t)(s_rand() % 4194305U);
    }
}

/* A point the main loop accepts: mostly short periods (4 ticks, rate / 4,
 * included) and few cycles, so that runs reach cycle ends, settle/record
 * changes and point changes; sometimes a long period at a high control
 * rate (up to 2^31 ticks, the generator's longest segment), cut short by
 * the next event. Returns 0 if ctl_sweep_point refused it (then nothing
 * changed and the model keeps nothing). */
static int s_rand_point(ctl_sweep_t *s, uint8_t idx, mpt_t *q)
{
    uint32_t rate = RATE;
    uint32_t f_mhz;
    switch (s_rand() % 8U) {
    case 0:
        rate = 1U + s_rand() % 4000000U;
        f_mhz = 1U + s_rand() % 1000U;
        break;
    case 1:
        f_mhz = RATE * 250U; /* rate / 4: 4 ticks */
        break;
    case 2:
        f_mhz = 1U + s_rand() % (RATE * 250U);
        break;
    default:
        f_mhz = (RATE * 1000U) / (4U + s_rand() % 60U);
        break;
    }
    const uint32_t settle = (s_rand() % 3U == 0U) ? 0U : s_rand() % 4U;
    const uint32_t record = (s_rand() % 8U == 0U) ? 0U : 1U + s_rand() % 4U; /* 0: refused */
    const int32_t amp = s_rand_amp();
    if (ctl_sweep_point(s, idx, f_mhz, rate, amp, settle, record) != CTL_SWEEP_OK) {
        return 0;
    }
    /* The period as the old main loop worked it out: round(rate / f). */
    const uint64_t rate_mhz = (uint64_t)rate * 1000U;
    q->per = (uint32_t)((rate_mhz + f_mhz / 2U) / f_mhz);
    assert_int_equal(s->edit.pt[idx].period_ticks, q->per);
    q->settle = settle;
    q->record = record;
    q->amp = amp;
    return 1;
}

static void test_bit_identical_to_old_tick(void **state)
{
    (void)state;
    static ctl_sweep_t s;
    static model_t m;
    ctl_sweep_init(&s);
    memset(&m, 0, sizeof m);
    ctl_wave_init(&m.gen);
    msched_t edit;
    memset(&edit, 0, sizeof edit);
    long ticks = 0, playing = 0, changes = 0, dones = 0;
    for (int ev = 0; ev < 20000; ++ev) {
        const uint32_t what = s_rand() % 16U;
        if (what < 9U) {
            /* a whole schedule, 1..CTL_SWEEP_POINTS points, published */
            const uint8_t n = (uint8_t)(1U + s_rand() % CTL_SWEEP_POINTS);
            uint8_t got = 0U;
            for (uint8_t i = 0; i < n; ++i) {
                if (s_rand_point(&s, got, &edit.pt[got]) != 0) {
                    got++;
                }
            }
            if (got != 0U) {
                edit.npt = got;
                edit.off = s_rand_off();
                assert_int_equal(ctl_sweep_publish(&s, edit.off), CTL_SWEEP_OK);
                m.sched = edit;
                m.fresh = 1U;
            }
        } else if (what < 10U) {
            ctl_sweep_stop(&s);
            m.sched.npt = 0U;
            m.fresh = 1U;
        } else if (what < 11U) {
            /* half a schedule, not published: nothing changes */
            mpt_t scratch;
            (void)s_rand_point(&s, 0U, &scratch);
        } else {
            /* no event */
        }
        const uint32_t run = (s_rand() % 4U == 0U) ? s_rand() % 3000U : s_rand() % 120U;
        for (uint32_t t = 0; t < run; ++t) {
            int32_t a = 0x5A5A5A5A, b = 0x5A5A5A5A;
            uint8_t pa = 0xA5U, pb = 0xA5U;
            const uint8_t before = m.pt;
            const uint8_t ra = isr_ctl_sweep_step(&s, &a, &pa);
            const uint8_t rb = s_m_step(&m, &b, &pb);
            if (ra != rb || a != b || pa != pb) {
                fail_msg("event %d tick %u: sweep %u %d pt %u, old tick %u %d pt %u", ev, t, ra,
                         (int)a, pa, rb, (int)b, pb);
            }
            ticks++;
            playing += (ra == CTL_SWEEP_SETTLING || ra == CTL_SWEEP_RECORDING) ? 1 : 0;
            changes += (m.pt == before + 1U) ? 1 : 0; /* a restart goes to point 0 */
            dones += (rb != CTL_SWEEP_DONE && m.state == CTL_SWEEP_DONE) ? 1 : 0;
        }
    }
    /* The runs must have reached the rare ticks, or the check says little:
     * floors at about a tenth of what this seed reaches (17 383 point
     * changes and 1 707 finished schedules over the 20 000 events), so a
     * generator of events that stopped producing them fails. */
    assert_true(changes > 1000);
    assert_true(dones > 100);
    print_message("%ld ticks, %ld playing, %ld point changes, %ld schedules done: "
                  "bit-identical\n", ticks, playing, changes, dones);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_schedule_played),
        cmocka_unit_test(test_refusals),
        cmocka_unit_test(test_handover_and_stop),
        cmocka_unit_test(test_rx_frames),
        cmocka_unit_test(test_bit_identical_to_old_tick),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
