/* The two-slot configuration store against the flash fake: a power cut at
 * every erase and program step of a save leaves the old or the new set,
 * whole; CRC, commit-mark and layout checks; migration by key; worn pages. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "cfg_store.h"
#include "fake_flash.h"

static const cfg_store_t s_st = {{4U, 5U}};

/* A parameter set distinct from the defaults and from the others. */
static void s_set(ctl_params_t *p, float kp, float lc_off)
{
    ctl_params_defaults(p);
    assert_int_equal(ctl_params_set(p, "force.kp", kp), PRM_OK);
    assert_int_equal(ctl_params_set(p, "cal.lc_l_offset", lc_off), PRM_OK);
    assert_int_equal(ctl_params_set(p, "cal.lc_r_gain", 2.8e-4f), PRM_OK);
}

static int s_same(const ctl_params_t *a, const ctl_params_t *b)
{
    return memcmp(a, b, sizeof *a) == 0;
}

static void test_empty_gives_defaults(void **state)
{
    (void)state;
    fake_flash_init();
    ctl_params_t p, d;
    cfg_info_t info;
    memset(&p, 0x5A, sizeof p);
    assert_int_equal(cfg_load(&s_st, &p, &info), CFG_DEFAULTS);
    ctl_params_defaults(&d);
    assert_true(s_same(&p, &d));
    assert_int_equal(info.live_slot, -1);
    assert_non_null(strstr(info.reason[0], "empty"));
}

static void test_save_load_alternates_slots(void **state)
{
    (void)state;
    fake_flash_init();
    ctl_params_t a, b, got;
    cfg_info_t info;
    s_set(&a, 71.0f, 32770.0f);
    s_set(&b, 72.0f, 32771.0f);
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_DEFAULTS);
    assert_int_equal(cfg_save(&s_st, &a, &info), CFG_OK);
    assert_int_equal(info.live_slot, 0);
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_OK);
    assert_true(s_same(&got, &a));
    assert_int_equal(info.seq, 1U);
    assert_int_equal(cfg_save(&s_st, &b, &info), CFG_OK);
    assert_int_equal(info.live_slot, 1);
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_OK);
    assert_true(s_same(&got, &b));
    assert_int_equal(info.seq, 2U);
    assert_int_equal(info.n_defaulted, 0);
    assert_int_equal(info.n_unknown, 0);
}

/* Power cut at every step of a save, from two starting points: a store
 * holding one record (old = A) and one holding two (old = B, with A in the
 * slot being overwritten). After the cut and a reboot the store must give
 * the old or the new set, whole; once the save completed, the new one. */
static void s_cut_sweep(int records_before)
{
    ctl_params_t a, b, c, old, got;
    cfg_info_t info;
    s_set(&a, 71.0f, 32770.0f);
    s_set(&b, 72.0f, 32771.0f);
    s_set(&c, 73.0f, 32772.0f);
    fake_flash_init();
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_DEFAULTS);
    assert_int_equal(cfg_save(&s_st, &a, &info), CFG_OK);
    old = a;
    if (records_before == 2) {
        assert_int_equal(cfg_save(&s_st, &b, &info), CFG_OK);
        old = b;
    }
    static uint8_t image[FAKE_FLASH_PAGES * HAL_FLASH_PAGE_SIZE];
    fake_flash_snapshot(image);
    const cfg_info_t info0 = info;

    /* Steps of one uninterrupted save: 1 erase + every parameter + header
     * (2 words) + commit mark. */
    const long before = fake_flash_steps();
    assert_int_equal(cfg_save(&s_st, &c, &info), CFG_OK);
    const long n_steps = fake_flash_steps() - before;
    assert_int_equal(n_steps, 1L + (long)CTL_P_COUNT + 3L);
    cfg_info_t done;
    assert_int_equal(cfg_load(&s_st, &got, &done), CFG_OK);
    assert_true(s_same(&got, &c)); /* the completed save gives the new set */

    int n_old = 0, n_new = 0;
    for (long cut = 1; cut <= n_steps; ++cut) {
        fake_flash_restore(image);
        info = info0;
        fake_flash_power_on();
        fake_flash_cut_at(cut);
        const cfg_status_t e = cfg_save(&s_st, &c, &info);
        assert_int_equal(e, CFG_E_FLASH);
        fake_flash_power_on(); /* reboot */
        cfg_info_t li;
        assert_int_equal(cfg_load(&s_st, &got, &li), CFG_OK);
        if (s_same(&got, &old)) {
            n_old++;
        } else if (s_same(&got, &c)) {
            n_new++;
        } else {
            fail_msg("cut at step %ld of %ld: neither the old nor the new set", cut, n_steps);
        }
    }
    printf("power cut at each of %ld steps (%d record(s) before): old set %d times, new %d\n",
           n_steps, records_before, n_old, n_new);
    /* Every interrupted save leaves the old set: the new record counts only
     * once its commit mark is complete, and the cut corrupts that step. */
    assert_int_equal(n_old, (int)n_steps);
}

