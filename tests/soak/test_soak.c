/* Soak: the thesis's continuous-operation test (6.4.1, figs. 6.22 / 6.23):
 * the fig. 6.22 sequence repeated for a simulated hour on the thermal
 * plant (tests/soak/soak6.22.scn, load-cell noise on), streamed
 * through a sink that keeps per-repetition metrics only (an hour at 5 kHz
 * is 18 M ticks; cl_run.h's per-tick arrays would need ~2.6 GB).
 *
 * Asserts, over the whole run:
 *   - no fault, ever: the supervisor's latched mask stays 0, it stays
 *     RUNNING, and the control law's own 9 N trip (ctl_state_t.fault)
 *     never fires;
 *   - no drift of accuracy: each hold's steady error (mean and max over
 *     the last 25 % of the hold) and the ramp tracking error of every
 *     repetition stay within a noise + quantisation bound of the first
 *     full repetition, and their least-squares trend over the run is
 *     below the same bound;
 *   - bounded integrators: the force PID's largest |integral| in the last
 *     repetition is not above that of the first few, it has no trend, and
 *     it never sits at its clamp longer than one hold;
 *   - wire temperatures and peak wire forces per repetition bounded
 *     (absolute limits) and without trend.
 *
 * Usage: test_soak [SECONDS [SCENARIO]]  (or SMA_SOAK_S; default the
 * scenario's 3600 s; SCENARIO a name or a .scn path, default tests/soak/soak6.22.scn). SMA_SOAK_CSV=FILE writes the per-repetition metrics for
 * tools/soak.sh's plot. Prints one progress line per repetition.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "sim.h"

#define SOAK_PI 3.14159265358979323846
#define SOAK_MAX_HOLDS 16
#define SOAK_MIN_REPS 6 /* warm-up, baseline, >= 3 more for a trend */
#define SOAK_BASE 1     /* baseline repetition: rep 0 starts from the settle,
                           without its t = 0 step (fig6.22.scn) */
#define SOAK_FIRST_FEW 3 /* reps SOAK_BASE .. SOAK_BASE + 2 */
#define LSB_N (18.0 / 65536.0) /* one load-cell code, 0.27 mN (docs/plant.md) */
#define Q22 (1.0 / 4194304.0)
#define I_Q50 (1.0 / 1125899906842624.0) /* 2^-50: ctl_pid.h CTL_PID_I_Q */
/* Fmax + 0.3 N: the peak wire force bound of closed_loop/test_diff on
 * fig6.22 (anti-overload Ko = 80 W/N against the heating transient). */
#define F_PEAK_MARGIN_N 0.3
/* The damage temperature assumed for the wire (docs/plant.md). */
#define T_DAMAGE_C 150.0

typedef struct {
    double sum[SOAK_MAX_HOLDS], sum2[SOAK_MAX_HOLDS], emax[SOAK_MAX_HOLDS];
    long n[SOAK_MAX_HOLDS];
    double ramp_max;  /* max |e| off the holds (the ramps), N */
    double i_max;     /* max |force PID integral|, W */
    long clamp_max;   /* longest run of ticks with the integral at its clamp */
    long sat_max;     /* longest run of ticks with the PID output at a limit */
    double temp_max[2], f_max[2];
} soak_rep_t;

typedef struct {
    const sim_setup_t *su;
    double rate;
    long period;       /* ticks per repetition */
    int8_t *steady_of; /* per tick of the period: hold id of its steady window, or -1 */
    uint8_t *in_hold;  /* per tick of the period: 1 inside any hold */
    int nholds;
    double hold_ref[SOAK_MAX_HOLDS], hold_t0[SOAK_MAX_HOLDS];
    int nreps;
    soak_rep_t *rep;
    long tick;
    long clamp_run, sat_run;
    int ao_mode;
    double f_track;    /* |ref| below this is reachable: Fmax - Fmin, N */
    double hold_max_s; /* the longest hold of the sequence, s */
    /* the first tick anything was wrong, or -1 */
    long bad_tick;
    uint32_t bad_mask;
    uint8_t bad_state, bad_ctl;
    clock_t c0;
} soak_t;

