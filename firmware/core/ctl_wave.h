/* The board's waveform generator: the reference comes from a program of up
 * to CTL_WAVE_SEGS segments played in the control tick, so a sine or a
 * staircase commanded over CAN has no bus or main-loop jitter in it.
 *
 * A segment lasts len control ticks; with u = k floor(2^32 / len) / 2^32
 * (k the tick inside the segment; 0 <= u < 1, k / len less at most
 * len 2^-32) its value is, in the mode's unit (N, deg or W, Q22):
 *   STEP       off + amp                          (a hold)
 *   RAMP       off + amp * u                      (a linear move)
 *   SINE       off + amp * sin(2 pi u)            (one cycle)
 *   TRAPEZOID  off -> off + amp in the first quarter, hold, back to off in
 *              the third quarter, hold off in the last quarter.
 * The program plays segments 0..n-1 in order, `repeat` times (0 = until
 * stopped); when it ends the reference stays at the last value played.
 *
 * The main loop builds a program in the slot the tick is not playing and
 * publishes it with one atomic store (the same hand-over as ctl_cfgbuf.h);
 * the tick starts it from segment 0 at its next run. Pure C11, no heap.
 */
#ifndef CTL_WAVE_H
#define CTL_WAVE_H

#include <stdatomic.h>
#include <stdint.h>

#include "ctl_sync.h"
#include "q.h"

#define CTL_WAVE_SEGS 16U

typedef enum {
    CTL_WAVE_OFF = 0,
    CTL_WAVE_STEP = 1,
    CTL_WAVE_RAMP = 2,
    CTL_WAVE_SINE = 3,
    CTL_WAVE_TRAPEZOID = 4
} ctl_wave_shape_t;

/* A segment as the tick plays it, its constants worked out when it is
 * received (ctl_wave_segment, main loop), so the tick's common case has no
 * switch on the shape. Over its len ticks the phase runs 0, inc, 2 inc,
 * ... ph_last and the value is
 *   SINE       off_q22 + amp_q22 sin(2 pi ph / 2^32)
 *   RAMP       off_q22 + amp_q22 ph / 2^32
 *   TRAPEZOID  off_q22 + the piecewise form above, of ph
 * A STEP is stored as a SINE of amplitude 0 around the saturated sum of
 * its offset and amplitude: the same value, off + amp, on the same path.
 * The inline tick (isr_ctl_wave_step) plays a SINE with |amp_q22| < 2^29
 * (every amplitude the bus carries but -128 units) from amp_q24 and stops
 * at ph_stop_q32 = ph_last_q32, its last tick; for every other segment
 * ph_stop_q32 is the phase itself (0 at the start, isr_ctl_wave_run moves
 * it along), so the inline test fails on each of its ticks. The fields the
 * inline tick reads come first, after ctl_wave_t.ph_q32. */
typedef struct {
    uint32_t ph_stop_q32; /* see above */
    int32_t off_q22;
    uint32_t inc_q32;     /* floor(2^32 / len): phase step per tick */
    int32_t amp_q24[2];   /* 4 amp_q22 and -4 amp_q22 (the half wave's sign),
                           * for an inline SINE; else 0, unused */
    int32_t amp_q22;
    uint32_t ph_last_q32; /* (len - 1) inc_q32: the last tick's phase */
    uint8_t shape;        /* SINE (also a STEP's), RAMP or TRAPEZOID */
} ctl_wave_seg_t;

/* A SINE's amplitude bound for the inline tick: |amp_q22| < 2^29 keeps 4
 * amp_q22 and its negation in int32 (ctl_wave_sine_q24). */
#define CTL_WAVE_AMP_INLINE_Q22 0x20000000

typedef struct {
    ctl_wave_seg_t seg[CTL_WAVE_SEGS];
    uint8_t nseg;         /* 0 = generator stopped */
    uint8_t repeat;       /* 0 = forever */
} ctl_wave_prog_t;

typedef struct {
    /* main loop side */
    ctl_wave_prog_t prog[2];
    ctl_wave_prog_t edit;   /* program being received, segment by segment */
    atomic_uint published;  /* bit 0: slot index; bits 1..30 count publishes */
    /* tick side */
    uint32_t seen;          /* last publish the tick started, | CTL_PUB_LIVE
                             * while it plays or holds a program */
    uint32_t ph_q32;        /* this tick's phase in cur: k * inc_q32, k the
                             * tick inside the segment */
    ctl_wave_seg_t cur;     /* the segment playing, copied from the program
                             * when it starts; once the program has played,
                             * a SINE of amplitude 0 and phase step 0 around
                             * the last value (it holds) */
    uint8_t seg;            /* segment playing */
    uint8_t reps;           /* repetitions completed */
} ctl_wave_t;

