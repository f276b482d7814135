/* Waveform generator; see ctl_wave.h. */
#include "ctl_wave.h"

#include <string.h>

#include "q.h"

/* The quarter-wave table of ctl_wave_sine (ctl_wave.h): sin(pi/2 * i / 256)
 * in Q30, i = 0..256, generated with round(2^30 * sin(pi/2 * i / 256)),
 * and entry 257 repeating entry 256. */
const int32_t ctl_wave_sin_q30[258] = {
    0, 6588356, 13176464, 19764076, 26350943, 32936819,
    39521455, 46104602, 52686014, 59265442, 65842639, 72417357,
    78989349, 85558366, 92124163, 98686491, 105245103, 111799753,
    118350194, 124896179, 131437462, 137973796, 144504935, 151030634,
    157550647, 164064728, 170572633, 177074115, 183568930, 190056834,
    196537583, 203010932, 209476638, 215934457, 222384147, 228825464,
    235258165, 241682010, 248096755, 254502159, 260897982, 267283981,
    273659918, 280025552, 286380643, 292724951, 299058239, 305380268,
    311690799, 317989595, 324276419, 330551034, 336813204, 343062693,
    349299266, 355522689, 361732726, 367929144, 374111709, 380280190,
    386434353, 392573967, 398698801, 404808624, 410903207, 416982319,
    423045732, 429093217, 435124548, 441139496, 447137835, 453119340,
    459083786, 465030947, 470960600, 476872522, 482766489, 488642281,
    494499676, 500338453, 506158392, 511959275, 517740883, 523502998,
    529245404, 534967884, 540670223, 546352205, 552013618, 557654248,
    563273883, 568872310, 574449320, 580004702, 585538248, 591049748,
    596538995, 602005783, 607449906, 612871159, 618269338, 623644239,
    628995660, 634323400, 639627258, 644907034, 650162530, 655393548,
    660599890, 665781362, 670937767, 676068911, 681174602, 686254647,
    691308855, 696337036, 701339000, 706314559, 711263525, 716185713,
    721080937, 725949013, 730789757, 735602987, 740388522, 745146182,
    749875788, 754577161, 759250125, 763894504, 768510122, 773096806,
    777654384, 782182683, 786681534, 791150767, 795590213, 799999706,
    804379079, 808728167, 813046808, 817334838, 821592095, 825818421,
    830013654, 834177638, 838310216, 842411232, 846480531, 850517961,
    854523370, 858496606, 862437520, 866345964, 870221790, 874064853,
    877875009, 881652112, 885396022, 889106597, 892783698, 896427186,
    900036924, 903612776, 907154608, 910662286, 914135678, 917574653,
    920979082, 924348837, 927683790, 930983817, 934248793, 937478595,
    940673101, 943832191, 946955747, 950043650, 953095785, 956112036,
    959092290, 962036435, 964944360, 967815955, 970651112, 973449725,
    976211688, 978936898, 981625251, 984276646, 986890984, 989468165,
    992008094, 994510675, 996975812, 999403415, 1001793390, 1004145648,
    1006460100, 1008736660, 1010975242, 1013175761, 1015338134, 1017462281,
    1019548121, 1021595575, 1023604567, 1025575020, 1027506862, 1029400018,
    1031254418, 1033069992, 1034846671, 1036584389, 1038283080, 1039942680,
    1041563127, 1043144360, 1044686319, 1046188946, 1047652185, 1049075980,
    1050460278, 1051805027, 1053110176, 1054375676, 1055601479, 1056787540,
    1057933813, 1059040255, 1060106826, 1061133483, 1062120190, 1063066909,
    1063973603, 1064840240, 1065666786, 1066453210, 1067199483, 1067905576,
    1068571464, 1069197120, 1069782521, 1070327646, 1070832474, 1071296985,
    1071721163, 1072104991, 1072448455, 1072751542, 1073014240, 1073236540,
    1073418433, 1073559913, 1073660973, 1073721611, 1073741824,
    1073741824,
};

void ctl_wave_init(ctl_wave_t *w)
{
    memset(w, 0, sizeof *w);
    atomic_init(&w->published, 0U);
}

/* The inline tick's constants of segment s (ctl_wave.h): a SINE of
 * |amp| < 2^29 plays inline up to its last tick; any other segment's stop
 * is its phase, 0 at the start. */
