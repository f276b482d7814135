/* The board's waveform generator (ctl_wave.c): each shape against its
 * closed form, sequencing and repeats, the double-buffered hand-over,
 * refused segments changing nothing, and the tick bit for bit against a
 * direct model of the generator's definition over random programs. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "core_test_util.h"
#include "ctl_wave.h"

#define Q22(x) ((int32_t)lround((x) * 4194304.0))
#define TO_D(q) ((double)(q) / 4194304.0)

/* Bound on the generator's error against the closed form: the sine table's
 * interpolation error 4.7e-6 of the amplitude (ctl_wave.c) plus rounding
 * of the Q22/Q32 products (2 LSB of Q22). */
static double s_bound(double amp)
{
    return 4.7e-6 * fabs(amp) + 2.0 / 4194304.0;
}

static void test_shapes(void **state)
{
    (void)state;
    const double amp = 1.5, off = 0.25;
    const uint32_t len = 1000U;
    const double pi = 3.14159265358979323846;
    for (uint8_t shape = CTL_WAVE_STEP; shape <= CTL_WAVE_TRAPEZOID; ++shape) {
        ctl_wave_t w;
        ctl_wave_init(&w);
        assert_int_equal(ctl_wave_segment(&w, 0, shape, Q22(amp), Q22(off), len, 1), CTL_WAVE_OK);
        assert_int_equal(ctl_wave_segment(&w, 1, CTL_WAVE_OFF, 0, 0, 0, 1), CTL_WAVE_OK);
        double worst = 0.0;
        for (uint32_t k = 0; k < len; ++k) {
            int32_t r = 0;
            assert_int_equal(isr_ctl_wave_step(&w, &r), 1);
            const double u = (double)k / len;
            double want;
            switch (shape) {
            case CTL_WAVE_STEP: want = off + amp; break;
            case CTL_WAVE_RAMP: want = off + amp * u; break;
            case CTL_WAVE_SINE: want = off + amp * sin(2.0 * pi * u); break;
            default:
                want = off + (u < 0.25 ? amp * 4.0 * u : u < 0.5 ? amp
                              : u < 0.75 ? amp * (1.0 - 4.0 * (u - 0.5)) : 0.0);
                break;
            }
            const double e = fabs(TO_D(r) - want);
            worst = e > worst ? e : worst;
        }
        /* The ramp's phase uses floor(2^32/len): u is short by at most
         * len * 2^-32 (2.3e-7 here), inside the bound. */
        print_message("shape %u: worst %.3g, bound %.3g\n", shape, worst, s_bound(amp));
        assert_true(worst <= s_bound(amp));
        /* Played once: holds the last value afterwards. */
        int32_t a = 0, b = 0;
        assert_int_equal(isr_ctl_wave_step(&w, &a), 1);
        assert_int_equal(isr_ctl_wave_step(&w, &b), 1);
        assert_int_equal(a, b);
    }
}

static void test_sequence_and_repeat(void **state)
{
    (void)state;
    ctl_wave_t w;
    ctl_wave_init(&w);
    int32_t r = 123;
    /* Nothing started: the setpoint stands. */
    assert_int_equal(isr_ctl_wave_step(&w, &r), 0);
    assert_int_equal(r, 123);
    /* A staircase 1 N for 3 ticks, 2 N for 2 ticks, played twice. */
    assert_int_equal(ctl_wave_segment(&w, 0, CTL_WAVE_STEP, Q22(1.0), 0, 3, 0), CTL_WAVE_OK);
    assert_int_equal(ctl_wave_segment(&w, 1, CTL_WAVE_STEP, Q22(2.0), 0, 2, 0), CTL_WAVE_OK);
    /* Not yet published: still the setpoint. */
    assert_int_equal(isr_ctl_wave_step(&w, &r), 0);
    assert_int_equal(ctl_wave_segment(&w, 2, CTL_WAVE_OFF, 0, 0, 0, 2), CTL_WAVE_OK);
    const double want[] = {1, 1, 1, 2, 2, 1, 1, 1, 2, 2, 2, 2};
    for (size_t i = 0; i < sizeof want / sizeof want[0]; ++i) {
        assert_int_equal(isr_ctl_wave_step(&w, &r), 1);
        assert_int_equal(r, Q22(want[i]));
    }
    /* Stop: back to the setpoint. */
    ctl_wave_stop(&w);
    r = 7;
    assert_int_equal(isr_ctl_wave_step(&w, &r), 0);
    assert_int_equal(r, 7);
}

