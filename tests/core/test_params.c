/* Unit tests for the parameter table (ctl_params.h) and its compilation
 * into the integer configuration (ctl_config.h): defaults, per-value
 * checks, consistency checks, error codes, bad_key, and the guarantee that
 * a rejected set leaves the output configuration untouched. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <float.h>

#include "core_test_util.h"
#include "ctl_config.h"
#include "ctl_params.h"

#define SENTINEL 0xA5

/* Compile p into a sentinel-filled cfg; on error, check the code, the key
 * and that cfg was not written at all. */
static void s_expect_reject(const ctl_params_t *p, prm_err_t err, int key)
{
    ctl_cfg_t cfg, ref;
    memset(&cfg, SENTINEL, sizeof cfg);
    memset(&ref, SENTINEL, sizeof ref);
    int bad = -12345;
    const prm_err_t e = ctl_config_compile(p, &cfg, &bad);
    if (e != err || bad != key) {
        print_error("compile: err %d (want %d), bad_key %d (want %d = %s)\n",
                    (int)e, (int)err, bad, key,
                    key >= 0 ? ctl_param_defs[key].key : "-");
        fail();
    }
    assert_memory_equal(&cfg, &ref, sizeof cfg);
}

static void s_expect_set_reject(ctl_params_t *p, const char *key, float v,
                                prm_err_t err)
{
    ctl_params_t before;
    memcpy(&before, p, sizeof before);
    const prm_err_t e = ctl_params_set(p, key, v);
    if (e != err) {
        print_error("set %s = %g: err %d, want %d\n", key, (double)v, (int)e, (int)err);
        fail();
    }
    assert_memory_equal(p, &before, sizeof before);
}

static void test_defaults_compile(void **state)
{
    (void)state;
    ctl_params_t p;
    ctl_cfg_t cfg;
    memset(&cfg, SENTINEL, sizeof cfg);
    int bad = -1;
    ctl_params_defaults(&p);
    assert_int_equal(ctl_config_compile(&p, &cfg, &bad), PRM_OK);
    /* A few compiled values against the thesis numbers. */
    assert_int_equal(cfg.rate_hz, 5000U);
    assert_int_equal(cfg.force_pid.kp_q16, 70 << 16);
    assert_int_equal(cfg.softsat.four_a_q22, tq(1.2, 22));
    assert_int_equal(cfg.rapid.plo_q22, tq((double)2.92f, 22));
    assert_int_equal(cfg.rapid.phi_q22, tq((double)14.4f, 22));
    assert_int_equal(cfg.antislack.fmin_q22, tq((double)0.2f, 22));
    assert_int_equal(cfg.antioverload.fmax_q22, tq((double)3.3f, 22));
    assert_int_equal(cfg.single_pmax_q22, tq(5.0, 22));
    assert_int_equal(cfg.fover_q22, tq(9.0, 22));
    assert_int_equal(cfg.antislack_on, 1);
    assert_int_equal(cfg.ao_mode, 2);
}

static void test_table_defaults_in_range(void **state)
{
    (void)state;
    assert_int_equal(CTL_P_COUNT, sizeof ctl_param_defs / sizeof ctl_param_defs[0]);
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        const prm_def_t *d = &ctl_param_defs[i];
        assert_non_null(d->key);
        assert_non_null(d->unit);
        assert_non_null(d->help);
        assert_true(d->min < d->max);
        if (!(d->def >= d->min && d->def <= d->max)) {
            print_error("%s default %g outside [%g, %g]\n", d->key, (double)d->def,
                        (double)d->min, (double)d->max);
            fail();
        }
        assert_int_equal(prm_check(d, d->def), PRM_OK);
        if (d->integer != 0U) {
            assert_true(floorf(d->def) == d->def);
            assert_true(floorf(d->min) == d->min && floorf(d->max) == d->max);
        }
        /* Keys are unique: find returns this very row. */
        assert_int_equal(prm_find(ctl_param_defs, CTL_P_COUNT, d->key), i);
    }
    ctl_params_t p;
    ctl_params_defaults(&p);
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        assert_true(p.v[i] == ctl_param_defs[i].def);
    }
}