/* The published-index hand-over shared by the generator and the sweep
 * (bit 0: the slot the tick plays; bits 1..30: a publish count, so the
 * tick sees a republished slot as new; bit 31 is never published, so the
 * tick can mark its copy with it: CTL_PUB_LIVE). Main loop only: it is the
 * one writer, so its own load is relaxed; the release store pairs with the
 * tick's acquire load, so a slot is whole before its index is seen. */
#define CTL_PUB_LIVE 0x80000000U
#define CTL_PUB_COUNT_MASK 0x7FFFFFFEU

static inline unsigned ctl_pub_idle_slot(const atomic_uint *published)
{
    return (atomic_load_explicit(published, memory_order_relaxed) & 1U) ^ 1U;
}

static inline void ctl_pub_commit(atomic_uint *published, unsigned slot)
{
    const unsigned pub = atomic_load_explicit(published, memory_order_relaxed);
    ctl_sync_store_release(published, ((pub + 2U) & CTL_PUB_COUNT_MASK) | slot);
}

typedef enum {
    CTL_WAVE_OK = 0,
    CTL_WAVE_E_ORDER = 1,   /* segment out of sequence (seg 0 starts one) */
    CTL_WAVE_E_LEN = 2,     /* duration below one tick or above 2^31 ticks */
    CTL_WAVE_E_SHAPE = 3,   /* unknown shape */
    CTL_WAVE_E_EMPTY = 4    /* end of a program with no segment */
} ctl_wave_err_t;

void ctl_wave_init(ctl_wave_t *w);

/* Main loop: segment number seg of the program being received. seg 0
 * discards any half-received program and starts a new one; shape OFF ends
 * it: at seg 0 it stops the generator, after segments it publishes them
 * with the repeat count. dur_ticks is the segment's duration in control
 * ticks. On error nothing changes (the half-received program stays). */
ctl_wave_err_t ctl_wave_segment(ctl_wave_t *w, uint8_t seg, uint8_t shape, int32_t amp_q22,
                                int32_t off_q22, uint32_t dur_ticks, uint8_t repeat);

/* Main loop: stop the generator; the reference is the setpoint again. */
void ctl_wave_stop(ctl_wave_t *w);

/* Main loop: a one-segment program played until stopped (segment 0, then
 * the OFF end with repeat 0 = forever), the whole of what host_sim's
 * board_wave and the QEMU harness load. */
ctl_wave_err_t ctl_wave_load_one(ctl_wave_t *w, uint8_t shape, int32_t amp_q22, int32_t off_q22,
                                 uint32_t dur_ticks);

/* sin(pi/2 * i / 256) in Q30, i = 0..256 (quarter wave), and entry 257
 * repeating entry 256 so that the quadrant's end (i = 256, fraction 0)
 * interpolates towards a difference of 0 instead of needing its own
 * branch; 1 KB of flash (ctl_wave.c). */
extern const int32_t ctl_wave_sin_q30[258];

/* |sin(2 pi ph / 2^32)| in Q30, 0..2^30: the table value interpolated
 * linearly (error below (pi/512)^2 / 8 = 4.7e-6 of full scale, under the
 * 2^-8 resolution of the amplitude on the bus) at the phase mirrored into
 * the first quadrant. The entries rise (sin on [0, pi/2]), so the
 * difference d of two neighbours is 0..6 588 356 < 2^23; with the fraction
 * as Q32 (the 22 bits below the index shifted up 10) the interpolation term
 * floor(d frac / 2^22) is the high word of one unsigned 32 x 32 multiply,
 * d f / 2^32. The index is at most 256 (x <= 2^30 after the mirror), where
 * f = 0 and entry 257 gives d = 0. */
