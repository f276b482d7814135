/* Calibration procedures: good data gives the right parameters, bad data
 * (noisy tare, implausible span, span that hides the 9 N trip, negative or
 * absurd resistance, moving pendulum) is refused and changes nothing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <string.h>

#include <cmocka.h>

#include "cal_proc.h"

#define N 200U

static uint64_t s_rng = 12345U;
static double s_gauss(void)
{
    double acc = 0.0; /* Irwin-Hall(12) - 6: std 1 */
    for (int i = 0; i < 12; ++i) {
        s_rng = s_rng * 6364136223846793005ULL + 1442695040888963407ULL;
        acc += (double)(s_rng >> 11) / 9007199254740992.0;
    }
    return acc - 6.0;
}

static void s_fill(uint16_t *x, double mean, double std)
{
    for (size_t i = 0; i < N; ++i) {
        double v = mean + std * s_gauss();
        x[i] = (uint16_t)(v < 0 ? 0 : (v > 65535 ? 65535 : v + 0.5));
    }
}

static void test_tare_and_span(void **state)
{
    (void)state;
    ctl_params_t p, before;
    ctl_params_defaults(&p);
    uint16_t x[N];
    cal_stats_t st;
    /* Tare: offset 32900 codes with 5 codes of noise (the thesis's ~0.005 N
     * at 0.27 mN per code is ~18 codes peak to peak, ~3-5 codes std). */
    s_fill(x, 32900.0, 5.0);
    assert_int_equal(cal_tare(&p, 0, x, N, 10.0, &st), CAL_OK);
    /* The mean of 200 samples of std 5 is within 4 std errors (1.4 codes). */
    assert_true(fabs(p.v[CTL_P_CAL_LC_L_OFF] - 32900.0) < 1.5);
    /* A noisy tare is refused and changes nothing. */
    before = p;
    s_fill(x, 32900.0, 40.0);
    assert_int_equal(cal_tare(&p, 0, x, N, 10.0, &st), CAL_E_NOISY);
    assert_memory_equal(&p, &before, sizeof p);
    /* Span: a 200 g mass (1.961 N) on a cell of true gain 2.9e-4 N/code. */
    const double g_true = 2.9e-4, off = p.v[CTL_P_CAL_LC_L_OFF];
    s_fill(x, off + 0.2 * 9.80665 / g_true, 5.0);
    assert_int_equal(cal_span(&p, 0, x, N, 0.2, 10.0, &st), CAL_OK);
    /* Gain error from the mean's 1.4-code uncertainty over 6762 codes and
     * the offset's 1.5: < 0.05 %. */
    assert_true(fabs(p.v[CTL_P_CAL_LC_L_GAIN] - g_true) / g_true < 5e-4);
    /* A span 30 % off nominal is implausible. */
    before = p;
    s_fill(x, off + 0.2 * 9.80665 / (1.3 * 18.0 / 65536.0), 5.0);
    assert_int_equal(cal_span(&p, 0, x, N, 0.2, 10.0, &st), CAL_E_RANGE);
    assert_memory_equal(&p, &before, sizeof p);
    /* A gain that keeps the span plausible but, with an offset far from
     * mid-scale, puts +9 N beyond code 65535 (the trip could never fire). */
    ctl_params_t q;
    ctl_params_defaults(&q);
    s_fill(x, 36800.0, 3.0);
    assert_int_equal(cal_tare(&q, 1, x, N, 10.0, &st), CAL_OK);
    const double g_small = 0.85 * 18.0 / 65536.0;
    s_fill(x, q.v[CTL_P_CAL_LC_R_OFF] + 0.2 * 9.80665 / g_small, 3.0);
    before = q;
    assert_int_equal(cal_span(&q, 1, x, N, 0.2, 10.0, &st), CAL_E_SPAN);
    assert_memory_equal(&q, &before, sizeof q);
}

static void test_amp_and_cold_resistance(void **state)
{
    (void)state;
    ctl_params_t p, before;
    ctl_params_defaults(&p);
    uint16_t vl[N], vr[N];
    cal_stats_t st;
    /* Amplifier: true full scale 0.78 A; DAC 1024 into 100 ohm. */
    const double vg = p.v[CTL_P_CAL_V_L_GAIN];
    const double i = 1024.0 * 0.78 / 4095.0;
    s_fill(vl, i * 100.0 / vg, 2.0);
    assert_int_equal(cal_amp_gain(&p, 0, 1024, 100.0, vl, N, &st), CAL_OK);
    assert_true(fabs(p.v[CTL_P_CAL_DAC_FS] - 0.78) < 0.78 * 1e-3);
    /* Cold R0 = 94 ohm on both wires at DAC 256 (about 0.05 A). */
    const double i0 = 256.0 * p.v[CTL_P_CAL_DAC_FS] / 4095.0;
    s_fill(vl, i0 * 94.0 / vg, 2.0);
    s_fill(vr, i0 * 95.0 / vg, 2.0);
    double r0[2];
    assert_int_equal(cal_cold_resistance(&p, 256, vl, vr, N, r0), CAL_OK);
    assert_true(fabs(r0[0] - 94.0) < 0.1 && fabs(r0[1] - 95.0) < 0.1);
    /* Thesis 6.3.2: Rt = 85, Rramp = 90 for R0 = 94 (5 % margin). */
    assert_true(fabs(p.v[CTL_P_RAPID_RT] - 85.5) < 0.2);
    assert_true(fabs(p.v[CTL_P_RAPID_RRAMP] - 90.5) < 0.2);
    /* Open wire (voltage at the rail) or a dead channel: refused. */
    before = p;
    s_fill(vl, 65535.0, 0.0);
    assert_int_equal(cal_cold_resistance(&p, 256, vl, vr, N, r0), CAL_E_RANGE);
    assert_memory_equal(&p, &before, sizeof p);
    memset(vl, 0, sizeof vl);
    assert_int_equal(cal_cold_resistance(&p, 256, vl, vr, N, r0), CAL_E_NOISY);
    assert_memory_equal(&p, &before, sizeof p);
}

static void test_encoder_zero(void **state)
{
    (void)state;
    ctl_params_t p, before;
    ctl_params_defaults(&p);
    int32_t c[N];
    for (size_t i = 0; i < N; ++i) {
        c[i] = 1234 + (int32_t)(i % 2U);
    }
    assert_int_equal(cal_encoder_zero(&p, c, N), CAL_OK);
    assert_true(p.v[CTL_P_CAL_ENC_ZERO] == 1235.0f || p.v[CTL_P_CAL_ENC_ZERO] == 1234.0f);
    before = p;
    c[7] = 1240; /* the pendulum swung */
    assert_int_equal(cal_encoder_zero(&p, c, N), CAL_E_NOISY);
    assert_memory_equal(&p, &before, sizeof p);
    assert_int_equal(cal_encoder_zero(&p, c, 10), CAL_E_SAMPLES);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tare_and_span),
        cmocka_unit_test(test_amp_and_cold_resistance),
        cmocka_unit_test(test_encoder_zero),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