static void test_unknown_key(void **state)
{
    (void)state;
    ctl_params_t p;
    ctl_params_defaults(&p);
    const char *keys[] = {"force.kq", "", "FORCE.KP", "force.kp ", "force", "kp",
                          "force.kp.x", "antislack.fmin2"};
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; ++i) {
        assert_int_equal(prm_find(ctl_param_defs, CTL_P_COUNT, keys[i]), -1);
        s_expect_set_reject(&p, keys[i], 1.0f, PRM_E_UNKNOWN_KEY);
    }
    /* An unknown key takes precedence over a bad value. */
    s_expect_set_reject(&p, "nope", NAN, PRM_E_UNKNOWN_KEY);
}

static void test_not_finite_every_key(void **state)
{
    (void)state;
    const float bad[] = {NAN, -NAN, INFINITY, -INFINITY};
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        for (size_t k = 0; k < 4; ++k) {
            ctl_params_t p;
            ctl_params_defaults(&p);
            s_expect_set_reject(&p, ctl_param_defs[i].key, bad[k], PRM_E_NOT_FINITE);
            p.v[i] = bad[k];
            s_expect_reject(&p, PRM_E_NOT_FINITE, i);
        }
    }
}

static void test_range_every_key(void **state)
{
    (void)state;
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        const prm_def_t *d = &ctl_param_defs[i];
        const float below[] = {nextafterf(d->min, -INFINITY), d->min - 1.0f, -FLT_MAX};
        const float above[] = {nextafterf(d->max, INFINITY), d->max + 1.0f, FLT_MAX};
        for (size_t k = 0; k < 3; ++k) {
            ctl_params_t p;
            ctl_params_defaults(&p);
            s_expect_set_reject(&p, d->key, below[k], PRM_E_RANGE);
            s_expect_set_reject(&p, d->key, above[k], PRM_E_RANGE);
            p.v[i] = below[k];
            s_expect_reject(&p, PRM_E_RANGE, i);
            p.v[i] = above[k];
            s_expect_reject(&p, PRM_E_RANGE, i);
        }
        /* Both ends are accepted by the per-value check. */
        ctl_params_t p;
        ctl_params_defaults(&p);
        assert_int_equal(ctl_params_set(&p, d->key, d->min), PRM_OK);
        assert_true(p.v[i] == d->min);
        assert_int_equal(ctl_params_set(&p, d->key, d->max), PRM_OK);
        assert_true(p.v[i] == d->max);
    }
}

static void test_not_integer(void **state)
{
    (void)state;
    const struct {
        const char *key;
        float v;
    } cases[] = {
        {"ctl.rate_hz", 5000.5f},    {"antislack.enable", 0.5f},
        {"antioverload.mode", 1.5f}, {"cal.enc_zero", 0.25f},
        {"cal.enc_zero", -10.5f},    {"cal.enc_cpr", 8192.5f},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        const int i = prm_find(ctl_param_defs, CTL_P_COUNT, cases[k].key);
        assert_true(i >= 0);
        assert_int_equal(ctl_param_defs[i].integer, 1);
        ctl_params_t p;
        ctl_params_defaults(&p);
        s_expect_set_reject(&p, cases[k].key, cases[k].v, PRM_E_NOT_INTEGER);
        p.v[i] = cases[k].v;
        s_expect_reject(&p, PRM_E_NOT_INTEGER, i);
    }
    /* Whole numbers are fine; non-integer values for real keys too. */
    ctl_params_t p;
    ctl_params_defaults(&p);
    assert_int_equal(ctl_params_set(&p, "ctl.rate_hz", 4000.0f), PRM_OK);
    assert_int_equal(ctl_params_set(&p, "antioverload.mode", 1.0f), PRM_OK);
    assert_int_equal(ctl_params_set(&p, "force.kp", 70.5f), PRM_OK);
    /* Every integer key rejects a half. */
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        if (ctl_param_defs[i].integer == 0U) {
            continue;
        }
        ctl_params_defaults(&p);
        const float v = ctl_param_defs[i].min + 0.5f;
        s_expect_set_reject(&p, ctl_param_defs[i].key, v, PRM_E_NOT_INTEGER);
    }
}

