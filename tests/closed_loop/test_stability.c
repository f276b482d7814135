/* Limit of stability of the single-wire force loop (thesis 5.1.3): by the
 * second Ziegler-Nichols method the thesis's model breaks into a limit
 * cycle at Kp = 150 (period 0.019 s) and the bed at Kp = 135 (0.023 s);
 * 'the model predicts the onset of limit cycles to within 10 % of the
 * actual system'. The method is proportional-only (Ti = infinity, Td = 0:
 * force.ti = force.td = 0), test_p_only_onset; the other two tests raise
 * Kp with the thesis's Ti and Td kept (docs/results.md, "Single wire"). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <complex.h>
#include <math.h>
#include <unistd.h>

#include "cl_run.h"

/* Large-signal onset: a sustained oscillation at the 1 N hold of fig. 5.4
 * after the 0.01 -> 1 N step: at least 20
 * reversals larger than 4 load-cell codes (1.1 mN, above the quantisation
 * dither) within the last second. */
static int s_oscillates(double kp, double *period_s)
{
    char set[40];
    snprintf(set, sizeof set, "force.kp=%g", kp);
    const char *sets[] = {set, NULL};
    cl_trace_t c;
    assert_int_equal(cl_run(&c, "fig5.4", sets), 0);
    const size_t i0 = cl_idx(&c, 2.0), i1 = cl_idx(&c, 3.0);
    const long rev = met_reversals(c.fm_l, i0, i1, 4.0 * 18.0 / 65536.0);
    *period_s = rev > 0 ? 2.0 * (double)(i1 - i0) / c.rate / (double)rev : 0.0;
    cl_free(&c);
    return rev >= 20;
}

static void test_onset_of_limit_cycles(void **state)
{
    (void)state;
    double onset = -1.0, period = 0.0;
    for (double kp = 100.0; kp <= 200.0; kp += 2.5) {
        double p;
        const int osc = s_oscillates(kp, &p);
        if (osc) {
            onset = kp;
            period = p;
            break;
        }
    }
    printf("limit cycle onset after a 1 N step: Kp = %.1f W/N, period %.4f s "
           "(thesis model 150 / 0.019 s, bed 135 / 0.023 s)\n", onset, period);
    /* The thesis gains (Kp 70) are stable. */
    double p70;
    assert_false(s_oscillates(70.0, &p70));
    /* Within 10 % of the bed's Kp = 135 (the claim of 5.1.3). */
    assert_true(onset >= 0.9 * 135.0 && onset <= 1.1 * 135.0);
}

/* Run a scenario given as text (a scenario file's lines, host_sim/scenarios
 * README), through a temporary file. */
static void s_run_text(cl_trace_t *c, const char *text)
{
    char path[] = "/tmp/sma_scn_XXXXXX"; /* mkstemp's template */
    const int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    assert_int_equal(cl_run(c, path, NULL), 0);
    remove(path);
}

/* Retuning mid-run through the configuration double buffer: the loop
 * holds 1 N with the thesis's Kp = 70 until t = 2 s, then Kp jumps to kp.
 * Starting from a settled loop, only the quantisation dither perturbs it,
 * so this finds the linear limit of stability (small-signal), while the
 * fig. 5.4 step above excites a large, saturating oscillation. */
static long s_retune_reversals(double kp, long *before, double *period_s)
{
    char scn[512];
    snprintf(scn, sizeof scn, "name = retune\nmode = single\nduration = 4\nsettle = 1\n"
             "set antislack.enable = 0\nset antioverload.mode = 0\n"
             "ref 0 hold 1.0\nchange 2.0 force.kp = %g\n", kp);
    cl_trace_t c;
    s_run_text(&c, scn);
    const double h = 4.0 * 18.0 / 65536.0; /* 4 load-cell codes */
    *before = met_reversals(c.fm_l, cl_idx(&c, 1.0), cl_idx(&c, 2.0), h);
    const long after = met_reversals(c.fm_l, cl_idx(&c, 3.0), cl_idx(&c, 4.0), h);
    *period_s = after > 0 ? 2.0 / (double)after : 0.0;
    cl_free(&c);
    return after;
}