static void s_inline_consts(ctl_wave_seg_t *s)
{
    const int32_t lim = CTL_WAVE_AMP_INLINE_Q22;
    if ((s->shape == (uint8_t)CTL_WAVE_SINE) && (s->amp_q22 > -lim) && (s->amp_q22 < lim)) {
        s->amp_q24[0] = s->amp_q22 * 4;
        s->amp_q24[1] = -(s->amp_q22 * 4);
        s->ph_stop_q32 = s->ph_last_q32;
    } else {
        s->amp_q24[0] = 0;
        s->amp_q24[1] = 0;
        s->ph_stop_q32 = 0U;
    }
}

ctl_wave_err_t ctl_wave_segment(ctl_wave_t *w, uint8_t seg, uint8_t shape, int32_t amp_q22,
                                int32_t off_q22, uint32_t dur_ticks, uint8_t repeat)
{
    if (shape > (uint8_t)CTL_WAVE_TRAPEZOID) {
        return CTL_WAVE_E_SHAPE;
    }
    if (seg >= CTL_WAVE_SEGS || (seg != 0U && seg != w->edit.nseg)) {
        return CTL_WAVE_E_ORDER;
    }
    if (shape == (uint8_t)CTL_WAVE_OFF) {
        if (seg == 0U) {
            ctl_wave_stop(w);
            return CTL_WAVE_OK;
        }
        /* End of the program: publish it into the slot the tick is not
         * playing (the tick reads only the published one). */
        const unsigned next = ctl_pub_idle_slot(&w->published);
        w->edit.repeat = repeat;
        w->prog[next] = w->edit;
        ctl_pub_commit(&w->published, next);
        return CTL_WAVE_OK;
    }
    if (dur_ticks == 0U || dur_ticks > 0x80000000U) {
        return CTL_WAVE_E_LEN;
    }
    if (seg == 0U) {
        w->edit.nseg = 0U;
    }
    ctl_wave_seg_t *s = &w->edit.seg[seg];
    s->shape = shape;
    s->amp_q22 = amp_q22;
    s->off_q22 = off_q22;
    if (shape == (uint8_t)CTL_WAVE_STEP) {
        /* off + amp, as a sine of amplitude 0 (ctl_wave.h) */
        s->shape = (uint8_t)CTL_WAVE_SINE;
        s->amp_q22 = 0;
        s->off_q22 = q_add(off_q22, amp_q22);
    }
    /* floor(2^32 / len): the phase stays below 2^32 inside the segment,
     * (len - 1) inc < 2^32 included. */
    s->inc_q32 = (dur_ticks == 1U) ? 0xFFFFFFFFU : (uint32_t)(0x100000000ULL / dur_ticks);
    s->ph_last_q32 = (dur_ticks - 1U) * s->inc_q32;
    s_inline_consts(s);
    w->edit.nseg = (uint8_t)(seg + 1U);
    return CTL_WAVE_OK;
}

ctl_wave_err_t ctl_wave_load_one(ctl_wave_t *w, uint8_t shape, int32_t amp_q22, int32_t off_q22,
                                 uint32_t dur_ticks)
{
    ctl_wave_err_t e = ctl_wave_segment(w, 0U, shape, amp_q22, off_q22, dur_ticks, 0U);
    if (e == CTL_WAVE_OK) {
        e = ctl_wave_segment(w, 1U, (uint8_t)CTL_WAVE_OFF, 0, 0, 0U, 0U);
    }
    return e;
}

void ctl_wave_stop(ctl_wave_t *w)
{
    const unsigned next = ctl_pub_idle_slot(&w->published);
    w->prog[next].nseg = 0U;
    ctl_pub_commit(&w->published, next);
}

/* amp * f with f in [0, 1) as Q32: one 32x32 -> 64 multiply. */
static int32_t s_scale(int32_t amp_q22, uint32_t f_q32)
{
    return (int32_t)(((int64_t)amp_q22 * (int64_t)f_q32) >> 32);
}

/* The segment's value less its offset at phase ph, for RAMP and
 * TRAPEZOID (ctl_wave_sine covers SINE and STEP). */