typedef struct {
    const char *key[2];
    float v[2];
    ctl_param_id_t bad;
} incons_t;

static void test_inconsistent_sets(void **state)
{
    (void)state;
    const incons_t cases[] = {
        /* rapid.rt >= rapid.rramp */
        {{"rapid.rt", "rapid.rramp"}, {90.0f, 90.0f}, CTL_P_RAPID_RT},
        {{"rapid.rt", "rapid.rramp"}, {95.0f, 90.0f}, CTL_P_RAPID_RT},
        /* rapid.plo > rapid.phi */
        {{"rapid.plo", "rapid.phi"}, {15.0f, 14.4f}, CTL_P_RAPID_PLO},
        {{"rapid.plo", "rapid.phi"}, {2.92f, 2.0f}, CTL_P_RAPID_PLO},
        /* antislack.fmin >= antioverload.fmax */
        {{"antislack.fmin", "antioverload.fmax"}, {3.3f, 3.3f}, CTL_P_ANTISLACK_FMIN},
        {{"antislack.fmin", "antioverload.fmax"}, {4.0f, 3.3f}, CTL_P_ANTISLACK_FMIN},
        /* antioverload.fmax >= sup.fover */
        {{"antioverload.fmax", "sup.fover"}, {6.0f, 5.0f}, CTL_P_AO_FMAX},
        /* force.ti tiny: ki = 70 * 2e-4 / 1e-5 = 1400 > 8 (Q28) */
        {{"force.ti", "force.ti"}, {1e-5f, 1e-5f}, CTL_P_FORCE_TI},
        {{"force.ti", "force.kp"}, {1e-3f, 1000.0f}, CTL_P_FORCE_TI},
        /* pos.ti tiny: ki = 100 * 2e-4 / 1e-6 */
        {{"pos.ti", "pos.kp"}, {1e-6f, 100.0f}, CTL_P_POS_TI},
        /* filter.wc above 0.8 Nyquist of the rate */
        {{"filter.wc", "ctl.rate_hz"}, {5000.0f, 1000.0f}, CTL_P_FILTER_WC},
        /* load-cell gain 0, or too big for Q38 (> 2^-7 N/code) */
        {{"cal.lc_l_gain", "cal.lc_l_gain"}, {0.0f, 0.0f}, CTL_P_CAL_LC_L_GAIN},
        {{"cal.lc_r_gain", "cal.lc_r_gain"}, {-0.009f, -0.009f}, CTL_P_CAL_LC_R_GAIN},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        ctl_params_t p;
        ctl_params_defaults(&p);
        /* Each value is fine alone. */
        assert_int_equal(ctl_params_set(&p, cases[k].key[0], cases[k].v[0]), PRM_OK);
        assert_int_equal(ctl_params_set(&p, cases[k].key[1], cases[k].v[1]), PRM_OK);
        s_expect_reject(&p, PRM_E_INCONSISTENT, (int)cases[k].bad);
    }
    /* Boundary that is consistent: rt just below rramp, plo == phi. */
    ctl_params_t p;
    ctl_cfg_t cfg;
    int bad = -1;
    ctl_params_defaults(&p);
    assert_int_equal(ctl_params_set(&p, "rapid.rt", 89.0f), PRM_OK);
    assert_int_equal(ctl_params_set(&p, "rapid.plo", 14.4f), PRM_OK);
    assert_int_equal(ctl_config_compile(&p, &cfg, &bad), PRM_OK);
}

/* Regression test for a bug found and fixed (was: minor, ctl_config.c: any ctl_pid_design failure is reported as
 * FAIL(FORCE_TI) / FAIL(POS_TI)): a derivative gain that overflows is
 * blamed on Ti, which is fine. Input that failed before the fix: force.kp 100, force.td 1
 * (kd = Kp Td / Ts = 5e5 > 2^14, the Q16 product limit), force.ti at its
 * default (ki = 100 * 2e-4 / 0.0115 = 1.74 fits): bad_key = force.ti; a
 * user told "force.ti is inconsistent" changes the wrong value. Expected
 * the key of a parameter involved in kd (force.kp, force.td or force.tf). */