static void test_live_retune_and_linear_onset(void **state)
{
    (void)state;
    double onset = -1.0, period = 0.0;
    for (double kp = 120.0; kp <= 220.0; kp += 2.5) {
        long before;
        double p;
        const long after = s_retune_reversals(kp, &before, &p);
        /* The change takes effect at t = 2 s, not before. */
        assert_int_equal(before, 0);
        if (after >= 20) {
            onset = kp;
            period = p;
            break;
        }
    }
    printf("linear limit of stability (retuned from a settled loop): Kp = %.1f W/N, "
           "period %.4f s (thesis model 150 / 0.019 s)\n", onset, period);
    /* The thesis's model: Kp = 150 (5.1.3); ours reproduces it within 10 %. */
    assert_true(onset >= 0.9 * 150.0 && onset <= 1.1 * 150.0);
}

/* P-only run at a 2.5 N hold: P-only at Kp = 100 (stable) until t = 0.5 s,
 * then Kp = kp. The jump is the kick: the 14.6 mN proportional droop
 * (2.5 N / (1 + 1.7 * 100)) times the gain step adds ~0.7 W at once, which
 * starts a ~10 mN p-p oscillation at the loop's crossover. 2.5 N keeps it
 * linear: the 0 W floor bounds the power swing to the mean 2.5 / 1.7 W, a
 * force p-p of 2 * 1.47 W / 150 W/N = 19.6 mN. Returns the p-p of the
 * measured force over the last second divided by its p-p in the 0.5 s after
 * the kick (>= 1: sustained or growing); *period_s from the upward mean
 * crossings of the last second, linearly interpolated. */
static double s_ponly_ratio(double kp, double *period_s, long *cycles)
{
    char scn[512];
    snprintf(scn, sizeof scn, "name = ponly\nmode = single\nduration = 6\nsettle = 2\n"
             "set plant.pulley = 0\nset antislack.enable = 0\n"
             "set antioverload.mode = 0\nset force.ti = 0\nset force.td = 0\n"
             "set force.kp = 100\nref 0 hold 2.5\nchange 0.5 force.kp = %g\n", kp);
    cl_trace_t c;
    s_run_text(&c, scn);
    const size_t k0 = cl_idx(&c, 0.5), k1 = cl_idx(&c, 1.0);
    const size_t i0 = cl_idx(&c, 5.0), i1 = cl_idx(&c, 6.0);
    const double pp_kick = met_max(c.fm_l, k0, k1) - met_min(c.fm_l, k0, k1);
    const double pp_end = met_max(c.fm_l, i0, i1) - met_min(c.fm_l, i0, i1);
    /* Grown into the 0 W floor: unstable whatever the ratio (a fast-growing
     * run is already at the floor inside the kick window). */
    const int floor_hit = met_min(c.p_l, i0, i1) <= 0.0;
    double mean = 0.0;
    for (size_t i = i0; i < i1; ++i) {
        mean += c.fm_l[i];
    }
    mean /= (double)(i1 - i0);
    double first = -1.0, last = -1.0;
    long n = 0;
    for (size_t i = i0; i + 1 < i1; ++i) {
        const double a = c.fm_l[i] - mean, b = c.fm_l[i + 1] - mean;
        if (a < 0.0 && b >= 0.0) {
            const double tc = c.t[i] + (c.t[i + 1] - c.t[i]) * (-a / (b - a));
            if (first < 0.0) {
                first = tc;
            } else {
                ++n;
            }
            last = tc;
        }
    }
    *cycles = n;
    *period_s = n > 0 ? (last - first) / (double)n : 0.0;
    cl_free(&c);
    return floor_hit ? 1.0 + pp_end / pp_kick : pp_end / pp_kick;
}

/* Linear limit of stability of the sampled P-only loop, for comparison:
 * Kp G(z) B(z) with G(z) the zero-order-hold step of 1.7/(0.7579 s + 1)
 * (eq. 4.15, docs/plant.md "Discretisation") and B(z) the 600 rad/s
 * 4th-order Butterworth by the bilinear transform pre-warped at its corner
 * (5.1.3, docs/firmware.md). The phase crosses -180 deg where
 * Ku = 1 / |G B|; bisection on w in 200-450 rad/s, where it is monotone. */