static soak_t s_soak;
static sim_setup_t s_su;
static double s_req_s = -1.0; /* requested duration, s (argv / SMA_SOAK_S) */
static const char *s_scenario = "tests/soak/soak6.22.scn"; /* argv[2]: name or path */

static void s_rep_init(soak_rep_t *r)
{
    memset(r, 0, sizeof *r);
    r->temp_max[0] = r->temp_max[1] = -INFINITY;
    r->f_max[0] = r->f_max[1] = -INFINITY;
}

/* Holds of one period, from the scenario's own reference: maximal runs of
 * a constant value at least 0.5 s long; steady window = their last 25 %
 * (host_sim/summary.c's convention). Returns 0 or -1. */
static int s_hold_table(soak_t *s)
{
    const scn_wave_t *w = &s->su->scn.ref;
    s->steady_of = malloc((size_t)s->period);
    s->in_hold = calloc((size_t)s->period, 1);
    double *v = malloc((size_t)s->period * sizeof *v);
    if (s->steady_of == NULL || s->in_hold == NULL || v == NULL) {
        free(v);
        return -1;
    }
    memset(s->steady_of, -1, (size_t)s->period);
    /* Evaluate one period well after t = 0, where repeat applies. */
    const double t_base = w->repeat;
    for (long j = 0; j < s->period; ++j) {
        v[j] = scn_eval(w, t_base + (double)j / s->rate);
    }
    s->nholds = 0;
    long j = 0;
    while (j < s->period) {
        long k = j;
        while (k + 1 < s->period && v[k + 1] == v[j]) {
            ++k;
        }
        const long len = k + 1 - j;
        if ((double)len / s->rate >= 0.5) {
            if (s->nholds >= SOAK_MAX_HOLDS) {
                free(v);
                return -1;
            }
            const int h = s->nholds++;
            s->hold_max_s = fmax(s->hold_max_s, (double)len / s->rate);
            s->hold_ref[h] = v[j];
            s->hold_t0[h] = (double)j / s->rate;
            for (long i = j; i <= k; ++i) {
                s->in_hold[i] = 1U;
                if (i >= k + 1 - len / 4) {
                    s->steady_of[i] = (int8_t)h;
                }
            }
        }
        j = k + 1;
    }
    free(v);
    return 0;
}

static double s_rep_max_steady(const soak_t *s, const soak_rep_t *r)
{
    double m = 0.0;
    for (int h = 0; h < s->nholds; ++h) {
        m = fmax(m, r->emax[h]);
    }
    return m;
}

static void s_progress(const soak_t *s, int k)
{
    const soak_rep_t *r = &s->rep[k];
    printf("soak: rep %d/%d  t=%.0f s  max steady err %.2f mN  ramp err %.1f mN  "
           "max|I| %.3f W  clamp/sat %.3f/%.3f s  peak T %.1f/%.1f C  peak F %.3f/%.3f N  "
           "(%.1f s wall)\n",
           k + 1, s->nreps, (double)(k + 1) * (double)s->period / s->rate,
           1e3 * s_rep_max_steady(s, r), 1e3 * r->ramp_max, r->i_max,
           (double)r->clamp_max / s->rate, (double)r->sat_max / s->rate, r->temp_max[0], r->temp_max[1],
           r->f_max[0], r->f_max[1], (double)(clock() - s->c0) / CLOCKS_PER_SEC);
    fflush(stdout);
}