static void test_derivative_overflow_blames_td(void **state)
{
    (void)state;
    ctl_params_t p;
    ctl_cfg_t cfg, ref;
    int bad = -1;
    memset(&cfg, SENTINEL, sizeof cfg);
    memset(&ref, SENTINEL, sizeof ref);
    ctl_params_defaults(&p);
    assert_int_equal(ctl_params_set(&p, "force.kp", 100.0f), PRM_OK);
    assert_int_equal(ctl_params_set(&p, "force.td", 1.0f), PRM_OK);
    assert_int_equal(ctl_config_compile(&p, &cfg, &bad), PRM_E_INCONSISTENT);
    assert_memory_equal(&cfg, &ref, sizeof cfg);
    if (bad != CTL_P_FORCE_KP && bad != CTL_P_FORCE_TD && bad != CTL_P_FORCE_TF) {
        print_error("bad_key = %s, expected force.kp/td/tf\n",
                    bad >= 0 ? ctl_param_defs[bad].key : "-");
        fail();
    }
}

static void test_first_bad_key_reported(void **state)
{
    (void)state;
    ctl_params_t p;
    ctl_params_defaults(&p);
    p.v[CTL_P_AO_FMAX] = 100.0f;
    p.v[CTL_P_FORCE_KP] = NAN;
    s_expect_reject(&p, PRM_E_NOT_FINITE, CTL_P_FORCE_KP);
    /* A per-value error wins over an inconsistency elsewhere. */
    ctl_params_defaults(&p);
    p.v[CTL_P_RAPID_RT] = 95.0f; /* inconsistent with rramp 90 */
    p.v[CTL_P_CAL_ENC_CPR] = 10.0f; /* out of range */
    s_expect_reject(&p, PRM_E_RANGE, CTL_P_CAL_ENC_CPR);
}

static void test_compile_success_overwrites(void **state)
{
    (void)state;
    ctl_params_t p;
    ctl_cfg_t cfg, ref;
    int bad = -1;
    memset(&cfg, SENTINEL, sizeof cfg);
    memset(&ref, SENTINEL, sizeof ref);
    ctl_params_defaults(&p);
    assert_int_equal(ctl_params_set(&p, "force.kp", 35.0f), PRM_OK);
    assert_int_equal(ctl_config_compile(&p, &cfg, &bad), PRM_OK);
    assert_memory_not_equal(&cfg, &ref, sizeof cfg);
    assert_int_equal(cfg.force_pid.kp_q16, 35 << 16);
}

static void test_strerror(void **state)
{
    (void)state;
    const prm_err_t codes[] = {PRM_OK, PRM_E_UNKNOWN_KEY, PRM_E_NOT_FINITE, PRM_E_RANGE,
                               PRM_E_NOT_INTEGER, PRM_E_INCONSISTENT, PRM_E_PARSE};
    for (size_t i = 0; i < 7; ++i) {
        assert_non_null(prm_strerror(codes[i]));
        for (size_t j = 0; j < i; ++j) {
            assert_string_not_equal(prm_strerror(codes[i]), prm_strerror(codes[j]));
        }
    }
    assert_string_equal(prm_strerror((prm_err_t)99), "unknown error");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_compile),
        cmocka_unit_test(test_table_defaults_in_range),
        cmocka_unit_test(test_unknown_key),
        cmocka_unit_test(test_not_finite_every_key),
        cmocka_unit_test(test_range_every_key),
        cmocka_unit_test(test_not_integer),
        cmocka_unit_test(test_inconsistent_sets),
        cmocka_unit_test(test_derivative_overflow_blames_td),
        cmocka_unit_test(test_first_bad_key_reported),
        cmocka_unit_test(test_compile_success_overwrites),
        cmocka_unit_test(test_strerror),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