static void test_forever_and_restart(void **state)
{
    (void)state;
    ctl_wave_t w;
    ctl_wave_init(&w);
    assert_int_equal(ctl_wave_segment(&w, 0, CTL_WAVE_RAMP, Q22(1.0), 0, 4, 0), CTL_WAVE_OK);
    assert_int_equal(ctl_wave_segment(&w, 1, CTL_WAVE_OFF, 0, 0, 0, 0), CTL_WAVE_OK);
    int32_t r = 0;
    for (int i = 0; i < 4000; ++i) {
        assert_int_equal(isr_ctl_wave_step(&w, &r), 1);
        assert_int_equal(r, Q22(0.25 * (i % 4)));
    }
    /* A new program restarts from its first segment at the next tick, even
     * mid-segment of the old one. */
    assert_int_equal(isr_ctl_wave_step(&w, &r), 1);
    assert_int_equal(ctl_wave_segment(&w, 0, CTL_WAVE_STEP, Q22(-3.0), 0, 10, 0), CTL_WAVE_OK);
    assert_int_equal(ctl_wave_segment(&w, 1, CTL_WAVE_OFF, 0, 0, 0, 1), CTL_WAVE_OK);
    assert_int_equal(isr_ctl_wave_step(&w, &r), 1);
    assert_int_equal(r, Q22(-3.0));
}

static void test_refusals_change_nothing(void **state)
{
    (void)state;
    ctl_wave_t w;
    ctl_wave_init(&w);
    assert_int_equal(ctl_wave_segment(&w, 0, CTL_WAVE_STEP, Q22(1.0), 0, 5, 0), CTL_WAVE_OK);
    ctl_wave_t before;
    memcpy(&before, &w, sizeof w);
    /* Out of order (seg 2 after seg 0), unknown shape, zero or huge length,
     * segment number beyond the table. */
    assert_int_equal(ctl_wave_segment(&w, 2, CTL_WAVE_STEP, 0, 0, 5, 0), CTL_WAVE_E_ORDER);
    assert_int_equal(ctl_wave_segment(&w, 1, 9, 0, 0, 5, 0), CTL_WAVE_E_SHAPE);
    assert_int_equal(ctl_wave_segment(&w, 1, CTL_WAVE_SINE, 0, 0, 0, 0), CTL_WAVE_E_LEN);
    assert_int_equal(ctl_wave_segment(&w, 1, CTL_WAVE_SINE, 0, 0, 0x80000001U, 0), CTL_WAVE_E_LEN);
    assert_int_equal(ctl_wave_segment(&w, CTL_WAVE_SEGS, CTL_WAVE_STEP, 0, 0, 5, 0), CTL_WAVE_E_ORDER);
    assert_memory_equal(&before, &w, sizeof w);
    /* A full table: 16 segments, then the 17th is refused. */
    for (uint8_t s = 1; s < CTL_WAVE_SEGS; ++s) {
        assert_int_equal(ctl_wave_segment(&w, s, CTL_WAVE_STEP, 0, 0, 1, 0), CTL_WAVE_OK);
    }
    assert_int_equal(ctl_wave_segment(&w, CTL_WAVE_SEGS, CTL_WAVE_STEP, 0, 0, 1, 0), CTL_WAVE_E_ORDER);
    /* Extremes saturate instead of wrapping: offset + amplitude beyond Q22's
     * int32 range on purpose. */
    ctl_wave_init(&w);
    assert_int_equal(ctl_wave_segment(&w, 0, CTL_WAVE_STEP, INT32_MAX, INT32_MAX, 1, 1), CTL_WAVE_OK);
    assert_int_equal(ctl_wave_segment(&w, 1, CTL_WAVE_OFF, 0, 0, 0, 1), CTL_WAVE_OK);
    int32_t r = 0;
    assert_int_equal(isr_ctl_wave_step(&w, &r), 1);
    assert_int_equal(r, INT32_MAX);
}