static void s_sink(void *ctx, const sim_tick_t *tk)
{
    soak_t *s = ctx;
    const long k = s->tick++;
    const int rep = (int)(k / s->period);
    const long j = k % s->period;
    if (rep >= s->nreps) {
        return;
    }
    if (j == 0 && rep > 0) {
        s_progress(s, rep - 1);
    }
    soak_rep_t *r = &s->rep[rep];
    const tlm_snapshot_t *m = tk->tlm;
    const ctl_core_t *b = tk->core;

    if (s->bad_tick < 0 && (m->faults != 0U || b->sup.latched != 0U ||
                            b->sup.state != (uint8_t)SUP_RUNNING || b->ctl.fault != 0U)) {
        s->bad_tick = k;
        s->bad_mask = b->sup.latched;
        s->bad_state = b->sup.state;
        s->bad_ctl = b->ctl.fault;
    }

    /* Error as the thesis plots it: command minus the filtered measurement. */
    const double e = tk->ref - (double)(m->fm_q22[0] - m->fm_q22[1]) * Q22;
    const int h = s->steady_of[j];
    if (h >= 0) {
        r->sum[h] += e;
        r->sum2[h] += e * e;
        r->emax[h] = fmax(r->emax[h], fabs(e));
        r->n[h]++;
    } else if (s->in_hold[j] == 0U && fabs(tk->ref) <= s->f_track) {
        /* Ramps, where the command is reachable: anti-overload clips the
         * 3 N/s ramps beyond Fmax (fig. 6.22, 6.4) by design. */
        r->ramp_max = fmax(r->ramp_max, fabs(e));
    }

    /* The force PID's integral and the clamp it is clipped into after each
     * tick: the dynamic-saturation limits of ctl_step.c's differential law,
     * hi = max(Pmax_l - P_as, 0), lo = min(-(Pmax_r - P_as), 0), widened by
     * P_ao in anti-overload mode 2 (ctl_pid.c: "the integral alone never
     * exceeds what can be output"). */
    const int64_t i_acc = b->ctl.force_pid.i_acc;
    r->i_max = fmax(r->i_max, fabs((double)i_acc * I_Q50));
    int64_t hi = (int64_t)m->pmax_q22[0] - m->p_as_q22;
    int64_t lo = -((int64_t)m->pmax_q22[1] - m->p_as_q22);
    if (s->ao_mode == 2) {
        hi += m->p_ao_q22;
        lo -= m->p_ao_q22;
    }
    hi = hi > 0 ? hi : 0;
    lo = lo < 0 ? lo : 0;
    const int64_t scale = (int64_t)1 << CTL_PID_KI_Q;
    if (i_acc == hi * scale || i_acc == lo * scale) {
        s->clamp_run++;
        if (s->clamp_run > r->clamp_max) {
            r->clamp_max = s->clamp_run;
        }
    } else {
        s->clamp_run = 0;
    }
    if ((m->limits & CTL_LIM_PID_SAT) != 0U) {
        s->sat_run++;
        if (s->sat_run > r->sat_max) {
            r->sat_max = s->sat_run;
        }
    } else {
        s->sat_run = 0;
    }

    for (int w = 0; w < 2; ++w) {
        r->temp_max[w] = fmax(r->temp_max[w], tk->plant->temp_c[w]);
        r->f_max[w] = fmax(r->f_max[w], tk->plant->f_n[w]);
    }
}

/* Least-squares slope of y[k0..k1) against k, per repetition. */
static double s_slope(const double *y, int k0, int k1)
{
    double sk = 0.0, sy = 0.0, skk = 0.0, sky = 0.0;
    const double n = (double)(k1 - k0);
    for (int k = k0; k < k1; ++k) {
        const double yk = y[k];
        sk += k;
        sy += yk;
        skk += (double)k * k;
        sky += (double)k * yk;
    }
    return (n * sky - sk * sy) / (n * skk - sk * sk);
}

/* Per-repetition series of one metric, for the trend checks. */
typedef double (*s_metric_fn)(const soak_rep_t *r, int arg);

static double s_m_mean(const soak_rep_t *r, int h) { return r->sum[h] / (double)r->n[h]; }
static double s_m_max(const soak_rep_t *r, int h) { return r->emax[h]; }
static double s_m_ramp(const soak_rep_t *r, int h) { (void)h; return r->ramp_max; }
static double s_m_imax(const soak_rep_t *r, int h) { (void)h; return r->i_max; }
static double s_m_temp(const soak_rep_t *r, int w) { return r->temp_max[w]; }
static double s_m_fmax(const soak_rep_t *r, int w) { return r->f_max[w]; }