static void s_linear_ku(double rate_hz, double *ku, double *tu)
{
    const double dt = 1.0 / rate_hz, k = 1.7, t = 0.7579, wc = 600.0;
    const double a = exp(-dt / t), cw = 1.0 / tan(wc * dt / 2.0);
    double lo = 200.0, hi = 450.0;
    double complex l = 0.0;
    for (int it = 0; it < 60; ++it) {
        const double w = 0.5 * (lo + hi);
        const double complex z = cexp(I * w * dt);
        const double complex sn = cw * (z - 1.0) / (z + 1.0); /* s / wc */
        l = k * (1.0 - a) / (z - a);
        for (int j = 1; j <= 2; ++j) {
            l /= sn * sn + 2.0 * sin((2 * j - 1) * 3.14159265358979323846 / 8.0) * sn + 1.0;
        }
        /* G's -90 deg plus the filter's lag: arg in (-pi, 0] until the
         * crossing, then wraps to +pi. */
        if (carg(l) < 0.0) {
            lo = w;
        } else {
            hi = w;
        }
    }
    *ku = 1.0 / cabs(l);
    *tu = 2.0 * 3.14159265358979323846 / (0.5 * (lo + hi));
}

/* The thesis's experiment: bisection on Kp, sustained = the oscillation the
 * kick starts has not decayed after 4.5 s (~240 periods). Below the onset
 * it decays to a small cycle the 0.27 mN load-cell code sustains (its
 * amplitude ~ 3.6 mN W/N / (Ku - Kp), measured: 0.8 mN at 146, 1.6 mN at
 * 148 W/N); above it, it grows to the 0 W floor's ~20 mN. */
static void test_p_only_onset(void **state)
{
    (void)state;
    double lo = 130.0, hi = 170.0, p_hi = 0.0, p, rate_hz = 5000.0;
    long n_hi = 0, n;
    {
        cl_trace_t c;
        assert_int_equal(cl_run(&c, "fig5.4", NULL), 0);
        rate_hz = c.rate;
        cl_free(&c);
    }
    assert_true(s_ponly_ratio(lo, &p, &n) < 1.0);
    assert_true(s_ponly_ratio(hi, &p_hi, &n_hi) >= 1.0);
    while (hi - lo > 0.2) {
        const double mid = 0.5 * (lo + hi);
        if (s_ponly_ratio(mid, &p, &n) >= 1.0) {
            hi = mid;
            p_hi = p;
            n_hi = n;
        } else {
            lo = mid;
        }
    }
    double ku_lin, tu_lin;
    s_linear_ku(rate_hz, &ku_lin, &tu_lin);
    printf("P-only limit of stability (Ziegler-Nichols, 2.5 N hold, %.0f Hz): Ku in "
           "(%.2f, %.2f] W/N, Tu %.5f s over %ld periods; linear sampled loop "
           "%.2f W/N, %.5f s (thesis model 150 / 0.019 s, bed 135 / 0.023 s)\n",
           rate_hz, lo, hi, p_hi, n_hi, ku_lin, tu_lin);
    /* Bounds from the resolution of the numbers compared. The thesis
     * reports its onsets in 5 W/N steps (135, 150), so its 150 stands for
     * 147.5-152.5; ours is known to the final bracket (< 0.2 W/N) and the
     * code-sustained cycle above biases a kick of ~10 mN p-p low by at most
     * 3.6 / 10 = 0.36 W/N. */
    const double ku = hi, res = (hi - lo) + 0.36;
    assert_true(fabs(ku - 150.0) <= 2.5 + res);
    /* The quantisation-free linear loop's Ku lies inside our resolution:
     * the bracket above, and below by the code-sustained bias. */
    assert_true(ku >= ku_lin - (hi - lo) && ku <= ku_lin + res);
    /* Tu is timed over n_hi periods, each crossing interpolated to well
     * under one tick: resolution dt / n_hi against the linear loop's. */
    const double dt = 1.0 / rate_hz;
    assert_true(n_hi >= 40);
    assert_true(fabs(p_hi - tu_lin) <= dt / (double)n_hi + 1e-5);
    /* The thesis's 0.019 s has two significant figures (+-0.5 ms) and is
     * for its 5 kHz servo (5.1.3); faster sampling removes lag and shortens
     * the period (20 kHz: 0.0185 s), so the comparison is made at 5 kHz. */
    if (fabs(rate_hz - 5000.0) < 0.5) {
        assert_true(fabs(p_hi - 0.019) <= 0.0005 + dt / (double)n_hi);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_onset_of_limit_cycles),
                                       cmocka_unit_test(test_live_retune_and_linear_onset),
                                       cmocka_unit_test(test_p_only_onset)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