static int32_t s_value(const ctl_wave_seg_t *s, uint32_t ph)
{
    int32_t v;
    if (s->shape == (uint8_t)CTL_WAVE_RAMP) {
        v = s_scale(s->amp_q22, ph);
    } else {
        const uint32_t q = ph >> 30;       /* quarter */
        const uint32_t f = (ph << 2);      /* position in the quarter, Q32 */
        v = (q == 0U) ? s_scale(s->amp_q22, f)
            : (q == 1U) ? s->amp_q22
            : (q == 2U) ? s->amp_q22 - s_scale(s->amp_q22, f)
            : 0;
    }
    return v;
}

/* Segment i of p starts: its constants into the tick's copy, phase 0. */
static void s_enter(ctl_wave_t *w, const ctl_wave_prog_t *p, uint32_t i)
{
    w->cur = p->seg[i];
    w->seg = (uint8_t)i;
    w->ph_q32 = 0U;
}

/* A new publish pub (a program or a stop): start it from its first
 * segment. Returns 1 if it holds a program. */
static uint8_t s_start(ctl_wave_t *w, unsigned pub)
{
    const ctl_wave_prog_t *p = &w->prog[pub & 1U];
    uint8_t r = 0U;
    w->seen = pub;
    w->reps = 0U;
    if (p->nseg != 0U) {
        w->seen = pub | CTL_PUB_LIVE;
        s_enter(w, p, 0U);
        r = 1U;
    }
    return r;
}

/* The segment playing has had its last tick, whose value was last_q22:
 * the next segment, the next repetition, or the end, where the tick's copy
 * becomes a segment that holds last_q22 for good (amplitude 0, phase step
 * 0: the phase stays 0 and never reaches ph_last 1). */
static void s_segment_end(ctl_wave_t *w, int32_t last_q22)
{
    const ctl_wave_prog_t *p = &w->prog[w->seen & 1U];
    uint32_t next = (uint32_t)w->seg + 1U;
    uint8_t done = 0U;
    if (next >= p->nseg) {
        next = 0U;
        if (p->repeat != 0U) {
            w->reps++;
            done = (w->reps >= p->repeat) ? 1U : 0U;
        }
    }
    if (done != 0U) {
        w->seg = 0U;
        w->cur.shape = (uint8_t)CTL_WAVE_SINE;
        w->cur.amp_q22 = 0;
        w->cur.off_q22 = last_q22;
        w->cur.inc_q32 = 0U;
        w->cur.ph_last_q32 = 1U;
        s_inline_consts(&w->cur);
        w->ph_q32 = 0U;
    } else {
        s_enter(w, p, next);
    }
}

/* The value of a segment at its tick k is off + amp g(k * inc / 2^32)
 * (ctl_wave.h). The phase k * inc is kept as a sum, one add a tick: k *
 * inc < len * floor(2^32 / len) <= 2^32 for k < len, so the product never
 * wraps and the sum equals it; the phases are distinct (inc >= 2), so the
 * segment's last tick is the one at ph_last. The constants are read from
 * the tick's copy (s_enter), the program only when a segment ends; off + g
 * saturates as one QADD on the board (q_add: the same value as q_sat32 of
 * the 64-bit sum). isr_ctl_wave_step does the common case itself, the
 * SINE branch's value (ctl_wave_sine_q24, equal to ctl_wave_sine for the
 * amplitudes it plays) and phase add. */
uint8_t isr_ctl_wave_run(ctl_wave_t *w, unsigned pub, int32_t *ref_q22)
{
    uint8_t r = 1U;
    if ((pub | CTL_PUB_LIVE) != w->seen) {
        r = s_start(w, pub);
    }
    if (r != 0U) {
        const uint32_t ph = w->ph_q32;
        const int32_t g = (w->cur.shape == (uint8_t)CTL_WAVE_SINE) ? ctl_wave_sine(w->cur.amp_q22, ph)
                                                                    : s_value(&w->cur, ph);
        const int32_t v = q_add(w->cur.off_q22, g);
        *ref_q22 = v;
        if (ph == w->cur.ph_last_q32) {
            s_segment_end(w, v);
        } else {
            /* A segment the inline tick does not play has its stop at its
             * phase, and it moves along; an inline SINE's stop is its
             * ph_last, not this ph. */
            if (w->cur.ph_stop_q32 == ph) {
                w->cur.ph_stop_q32 = ph + w->cur.inc_q32;
            }
            w->ph_q32 = ph + w->cur.inc_q32;
        }
    }
    return r;
}