static int s_cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Robust scatter of a metric across repetitions SOAK_BASE..N-1: 1.4826 x
 * the median absolute deviation of its first differences / sqrt(2) (the
 * std for Gaussian scatter; differences remove a slow trend, the median
 * ignores a few outliers, so a drift or one bad repetition cannot widen
 * its own bound). */
static double s_scatter(const soak_t *s, s_metric_fn fn, int arg)
{
    const int n = s->nreps - 1 - SOAK_BASE;
    double *d = malloc((size_t)n * sizeof *d);
    assert_non_null(d);
    for (int k = 0; k < n; ++k) {
        d[k] = fn(&s->rep[SOAK_BASE + k + 1], arg) - fn(&s->rep[SOAK_BASE + k], arg);
    }
    qsort(d, (size_t)n, sizeof *d, s_cmp_double);
    const double med = d[n / 2];
    for (int k = 0; k < n; ++k) {
        d[k] = fabs(d[k] - med);
    }
    qsort(d, (size_t)n, sizeof *d, s_cmp_double);
    const double mad = d[n / 2];
    free(d);
    return 1.4826 * mad / sqrt(2.0);
}

/* Checks one metric over reps SOAK_BASE..N-1: every repetition within
 * 'bound' of the baseline repetition, and the least-squares trend over the
 * run (slope x span) within 'bound' too. Prints the worst values. */
static int s_check_series(const soak_t *s, const char *what, s_metric_fn fn, int arg,
                          double bound, int one_sided, double unit, const char *uname)
{
    double *y = malloc((size_t)s->nreps * sizeof *y);
    assert_non_null(y);
    for (int k = 0; k < s->nreps; ++k) {
        y[k] = fn(&s->rep[k], arg);
    }
    double dev = 0.0;
    int kdev = SOAK_BASE;
    for (int k = SOAK_BASE; k < s->nreps; ++k) {
        if (fabs(y[k] - y[SOAK_BASE]) > dev) {
            dev = fabs(y[k] - y[SOAK_BASE]);
            kdev = k;
        }
    }
    const double trend = s_slope(y, SOAK_BASE, s->nreps) * (double)(s->nreps - 1 - SOAK_BASE);
    int ok = dev <= bound && fabs(trend) <= bound;
    if (one_sided) {
        /* Not above the first few repetitions: the last one's value. */
        double first = -INFINITY;
        for (int k = SOAK_BASE; k < SOAK_BASE + SOAK_FIRST_FEW; ++k) {
            first = fmax(first, y[k]);
        }
        ok = ok && y[s->nreps - 1] <= first + bound;
    }
    printf("soak: %-30s baseline %9.4f %s, worst deviation %8.4f %s (rep %d), "
           "trend over run %+8.4f %s, bound %.4f %s%s\n",
           what, y[SOAK_BASE] / unit, uname, dev / unit, uname, kdev + 1, trend / unit, uname,
           bound / unit, uname, ok ? "" : "  <-- FAIL");
    free(y);
    return ok;
}

/* SMA_SOAK_CSV=FILE: one row per repetition, for tools/soak.sh's plot. */
static void s_write_csv(const soak_t *s)
{
    const char *path = getenv("SMA_SOAK_CSV");
    if (path == NULL || path[0] == '\0') {
        return;
    }
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        fail_msg("soak: cannot write %s: %s", path, strerror(errno));
    }
    fprintf(f, "rep,t_end_s");
    for (int h = 0; h < s->nholds; ++h) {
        fprintf(f, ",hold%d_mean_mn", h);
    }
    for (int h = 0; h < s->nholds; ++h) {
        fprintf(f, ",hold%d_max_mn", h);
    }
    fprintf(f, ",ramp_max_mn,i_max_w,clamp_s,sat_s,temp_max_l_c,temp_max_r_c,"
               "f_max_l_n,f_max_r_n\n");
    for (int k = 0; k < s->nreps; ++k) {
        const soak_rep_t *r = &s->rep[k];
        fprintf(f, "%d,%.1f", k + 1, (double)(k + 1) * (double)s->period / s->rate);
        for (int h = 0; h < s->nholds; ++h) {
            fprintf(f, ",%.5f", 1e3 * s_m_mean(r, h));
        }
        for (int h = 0; h < s->nholds; ++h) {
            fprintf(f, ",%.5f", 1e3 * r->emax[h]);
        }
        fprintf(f, ",%.4f,%.5f,%.4f,%.4f,%.3f,%.3f,%.5f,%.5f\n", 1e3 * r->ramp_max,
                r->i_max, (double)r->clamp_max / s->rate, (double)r->sat_max / s->rate,
                r->temp_max[0], r->temp_max[1], r->f_max[0], r->f_max[1]);
    }
    if (fclose(f) != 0) {
        fail_msg("soak: cannot write %s", path);
    }
    printf("soak: per-repetition metrics written to %s\n", path);
}