/* A direct model of the generator as ctl_wave.h defines it, written as
 * plainly as possible: the phase recomputed as k * floor(2^32 / len) each
 * tick, the shape switched on each tick, the table interpolated with its
 * own end case, every sum saturated in 64 bits. ctl_wave.c keeps the phase
 * as a running sum, a copy of the segment's precomputed constants and an
 * unsigned high-word product instead (docs/firmware.md, ISR cost): the two
 * must agree on every tick. The table is rebuilt from its definition,
 * round(2^30 sin(pi/2 i / 256)). */
typedef struct {
    uint8_t shape;
    int32_t amp, off;
    uint32_t len;
} mseg_t;

typedef struct {
    mseg_t seg[CTL_WAVE_SEGS];
    uint8_t nseg, repeat;
} mprog_t;

typedef struct {
    mprog_t prog;       /* the program the model plays (nseg 0: none) */
    uint8_t fresh;      /* published since the model's last tick */
    uint8_t seg, reps, running;
    uint32_t k;
    int32_t last;
} model_t;

static int32_t s_tab[257];

static int32_t s_m_sat(int64_t x)
{
    return x > INT32_MAX ? INT32_MAX : x < INT32_MIN ? INT32_MIN : (int32_t)x;
}

static int32_t s_m_sin(uint32_t ph)
{
    const uint32_t quad = ph >> 30;
    uint32_t x = ph & 0x3FFFFFFFU;
    if (quad == 1U || quad == 3U) {
        x = 0x40000000U - x;
    }
    const uint32_t i = x >> 22;
    const int64_t frac = (int64_t)(x & 0x3FFFFFU);
    const int64_t v = (i == 256U) ? s_tab[256]
                                  : s_tab[i] + ((int64_t)(s_tab[i + 1U] - s_tab[i]) * frac) / 4194304;
    return (int32_t)(quad >= 2U ? -v : v);
}

static int32_t s_m_scale(int32_t amp, uint32_t f)
{
    const int64_t p = (int64_t)amp * (int64_t)f;
    /* floor(p / 2^32), p possibly negative */
    return (int32_t)((p - (p < 0 ? 4294967295LL : 0)) / 4294967296LL);
}

static int32_t s_m_value(const mseg_t *g, uint32_t k)
{
    const uint32_t inc = g->len == 1U ? 0xFFFFFFFFU : (uint32_t)(4294967296ULL / g->len);
    const uint32_t ph = (uint32_t)((uint64_t)k * inc);
    int64_t v;
    switch (g->shape) {
    case CTL_WAVE_STEP: v = g->amp; break;
    case CTL_WAVE_RAMP: v = s_m_scale(g->amp, ph); break;
    case CTL_WAVE_SINE: {
        const int64_t p = (int64_t)g->amp * s_m_sin(ph);
        v = (int32_t)((p - (p < 0 ? (1LL << 30) - 1 : 0)) / (1LL << 30));
        break;
    }
    default: {
        const uint32_t q = ph >> 30, f = ph << 2;
        v = q == 0U ? s_m_scale(g->amp, f)
            : q == 1U ? g->amp
            : q == 2U ? (int64_t)g->amp - s_m_scale(g->amp, f)
            : 0;
        break;
    }
    }
    return s_m_sat((int64_t)g->off + v);
}

