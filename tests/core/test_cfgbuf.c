/* The configuration double buffer (ctl_cfgbuf): a set reaches the tick
 * whole or not at all. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "ctl_cfgbuf.h"

/* A buffer published with the default set, as at boot. */
static void s_boot(ctl_cfgbuf_t *b, ctl_params_t *p)
{
    int bad = -1;
    ctl_params_defaults(p);
    assert_int_equal(ctl_cfgbuf_init(b, p, &bad), PRM_OK);
}

static void test_publish_and_reject(void **state)
{
    (void)state;
    static ctl_cfgbuf_t b;
    ctl_params_t p;
    int bad = -1;
    s_boot(&b, &p);
    const ctl_cfg_t *c0 = isr_ctl_cfgbuf_current(&b);
    const int32_t kp0 = c0->force_pid.kp_q16;
    assert_int_equal(kp0, 70 * 65536);

    /* A good change is published into the other slot, whole. */
    assert_int_equal(ctl_params_set(&p, "force.kp", 100.0f), PRM_OK);
    assert_int_equal(ctl_cfgbuf_apply(&b, &p, &bad), PRM_OK);
    const ctl_cfg_t *c1 = isr_ctl_cfgbuf_current(&b);
    assert_ptr_not_equal(c0, c1);
    assert_int_equal(c1->force_pid.kp_q16, 100 * 65536);
    assert_int_equal(b.generation, 2U);
    /* Each slot carries its own set's generation: the pair the ISR reads
     * with one index load (the replay stream's cfg_gen). */
    uint32_t g = 0U;
    assert_ptr_equal(isr_ctl_cfgbuf_current_gen(&b, &g), c1);
    assert_int_equal(g, 2U);

    /* An inconsistent set (Rt >= Rramp) is rejected: the published slot
     * keeps every byte, the generation does not move. */
    ctl_cfg_t before;
    memcpy(&before, c1, sizeof before);
    assert_int_equal(ctl_params_set(&p, "force.kp", 120.0f), PRM_OK);
    assert_int_equal(ctl_params_set(&p, "rapid.rt", 95.0f), PRM_OK);
    assert_int_equal(ctl_cfgbuf_apply(&b, &p, &bad), PRM_E_INCONSISTENT);
    assert_int_equal(bad, (int)CTL_P_RAPID_RT);
    assert_ptr_equal(isr_ctl_cfgbuf_current(&b), c1);
    assert_memory_equal(isr_ctl_cfgbuf_current(&b), &before, sizeof before);
    assert_int_equal(b.generation, 2U);

    /* Fixing the set publishes both changes together. */
    assert_int_equal(ctl_params_set(&p, "rapid.rt", 85.0f), PRM_OK);
    assert_int_equal(ctl_cfgbuf_apply(&b, &p, &bad), PRM_OK);
    const ctl_cfg_t *c2 = isr_ctl_cfgbuf_current(&b);
    assert_int_equal(c2->force_pid.kp_q16, 120 * 65536);
    assert_int_equal(c2->rapid.rt_q16, 85 * 65536);
    assert_ptr_equal(isr_ctl_cfgbuf_current_gen(&b, &g), c2);
    assert_int_equal(g, 3U);
}

/* ctl.rate_hz is fixed at boot (the ISR's timer): a live set publishes
 * coefficients for the running rate, and a set that would not compile at
 * the rate it asks for (so could not boot after a SAVE) is refused. */
static void test_rate_is_boot_time(void **state)
{
    (void)state;
    static ctl_cfgbuf_t b;
    ctl_params_t p;
    int bad = -1;
    s_boot(&b, &p);
    ctl_cfg_t before;
    memcpy(&before, isr_ctl_cfgbuf_current(&b), sizeof before);
    assert_int_equal(before.rate_hz, 5000U);

    /* 20 kHz asked for while running at 5 kHz: accepted (it is stored for
     * SAVE), and what the ISR gets is byte for byte the 5 kHz set. */
    assert_int_equal(ctl_params_set(&p, "ctl.rate_hz", 20000.0f), PRM_OK);
    assert_int_equal(ctl_cfgbuf_apply(&b, &p, &bad), PRM_OK);
    assert_int_equal(b.generation, 2U);
    assert_memory_equal(isr_ctl_cfgbuf_current(&b), &before, sizeof before);

    /* A change made together with it still reaches the ISR. */
    assert_int_equal(ctl_params_set(&p, "force.kp", 90.0f), PRM_OK);
    assert_int_equal(ctl_cfgbuf_apply(&b, &p, &bad), PRM_OK);
    assert_int_equal(isr_ctl_cfgbuf_current(&b)->force_pid.kp_q16, 90 * 65536);
    assert_int_equal(isr_ctl_cfgbuf_current(&b)->rate_hz, 5000U);

    /* A set valid at the rate it names but not at the running one is
     * refused, and neither slot changes (the ISR's nor the idle one):
     * force.td = 0.1 s at 1 kHz is kd = 70 * 0.1 * 1000 = 7000 (fits), at
     * the running 5 kHz 35000 (beyond the PID's 2^14 limit). */
    {
        static ctl_cfgbuf_t snap;
        ctl_params_t q = p;
        assert_int_equal(ctl_params_set(&q, "ctl.rate_hz", 1000.0f), PRM_OK);
        assert_int_equal(ctl_params_set(&q, "force.td", 0.1f), PRM_OK);
        ctl_cfg_t at_1k;
        assert_int_equal(ctl_config_compile(&q, &at_1k, &bad), PRM_OK);
        memcpy(&snap, &b, sizeof snap);
        assert_int_equal(ctl_cfgbuf_apply(&b, &q, &bad), PRM_E_INCONSISTENT);
        assert_int_equal(bad, (int)CTL_P_FORCE_TD);
        assert_memory_equal(&b, &snap, sizeof snap);
    }

    /* filter.wc = 3000 rad/s is valid at 5 kHz (< 0.8 pi 5000) but not at
     * 1 kHz (0.8 pi 1000 = 2513 rad/s): refused as a set, nothing moves. */
    assert_int_equal(ctl_params_set(&p, "ctl.rate_hz", 1000.0f), PRM_OK);
    assert_int_equal(ctl_params_set(&p, "filter.wc", 3000.0f), PRM_OK);
    memcpy(&before, isr_ctl_cfgbuf_current(&b), sizeof before);
    assert_int_equal(ctl_cfgbuf_apply(&b, &p, &bad), PRM_E_INCONSISTENT);
    assert_int_equal(bad, (int)CTL_P_FILTER_WC);
    assert_memory_equal(isr_ctl_cfgbuf_current(&b), &before, sizeof before);
    assert_int_equal(b.generation, 3U);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_publish_and_reject),
                                       cmocka_unit_test(test_rate_is_boot_time)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
