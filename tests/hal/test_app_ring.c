/* firmware/app telemetry ring (single producer ISR, single consumer main
 * loop) and the command publication, on the host. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "tlm_ring.h"

static tlm_ring_t s_r;

static void test_ring_order_and_drop(void **state)
{
    (void)state;
    memset(&s_r, 0, sizeof s_r);
    tlm_ring_init(&s_r);
    app_tlm_t rec, out;
    memset(&rec, 0, sizeof rec);
    assert_int_equal(tlm_ring_take(&s_r, &out), 0);
    for (uint32_t k = 0; k < TLM_RING_LEN; ++k) {
        rec.tlm.tick = k;
        assert_int_equal(isr_tlm_ring_post(&s_r, &rec), 1);
    }
    rec.tlm.tick = 999U;
    assert_int_equal(isr_tlm_ring_post(&s_r, &rec), 0); /* full: dropped */
    assert_null(isr_tlm_ring_claim(&s_r));
    assert_int_equal(s_r.dropped, 2U);
    for (uint32_t k = 0; k < TLM_RING_LEN; ++k) {
        assert_int_equal(tlm_ring_take(&s_r, &out), 1);
        assert_int_equal(out.tlm.tick, k);
    }
    assert_int_equal(tlm_ring_take(&s_r, &out), 0);
    /* zero-copy path, across the index wrap */
    for (uint32_t k = 0; k < 3U * TLM_RING_LEN; ++k) {
        app_tlm_t *slot = isr_tlm_ring_claim(&s_r);
        assert_non_null(slot);
        slot->tlm.tick = 1000U + k;
        isr_tlm_ring_commit(&s_r);
        assert_int_equal(tlm_ring_take(&s_r, &out), 1);
        assert_int_equal(out.tlm.tick, 1000U + k);
        assert_int_equal(out.dropped, 2U); /* the count travels with records */
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_ring_order_and_drop)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