static uint8_t s_m_step(model_t *m, int32_t *ref)
{
    if (m->fresh != 0U) {
        m->fresh = 0U;
        m->seg = 0U;
        m->reps = 0U;
        m->k = 0U;
        m->running = m->prog.nseg != 0U ? 1U : 0U;
    }
    if (m->prog.nseg == 0U) {
        return 0U;
    }
    if (m->running != 0U) {
        const mseg_t *g = &m->prog.seg[m->seg];
        m->last = s_m_value(g, m->k);
        if (++m->k >= g->len) {
            m->k = 0U;
            if (++m->seg >= m->prog.nseg) {
                m->seg = 0U;
                if (m->prog.repeat != 0U && ++m->reps >= m->prog.repeat) {
                    m->running = 0U;
                }
            }
        }
    }
    *ref = m->last;
    return 1U;
}

static uint64_t s_rng = 0x9E3779B97F4A7C15ULL;

static uint32_t s_rand(void)
{
    return tu_xorshift32(&s_rng);
}

/* Amplitudes and offsets: small, any, and the int32 extremes (off + amp
 * saturates; the sine's INT32_MIN * -2^30 / 2^30 = 2^31 converts to int32
 * as the generator's does), and either side of the inline tick's bound
 * |amp| < 2^29 (CTL_WAVE_AMP_INLINE_Q22: a sine inside it plays inline,
 * one at or beyond it through isr_ctl_wave_run). */
static int32_t s_rand_q22(void)
{
    switch (s_rand() % 7U) {
    case 0: return INT32_MAX;
    case 1: return INT32_MIN;
    case 2: return (int32_t)s_rand();
    case 3: return (int32_t)(s_rand() % 2000001U) - 1000000;
    case 4: {
        static const int32_t edge[6] = {CTL_WAVE_AMP_INLINE_Q22 - 1, CTL_WAVE_AMP_INLINE_Q22,
                                        -CTL_WAVE_AMP_INLINE_Q22 + 1, -CTL_WAVE_AMP_INLINE_Q22,
                                        CTL_WAVE_AMP_INLINE_Q22 + 1, -CTL_WAVE_AMP_INLINE_Q22 - 1};
        return edge[s_rand() % 6U];
    }
    default: return (int32_t)(s_rand() >> 1) - (int32_t)(s_rand() >> 1);
    }
}

static uint32_t s_rand_len(void)
{
    switch (s_rand() % 8U) {
    case 0: return 1U;
    case 1: return 0x80000000U;                 /* the longest segment */
    case 2: return 1U + s_rand() % 0x80000000U; /* any length */
    case 3: return 1U + s_rand() % 5000U;
    default: return 1U + s_rand() % 40U;
    }
}

static void test_bit_identical_to_model(void **state)
{
    (void)state;
    for (int i = 0; i <= 256; ++i) {
        s_tab[i] = (int32_t)lround(1073741824.0 * sin(3.14159265358979323846 / 2.0 * i / 256.0));
    }
    static ctl_wave_t w;
    static model_t m;
    ctl_wave_init(&w);
    memset(&m, 0, sizeof m);
    mprog_t edit;
    memset(&edit, 0, sizeof edit);
    long ticks = 0, played = 0;
    for (int ev = 0; ev < 10000; ++ev) {
        const uint32_t what = s_rand() % 16U;
        if (what < 9U) {
            /* a whole program, published (its OFF end is a segment number
             * too, so at most CTL_WAVE_SEGS - 1 segments) */
            const uint8_t n = (uint8_t)(1U + s_rand() % (CTL_WAVE_SEGS - 1U));
            const uint8_t rep = (uint8_t)((s_rand() % 4U) == 0U ? 0U : s_rand() % 4U);
            for (uint8_t g = 0; g < n; ++g) {
                mseg_t *e = &edit.seg[g];
                e->shape = (uint8_t)(CTL_WAVE_STEP + s_rand() % 4U);
                e->amp = s_rand_q22();
                e->off = s_rand_q22();
                e->len = s_rand_len();
                assert_int_equal(ctl_wave_segment(&w, g, e->shape, e->amp, e->off, e->len, 0),
                                 CTL_WAVE_OK);
            }
            edit.nseg = n;
            edit.repeat = rep;
            assert_int_equal(ctl_wave_segment(&w, n, CTL_WAVE_OFF, 0, 0, 0, rep), CTL_WAVE_OK);
            m.prog = edit;
            m.fresh = 1U;
        } else if (what < 10U) {
            ctl_wave_stop(&w);
            m.prog.nseg = 0U;
            m.fresh = 1U;
        } else if (what < 11U) {
            /* half a program, not published: nothing changes */
            (void)ctl_wave_segment(&w, 0, CTL_WAVE_SINE, s_rand_q22(), 0, s_rand_len(), 0);
        } else {
            /* no event */
        }
        const uint32_t run = (s_rand() % 4U == 0U) ? s_rand() % 3000U : s_rand() % 60U;
        for (uint32_t t = 0; t < run; ++t) {
            int32_t a = 0x5A5A5A5A, b = 0x5A5A5A5A;
            const uint8_t ra = isr_ctl_wave_step(&w, &a);
            const uint8_t rb = s_m_step(&m, &b);
            if (ra != rb || a != b) {
                fail_msg("event %d tick %u: generator %u %d, model %u %d", ev, t, ra, (int)a, rb,
                         (int)b);
            }
            ticks++;
            played += ra;
        }
    }
    print_message("%ld ticks, %ld with a program playing or holding: bit-identical\n", ticks,
                  played);
}