static void test_power_cut_every_step(void **state)
{
    (void)state;
    s_cut_sweep(1);
    s_cut_sweep(2);
}

static void test_bit_flips_and_marks(void **state)
{
    (void)state;
    fake_flash_init();
    ctl_params_t a, b, got;
    cfg_info_t info;
    s_set(&a, 71.0f, 32770.0f);
    s_set(&b, 72.0f, 32771.0f);
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_DEFAULTS);
    assert_int_equal(cfg_save(&s_st, &a, &info), CFG_OK);
    assert_int_equal(cfg_save(&s_st, &b, &info), CFG_OK); /* live: slot 1 */
    /* One flipped bit in a value of the live record: CRC mismatch, the
     * older record is used. */
    fake_flash_flip(s_st.page[1], 8U * 2U + 5U, 3U);
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_OK);
    assert_true(s_same(&got, &a));
    assert_int_equal(info.live_slot, 0);
    assert_non_null(strstr(info.reason[1], "CRC"));
    /* A flipped bit in the other record's magic too: nothing valid left. */
    fake_flash_flip(s_st.page[0], 1U, 0U);
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_DEFAULTS);
    assert_non_null(strstr(info.reason[0], "not a configuration record"));
}

static void test_layouts_and_migration(void **state)
{
    (void)state;
    fake_flash_init();
    ctl_params_t got, d;
    cfg_info_t info;
    ctl_params_defaults(&d);
    uint32_t h[CTL_P_COUNT + 1];
    float v[CTL_P_COUNT + 1];
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        h[i] = cfg_key_hash(ctl_param_defs[i].key);
        v[i] = d.v[i];
    }
    v[CTL_P_FORCE_KP] = 75.0f;
    /* A newer layout is refused, whatever it holds. */
    assert_int_equal(cfg_write_record(&s_st, 0, CFG_LAYOUT_VERSION + 1U, 9U, h, v,
                                      (uint16_t)CTL_P_COUNT), CFG_OK);
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_DEFAULTS);
    assert_non_null(strstr(info.reason[0], "newer"));
    /* An older table: the last 10 keys missing, one key this firmware no
     * longer has. Loaded key by key, the missing ones at their defaults. */
    const uint16_t n_old = (uint16_t)(CTL_P_COUNT - 10);
    h[n_old] = cfg_key_hash("force.retired_key");
    v[n_old] = 1.0f;
    assert_int_equal(cfg_write_record(&s_st, 1, CFG_LAYOUT_VERSION, 3U, h, v,
                                      (uint16_t)(n_old + 1U)), CFG_OK);
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_OK);
    assert_int_equal(info.live_slot, 1);
    assert_int_equal(info.n_defaulted, 10);
    assert_int_equal(info.n_unknown, 1);
    assert_true(got.v[CTL_P_FORCE_KP] == 75.0f);
    for (int i = n_old; i < (int)CTL_P_COUNT; ++i) {
        assert_true(got.v[i] == d.v[i]);
    }
    /* A stored set that fails validation (Rt >= Rramp) is refused. */
    v[CTL_P_RAPID_RT] = 95.0f;
    assert_int_equal(cfg_write_record(&s_st, 1, CFG_LAYOUT_VERSION, 4U, h, v,
                                      (uint16_t)CTL_P_COUNT), CFG_OK);
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_DEFAULTS);
    assert_non_null(strstr(info.reason[1], "validation"));
}