static void test_soak(void **state)
{
    (void)state;
    soak_t *s = &s_soak;
    char err[512];
    assert_int_equal(sim_setup_init(&s_su, s_scenario, err, sizeof err), 0);
    s_su.plant_kind = SIM_PLANT_THERMAL;
    memset(s, 0, sizeof *s);
    s->su = &s_su;
    s->rate = (double)s_su.ctl.v[CTL_P_RATE];
    s->ao_mode = (int)lround((double)s_su.ctl.v[CTL_P_AO_MODE]);
    s->f_track = (double)s_su.ctl.v[CTL_P_AO_FMAX] - (double)s_su.ctl.v[CTL_P_ANTISLACK_FMIN];
    const double period_s = s_su.scn.ref.repeat;
    assert_true(period_s > 0.0);
    s->period = lround(period_s * s->rate);
    const double want_s = s_req_s >= 0.0 ? s_req_s : s_su.duration;
    s->nreps = (int)floor(want_s / period_s + 1e-9);
    if (s->nreps < SOAK_MIN_REPS) {
        fail_msg("soak: %.0f s is fewer than %d repetitions of %.0f s", want_s,
                 SOAK_MIN_REPS, period_s);
    }
    s_su.duration = (double)s->nreps * period_s;
    assert_int_equal(s_hold_table(s), 0);
    assert_true(s->nholds >= 1);
    s->rep = malloc((size_t)s->nreps * sizeof *s->rep);
    assert_non_null(s->rep);
    for (int k = 0; k < s->nreps; ++k) {
        s_rep_init(&s->rep[k]);
    }
    s->bad_tick = -1;
    s->c0 = clock();
    printf("soak: %s on the thermal plant, %d repetitions of %.0f s = %.0f s simulated, "
           "%d holds per repetition, noise %.2f mN std\n",
           s_su.scn.name, s->nreps, period_s, s_su.duration, s->nholds,
           1e3 * (double)s_su.plant.v[PL_P_NOISE]);
    const long n = sim_run(&s_su, s_sink, s, err, sizeof err);
    if (n < 0) {
        fail_msg("soak: %s", err);
    }
    s_progress(s, s->nreps - 1);
    const double wall = (double)(clock() - s->c0) / CLOCKS_PER_SEC;
    printf("soak: %ld ticks in %.1f s CPU (%.0fx real time)\n", n, wall,
           wall > 0.0 ? s_su.duration / wall : 0.0);
    assert_int_equal(n, (long)s->nreps * s->period);

    /* 1. No fault, ever (the latched mask also covers the settle). */
    if (s->bad_tick >= 0) {
        fail_msg("soak: at t = %.4f s: latched 0x%x, state %s, control-law fault %u",
                 (double)s->bad_tick / s->rate, (unsigned)s->bad_mask,
                 sup_state_name(s->bad_state), (unsigned)s->bad_ctl);
    }
    printf("soak: no fault latched, supervisor RUNNING and no control-law trip "
           "over all %ld ticks\n", n);

    /* 2. No drift of accuracy. Bound from the noise: white load-cell noise
     * of std sn per cell through the 4th-order Butterworth force filter
     * (filter.wc, eq. B.4) keeps the filter's noise bandwidth
     * B = (wc / 2 pi) (pi / 8) / sin(pi / 8) of the fs / 2 band, so the
     * filtered difference of two cells has std se = sqrt(2) sn
     * sqrt(B / (fs / 2)); in closed loop the measured error is S times that
     * (S: the loop's sensitivity). A steady window of W = 0.25 s holds
     * about 2 B W independent samples of filtered noise: its mean has std
     * se / sqrt(2 B W), and the difference of two repetitions sqrt(2)
     * times that. Bound: 6 of those
     * (one in ~5e8 per comparison, N x holds comparisons) plus one load-cell
     * code (0.27 mN), the quantisation the noise-free loop dithers by
     * (docs/results.md: 1 code peak to peak at the holds). */
    const double sn = (double)s_su.plant.v[PL_P_NOISE];
    const double wc = (double)s_su.ctl.v[CTL_P_FILTER_WC];
    const double bw = wc / (2.0 * SOAK_PI) * (SOAK_PI / 8.0) / sin(SOAK_PI / 8.0);
    const double se = sqrt(2.0) * sn * sqrt(bw / (s->rate / 2.0));
    double w_s = INFINITY;
    for (int h = 0; h < s->nholds; ++h) {
        w_s = fmin(w_s, (double)s->rep[SOAK_BASE].n[h] / s->rate);
    }
    const double b_mean = 6.0 * sqrt(2.0) * se / sqrt(2.0 * bw * w_s) + LSB_N;
    /* The mean over the window low-passes the error below ~1 / W = 4 Hz,
     * where the integral action makes |S| << 1, so se / sqrt(2 B W) bounds
     * the mean's noise from above. The max sees the error's whole band,
     * where the loop's sensitivity peak Ms amplifies the noise: it uses the
     * error std measured on the baseline's settled holds (|mean| < 1 mN, the
     * thesis's accuracy, 6.3.2), checked against Ms <= 2 (a modulus margin
     * of at least 0.5, the usual robustness limit). The max of |e| over a
     * window (or over the ramps) is the noise-free error plus the largest
     * noise excursion in it, between 0 and ~6 std: two repetitions differ
     * by at most 6 std plus one code. */
    double se_meas = 0.0;
    for (int h = 0; h < s->nholds; ++h) {
        const soak_rep_t *r = &s->rep[SOAK_BASE];
        const double mu = r->sum[h] / (double)r->n[h];
        const double sd = sqrt(fmax(r->sum2[h] / (double)r->n[h] - mu * mu, 0.0));
        if (fabs(mu) < 1e-3) {
            se_meas = fmax(se_meas, sd);
        }
    }
    const double b_max = 6.0 * fmax(se_meas, se) + LSB_N;
    printf("soak: noise %.2f mN per cell -> filtered error std %.3f mN (B = %.1f Hz), "
           "measured %.3f mN; bounds: hold mean %.3f mN, max %.3f mN\n",
           1e3 * sn, 1e3 * se, bw, 1e3 * se_meas, 1e3 * b_mean, 1e3 * b_max);
    assert_true(se_meas > 0.0);
    assert_true(se_meas <= 2.0 * se);
    int ok = 1;
    for (int h = 0; h < s->nholds; ++h) {
        char what[64];
        snprintf(what, sizeof what, "hold %d (%+.0f N) mean err", h, s->hold_ref[h]);
        ok &= s_check_series(s, what, s_m_mean, h, b_mean, 0, 1e-3, "mN");
        snprintf(what, sizeof what, "hold %d (%+.0f N) max err", h, s->hold_ref[h]);
        ok &= s_check_series(s, what, s_m_max, h, b_max, 0, 1e-3, "mN");
    }
    ok &= s_check_series(s, "ramp max err (|ref| <= 3.1 N)", s_m_ramp, 0, b_max, 0, 1e-3, "mN");

    /* 3. Bounded integrators. The integral never exceeds the highest
     * ceiling, Phi (ctl_pid.c clips it into the dynamic-saturation limits
     * every tick); its per-repetition peak in the last repetition is not
     * above the first few, and has no trend, within 6 x its scatter across
     * repetitions (noise moves where u = P + I + D meets the ceiling) plus
     * one 12-bit DAC code of power at Phi (dP = 2 P / I x sensor.imax / 4096
     * = 14 mW at 14.4 W, 0.4 A: the resolution of what the integral drives). */
    const double phi = (double)s_su.ctl.v[CTL_P_RAPID_PHI];
    const double imax_w = (double)s_su.plant.v[PL_P_IMAX];
    const double i_phi = sqrt(phi / (double)s_su.plant.v[PL_P_RNOM]); /* A at Phi */
    const double b_i = 6.0 * s_scatter(s, s_m_imax, 0) + 2.0 * phi / i_phi * imax_w / 4096.0;
    long clamp = 0, sat = 0;
    double i_peak = 0.0;
    for (int k = 0; k < s->nreps; ++k) {
        clamp = s->rep[k].clamp_max > clamp ? s->rep[k].clamp_max : clamp;
        sat = s->rep[k].sat_max > sat ? s->rep[k].sat_max : sat;
        i_peak = fmax(i_peak, s->rep[k].i_max);
    }
    ok &= s_check_series(s, "max |integral|", s_m_imax, 0, b_i, 1, 1.0, "W");
    /* At its clamp (or the output at its limit) only while the command is
     * out of reach: the longest such stretch is one hold (the +-3 N holds
     * never settle, docs/results.md); a reversal of the command reverses
     * the error and takes it off the next tick. */
    printf("soak: integral peak %.3f W (ceiling %.1f W); longest at clamp %.4f s, "
           "output at a limit %.4f s (bound: one hold, %.1f s)\n",
           i_peak, phi, (double)clamp / s->rate, (double)sat / s->rate, s->hold_max_s);
    ok &= i_peak <= phi;
    ok &= (double)clamp / s->rate <= s->hold_max_s;
    ok &= (double)sat / s->rate <= s->hold_max_s;

    /* 4. Wire temperatures and peak forces: absolute limits every
     * repetition (Fmax + 0.3 N; the 150 C damage temperature), and against
     * the first repetitions within 6 x their scatter plus the resolution
     * (one load-cell code; 0.1 C). */
    const double fmax_n = (double)s_su.ctl.v[CTL_P_AO_FMAX];
    double t_peak = -INFINITY, f_peak = -INFINITY;
    for (int k = 0; k < s->nreps; ++k) {
        for (int w = 0; w < 2; ++w) {
            t_peak = fmax(t_peak, s->rep[k].temp_max[w]);
            f_peak = fmax(f_peak, s->rep[k].f_max[w]);
        }
    }
    printf("soak: peak wire temperature %.2f C (limit %.0f C), peak wire force %.4f N "
           "(limit Fmax + %.1f = %.1f N)\n",
           t_peak, T_DAMAGE_C, f_peak, F_PEAK_MARGIN_N, fmax_n + F_PEAK_MARGIN_N);
    ok &= t_peak < T_DAMAGE_C;
    ok &= f_peak <= fmax_n + F_PEAK_MARGIN_N;
    for (int w = 0; w < 2; ++w) {
        ok &= s_check_series(s, w == 0 ? "peak temperature left" : "peak temperature right",
                             s_m_temp, w, 6.0 * s_scatter(s, s_m_temp, w) + 0.1, 1, 1.0, "C");
        ok &= s_check_series(s, w == 0 ? "peak force left" : "peak force right", s_m_fmax,
                             w, 6.0 * s_scatter(s, s_m_fmax, w) + LSB_N, 1, 1.0, "N");
    }
    s_write_csv(s);
    assert_true(ok);
    free(s->rep);
    free(s->steady_of);
    free(s->in_hold);
}

int main(int argc, char **argv)
{
    const char *arg = argc > 1 ? argv[1] : getenv("SMA_SOAK_S");
    if (arg != NULL && arg[0] != '\0') {
        char *end;
        errno = 0;
        s_req_s = strtod(arg, &end);
        if (errno != 0 || *end != '\0' || !(s_req_s > 0.0) || s_req_s > 1.0e6) {
            fprintf(stderr, "test_soak: duration '%s': expected seconds in (0, 1e6]\n", arg);
            return 2;
        }
    }
    if (argc > 2) {
        s_scenario = argv[2];
    }
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_soak)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