/* The inline tick's sine (ctl_wave_sine_q24, from {4 amp, -4 amp}) against
 * ctl_wave_sine, the run's, bit for bit over the amplitudes it is used for,
 * |amp| < 2^29 (ctl_wave_segment hands it no others): the bound's ends and
 * their neighbours, 0 and +-1, and random amplitudes; at every phase within
 * 4 of each quadrant and each table entry's boundary of the first quadrant
 * mirrored into the other three, and at random phases. */
static void s_check_sine_q24(int32_t amp, uint32_t ph)
{
    const int32_t a24[2] = {amp * 4, -(amp * 4)};
    const int32_t want = ctl_wave_sine(amp, ph);
    const int32_t got = ctl_wave_sine_q24(a24, ph);
    if (want != got) {
        fail_msg("amp %d ph 0x%08x: ctl_wave_sine %d, ctl_wave_sine_q24 %d", (int)amp,
                 (unsigned)ph, (int)want, (int)got);
    }
}

static void test_sine_q24_equals_sine(void **state)
{
    (void)state;
    const int32_t lim = CTL_WAVE_AMP_INLINE_Q22;
    const int32_t amps[] = {lim - 1, -(lim - 1), lim - 2, -(lim - 2), 0, 1, -1, 0x00400000,
                            -0x00400000, 12345678, -12345678};
    for (size_t i = 0; i < sizeof amps / sizeof amps[0]; ++i) {
        for (uint32_t q = 0; q < 4U; ++q) {
            for (uint32_t e = 0; e <= 256U; ++e) {
                for (int32_t dx = -4; dx <= 4; ++dx) {
                    const uint32_t ph = (q << 30) + (e << 22) + (uint32_t)dx;
                    s_check_sine_q24(amps[i], ph);
                    s_check_sine_q24(amps[i], (q << 30) + 0x40000000U - (e << 22) + (uint32_t)dx);
                }
            }
        }
        for (int k = 0; k < 20000; ++k) {
            s_check_sine_q24(amps[i], s_rand());
        }
    }
    for (long k = 0; k < 2000000L; ++k) {
        const int32_t amp = (int32_t)(s_rand() % (2U * (uint32_t)lim - 1U)) - (lim - 1);
        s_check_sine_q24(amp, s_rand());
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shapes),
        cmocka_unit_test(test_sequence_and_repeat),
        cmocka_unit_test(test_forever_and_restart),
        cmocka_unit_test(test_refusals_change_nothing),
        cmocka_unit_test(test_bit_identical_to_model),
        cmocka_unit_test(test_sine_q24_equals_sine),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