static inline int32_t ctl_wave_sin_abs_q30(uint32_t ph_q32)
{
    uint32_t x = ph_q32 & 0x3FFFFFFFU;                /* position in the quadrant, Q30 */
    if ((ph_q32 & 0x40000000U) != 0U) {
        x = 0x40000000U - x;                          /* mirror: sin(pi - a) */
    }
    const int32_t *t = &ctl_wave_sin_q30[x >> 22];    /* entry 0..256 */
    const uint32_t f_q32 = x << 10;                   /* fraction between entries */
    const int32_t a = t[0];
    const uint32_t d = (uint32_t)t[1] - (uint32_t)a;   /* both >= 0 */
    const uint32_t di = (uint32_t)(((uint64_t)d * f_q32) >> 32); /* < 2^23 */
    return a + (int32_t)di;
}

/* amp sin(2 pi ph / 2^32), Q22: ctl_wave_sin_abs_q30 signed by the half
 * wave, times amp, shifted down 30 (floor). */
static inline int32_t ctl_wave_sine(int32_t amp_q22, uint32_t ph_q32)
{
    int32_t v = ctl_wave_sin_abs_q30(ph_q32);
    if ((ph_q32 & 0x80000000U) != 0U) {
        v = -v;                                       /* sin(a + pi) = -sin(a) */
    }
    /* floor(amp v / 2^30): the low 32 bits of the product's shift, which a
     * logical shift of its two's-complement bits gives as well as an
     * arithmetic one (they differ only above bit 33 of the result). */
    const int64_t p = (int64_t)amp_q22 * v;
    return (int32_t)(uint32_t)((uint64_t)p >> 30);
}

/* ctl_wave_sine for |amp| < 2^29, from amp_q24 = {4 amp, -4 amp}: the same
 * table value v = ctl_wave_sin_abs_q30 (>= 0), times the amplitude signed by
 * the half wave (amp (-v) = (-amp) v), and the result the high word of the
 * product: floor(4 amp v / 2^32) = floor(amp v / 2^30), which is
 * ctl_wave_sine's value, since |amp v / 2^30| < 2^29 leaves nothing for its
 * low-word truncation to cut. One load picks the signed amplitude instead of
 * a compare and a negation, and the high word needs no shift.
 * tests/core/test_wave.c checks it against ctl_wave_sine. */
static inline int32_t ctl_wave_sine_q24(const int32_t amp_q24[2], uint32_t ph_q32)
{
    const int32_t v = ctl_wave_sin_abs_q30(ph_q32);
    const int64_t p = (int64_t)amp_q24[ph_q32 >> 31] * v;
    return (int32_t)(uint32_t)((uint64_t)p >> 32);
}

/* Tick, out of line: isr_ctl_wave_step's work once it has loaded the
 * published index pub and found it is not the common case (a new
 * publish, a shape other than SINE or a SINE of |amp| >= 2^29, a
 * segment's last tick). */
uint8_t isr_ctl_wave_run(ctl_wave_t *w, unsigned pub, int32_t *ref_q22);

/* Tick: the reference for this tick. Returns 1 and sets *ref_q22 while a
 * program plays or has played (holding its last value); 0 when none was
 * started or it was stopped (*ref_q22 untouched: the setpoint stands).
 * Inline: the idle case, nearly every tick in most modes, costs one load
 * and one compare (seen equals the published index exactly when the tick
 * has started that publish and it holds no program: CTL_PUB_LIVE marks one
 * that does, and a new publish differs in its count; the published index
 * never has bit 31, so pub ^ seen is CTL_PUB_LIVE exactly when the tick
 * plays the publish it started); and the common playing case, a SINE
 * segment (also a STEP's and the hold's) of |amp| < 2^29 not at its last
 * tick, is isr_ctl_wave_run's SINE branch in line: the value, one phase
 * add (docs/firmware.md, ISR cost: inline, this costs less than the call).
 * Acquire pairs with the main loop's release store: the program is whole
 * before its index is seen. */
static inline uint8_t isr_ctl_wave_step(ctl_wave_t *w, int32_t *ref_q22)
{
    const unsigned pub = ctl_sync_load_acquire(&w->published);
    const uint32_t d = pub ^ w->seen;
    uint8_t r = 0U;
    if (d != 0U) {
        const uint32_t ph = w->ph_q32;
        if ((d == CTL_PUB_LIVE) && (ph != w->cur.ph_stop_q32)) {
            *ref_q22 = q_add(w->cur.off_q22, ctl_wave_sine_q24(w->cur.amp_q24, ph));
            w->ph_q32 = ph + w->cur.inc_q32;
            r = 1U;
        } else {
            r = isr_ctl_wave_run(w, pub, ref_q22);
        }
    }
    return r;
}

#endif