static void test_worn_page_and_invalid_save(void **state)
{
    (void)state;
    fake_flash_init();
    ctl_params_t a, b, got;
    cfg_info_t info;
    s_set(&a, 71.0f, 32770.0f);
    s_set(&b, 72.0f, 32771.0f);
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_DEFAULTS);
    assert_int_equal(cfg_save(&s_st, &a, &info), CFG_OK);
    /* The slot the next save writes is worn out: the save fails loudly and
     * the live record stands. */
    fake_flash_wear(s_st.page[1], 1);
    assert_int_equal(cfg_save(&s_st, &b, &info), CFG_E_FLASH);
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_OK);
    assert_true(s_same(&got, &a));
    /* An invalid set is refused before anything is erased. */
    const long steps = fake_flash_steps();
    b.v[CTL_P_RAPID_RT] = 95.0f;
    assert_int_equal(cfg_save(&s_st, &b, &info), CFG_E_INVALID);
    assert_int_equal(fake_flash_steps(), steps);
}

static void test_crc_reference(void **state)
{
    (void)state;
    /* The standard check value of CRC-32/IEEE for "123456789". */
    assert_int_equal(cfg_crc32(0U, "123456789", 9U), 0xCBF43926U);
}

/* A record saved before can.node was in the table (every other key, in
 * table order) loads with the node at its default, 1, counted as one key
 * defaulted: a board updated to this firmware still answers at node 1. */
static void test_record_without_node_key(void **state)
{
    (void)state;
    fake_flash_init();
    ctl_params_t d, got;
    cfg_info_t info;
    ctl_params_defaults(&d);
    uint32_t h[CTL_P_COUNT];
    float v[CTL_P_COUNT];
    uint16_t n = 0U;
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        if (i != (int)CTL_P_CAN_NODE) {
            h[n] = cfg_key_hash(ctl_param_defs[i].key);
            v[n] = d.v[i];
            n++;
        }
    }
    assert_int_equal(cfg_write_record(&s_st, 0, CFG_LAYOUT_VERSION, 1U, h, v, n), CFG_OK);
    assert_int_equal(cfg_load(&s_st, &got, &info), CFG_OK);
    assert_true(got.v[CTL_P_CAN_NODE] == 1.0f);
    assert_int_equal(info.n_defaulted, 1);
    assert_int_equal(info.n_unknown, 0);
    /* A saved node comes back. */
    got.v[CTL_P_CAN_NODE] = 7.0f;
    assert_int_equal(cfg_save(&s_st, &got, &info), CFG_OK);
    assert_int_equal(cfg_load(&s_st, &d, &info), CFG_OK);
    assert_true(d.v[CTL_P_CAN_NODE] == 7.0f);
    assert_int_equal(info.n_defaulted, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc_reference),
        cmocka_unit_test(test_empty_gives_defaults),
        cmocka_unit_test(test_save_load_alternates_slots),
        cmocka_unit_test(test_power_cut_every_step),
        cmocka_unit_test(test_bit_flips_and_marks),
        cmocka_unit_test(test_layouts_and_migration),
        cmocka_unit_test(test_record_without_node_key),
        cmocka_unit_test(test_worn_page_and_invalid_save),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
