/* hal/stm32g4/hal_flash_stm32g4.c against a register-level fake of the
 * STM32G474 flash controller (RM0440 3.3.5-3.3.7, 3.7): the KEYR unlock
 * sequence, page erase by PER/PNB/BKER/STRT, double-word programming with
 * PG, BSY, rc_w1 error flags, and the lock afterwards. The fake is here,
 * not in tests/fakes/fake_regs.c: this program links only the flash driver
 * (and the configuration store on top), so it supplies fake_mem and
 * fake_poll itself, the latter modelling the flash controller:
 *  - fake_flash_array is what the CPU reads and writes at 0x08000000; the
 *    cells are s_cells. A poll compares the two: a changed double word is
 *    a programming attempt, accepted only with PG set, the controller
 *    unlocked and the cells erased (else PGSERR / PROGERR), as the
 *    hardware would; the array then shows the cells again.
 *  - FLASH_SR's flags are rc_w1: the fake keeps the hardware's flags in
 *    s_sr and, at each poll, takes a value the CPU wrote over the one it
 *    last showed as a write of ones that clear; tests poll before they
 *    look (s_check_idle_locked).
 *  - knobs: BSY stuck, BSY for n polls, an error flag raised on the next
 *    operation (PROGERR, WRPERR, ...), keys ignored (stays locked).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "cfg_store.h"
#include "hal_flash.h"
#include "stm32g4_regs.h"

#define S_FLASH_BYTES (HAL_FLASH_PAGES * HAL_FLASH_PAGE_SIZE)

uint32_t fake_mem[FAKE_NPERIPH][FAKE_WORDS];
uint8_t fake_flash_array[S_FLASH_BYTES];
static uint8_t s_cells[S_FLASH_BYTES];

int isr_hal_flash_ecc_nmi(void);

typedef struct {
    int busy_stuck;       /* BSY never clears */
    int busy_polls;       /* polls an operation keeps BSY set */
    uint32_t raise;       /* SR flags the next operation fails with */
    int keys_ignored;     /* KEYR writes do not unlock */
    /* what the fake saw */
    int key_stage;        /* 1 after KEY1 */
    long polls, erases, programs, refused;
    uint32_t erase_pnb, erase_bker;
    int pending;          /* polls left of the running operation */
} fake_t;
static fake_t s_f;
static uint32_t s_sr;       /* the controller's flags */
static uint32_t s_sr_shown; /* what the fake last put in FLASH->SR */

static void s_sr_publish(void)
{
    FLASH->SR = s_sr;
    s_sr_shown = s_sr;
}

static void s_sr_set(uint32_t flags)
{
    s_sr |= flags;
    s_sr_publish();
}

static void s_fake_reset(void)
{
    memset(fake_mem, 0, sizeof fake_mem);
    memset(&s_f, 0, sizeof s_f);
    memset(s_cells, 0xFF, sizeof s_cells);
    memcpy(fake_flash_array, s_cells, sizeof s_cells);
    s_sr = 0U;
    s_sr_publish();
    FLASH->CR = FLASH_CR_LOCK;       /* reset value: locked (3.7.6) */
    FLASH->OPTR = FLASH_OPTR_DBANK;  /* factory option bytes: dual bank */
    FLASH->ACR = FLASH_ACR_ICEN | FLASH_ACR_DCEN | FLASH_ACR_PRFTEN | 4U;
}

static void s_keys(void)
{
    const uint32_t k = FLASH->KEYR;
    if (k == 0U) {
        return;
    }
    FLASH->KEYR = 0U; /* write-only: the fake consumes each write */
    if (s_f.keys_ignored) {
        return;
    }
    if (s_f.key_stage == 0 && k == FLASH_KEY1) {
        s_f.key_stage = 1;
    } else if (s_f.key_stage == 1 && k == FLASH_KEY2) {
        s_f.key_stage = 0;
        FLASH->CR &= ~FLASH_CR_LOCK;
    } else {
        s_f.key_stage = 0;
        s_f.keys_ignored = 1; /* a wrong sequence locks until reset */
    }
}

/* Programming attempts: every double word the CPU changed. */
static void s_program(void)
{
    if (memcmp(fake_flash_array, s_cells, sizeof s_cells) == 0) {
        return;
    }
    for (uint32_t a = 0U; a < S_FLASH_BYTES; a += 8U) {
        if (memcmp(&fake_flash_array[a], &s_cells[a], 8U) == 0) {
            continue;
        }
        uint64_t cell;
        memcpy(&cell, &s_cells[a], 8U);
        const uint32_t cr = FLASH->CR;
        if ((cr & FLASH_CR_PG) == 0U || (cr & FLASH_CR_LOCK) != 0U) {
            s_sr |= FLASH_SR_PGSERR;
            s_f.refused++;
        } else if (s_f.raise != 0U) {
            s_sr |= s_f.raise;
            s_f.raise = 0U;
            s_f.refused++;
        } else if (cell != UINT64_MAX) {
            s_sr |= FLASH_SR_PROGERR;
            s_f.refused++;
        } else {
            memcpy(&s_cells[a], &fake_flash_array[a], 8U);
            s_f.programs++;
        }
        memcpy(&fake_flash_array[a], &s_cells[a], 8U);
    }
}

static void s_erase(void)
{
    const uint32_t cr = FLASH->CR;
    FLASH->CR &= ~FLASH_CR_STRT; /* cleared with BSY (3.7.6) */
    if ((cr & FLASH_CR_LOCK) != 0U || (cr & FLASH_CR_PER) == 0U) {
        s_sr |= FLASH_SR_PGSERR;
        return;
    }
    if (s_f.raise != 0U) {
        s_sr |= s_f.raise;
        s_f.raise = 0U;
        return;
    }
    s_f.erase_pnb = (cr & FLASH_CR_PNB_Msk) >> FLASH_CR_PNB_Pos;
    s_f.erase_bker = (cr & FLASH_CR_BKER) != 0U;
    const uint32_t page = s_f.erase_pnb + (s_f.erase_bker ? 128U : 0U);
    memset(&s_cells[page * HAL_FLASH_PAGE_SIZE], 0xFF, HAL_FLASH_PAGE_SIZE);
    memcpy(&fake_flash_array[page * HAL_FLASH_PAGE_SIZE],
           &s_cells[page * HAL_FLASH_PAGE_SIZE], HAL_FLASH_PAGE_SIZE);
    s_f.erases++;
}

void fake_poll(void)
{
    s_f.polls++;
    const uint32_t written = FLASH->SR;
    if (written != s_sr_shown) {
        s_sr &= ~(written & (FLASH_SR_ERRORS | FLASH_SR_EOP)); /* rc_w1 */
    }
    s_keys();
    if (s_f.busy_stuck) {
        s_sr_set(FLASH_SR_BSY);
        return;
    }
    const int started = (FLASH->CR & FLASH_CR_STRT) != 0U ||
                        memcmp(fake_flash_array, s_cells, sizeof s_cells) != 0;
    if (started && s_f.pending == 0 && (s_sr & FLASH_SR_BSY) == 0U) {
        s_f.pending = s_f.busy_polls + 1;
    }
    if (s_f.pending > 0 && --s_f.pending > 0) {
        s_sr_set(FLASH_SR_BSY);
        return;
    }
    if ((FLASH->CR & FLASH_CR_STRT) != 0U) {
        s_erase();
    }
    s_program();
    s_sr &= ~FLASH_SR_BSY;
    s_sr_publish();
}

static int s_all_erased(uint32_t page)
{
    for (uint32_t i = 0U; i < HAL_FLASH_PAGE_SIZE; ++i) {
        if (s_cells[page * HAL_FLASH_PAGE_SIZE + i] != 0xFFU) {
            return 0;
        }
    }
    return 1;
}

/* After every operation, successful or not: locked, no operation bit
 * left, no error flag left. */
static void s_check_idle_locked(void)
{
    const long polls = s_f.polls;
    fake_poll(); /* let the fake apply the driver's last SR write */
    s_f.polls = polls;
    assert_true((FLASH->CR & FLASH_CR_LOCK) != 0U);
    assert_int_equal(FLASH->CR & (FLASH_CR_PG | FLASH_CR_PER | FLASH_CR_STRT |
                                  FLASH_CR_PNB_Msk | FLASH_CR_BKER), 0U);
    assert_int_equal(FLASH->SR & FLASH_SR_ERRORS, 0U);
}

static void test_erase_bank1_and_bank2(void **state)
{
    (void)state;
    s_fake_reset();
    memset(&s_cells[5U * HAL_FLASH_PAGE_SIZE], 0x00, 3U * HAL_FLASH_PAGE_SIZE);
    memcpy(fake_flash_array, s_cells, sizeof s_cells);
    assert_int_equal(hal_flash_erase_page(6U), 0);
    assert_int_equal(s_f.erase_pnb, 6U);
    assert_int_equal(s_f.erase_bker, 0U);
    assert_true(s_all_erased(6U));
    assert_false(s_all_erased(5U)); /* neighbours untouched */
    assert_false(s_all_erased(7U));
    s_check_idle_locked();
    /* Page 254 is bank 2's page 126 (RM0440 table 7). */
    assert_int_equal(hal_flash_erase_page(HAL_FLASH_CFG_PAGE0), 0);
    assert_int_equal(s_f.erase_pnb, 126U);
    assert_int_equal(s_f.erase_bker, 1U);
    assert_int_equal(s_f.erases, 2);
    s_check_idle_locked();
    /* The data cache is reset, not left off. */
    assert_true((FLASH->ACR & FLASH_ACR_DCEN) != 0U);
    assert_int_equal(FLASH->ACR & FLASH_ACR_DCRST, 0U);
}

static void test_program_read_and_no_reprogram(void **state)
{
    (void)state;
    s_fake_reset();
    const uint64_t w = 0x0123456789ABCDEFULL;
    assert_int_equal(hal_flash_program64(255U, 16U, w), 0);
    assert_int_equal(s_f.programs, 1);
    s_check_idle_locked();
    /* Little-endian in the cells, low word at the lower address. */
    const uint32_t a = 255U * HAL_FLASH_PAGE_SIZE + 16U;
    assert_int_equal(s_cells[a], 0xEFU);
    assert_int_equal(s_cells[a + 7U], 0x01U);
    uint64_t got = 0U;
    assert_int_equal(hal_flash_read(255U, 16U, &got, 8U), 0);
    assert_true(got == w);
    /* A programmed double word cannot be programmed again before an
     * erase: PROGERR, reported, cleared, the cell unchanged. */
    assert_int_equal(hal_flash_program64(255U, 16U, 0x1111111111111111ULL), -2);
    s_check_idle_locked();
    assert_int_equal(hal_flash_read(255U, 16U, &got, 8U), 0);
    assert_true(got == w);
}

static void test_busy_for_a_while_then_done(void **state)
{
    (void)state;
    s_fake_reset();
    s_f.busy_polls = 50;
    assert_int_equal(hal_flash_program64(254U, 0U, 42U), 0);
    assert_true(s_f.polls > 50);
    assert_int_equal(hal_flash_erase_page(254U), 0);
    assert_true(s_all_erased(254U));
    s_check_idle_locked();
}

static void test_busy_stuck_times_out(void **state)
{
    (void)state;
    s_fake_reset();
    s_f.busy_stuck = 1;
    s_sr_set(FLASH_SR_BSY);
    assert_int_equal(hal_flash_erase_page(254U), -3);
    assert_int_equal(s_f.erases, 0);
    assert_true((FLASH->CR & FLASH_CR_LOCK) != 0U);
    /* The controller recovers: the next operation works. */
    s_f.busy_stuck = 0;
    s_sr &= ~FLASH_SR_BSY;
    s_sr_publish();
    assert_int_equal(hal_flash_erase_page(254U), 0);
    s_check_idle_locked();
}

static void test_error_flags_reported_and_cleared(void **state)
{
    (void)state;
    const uint32_t flags[] = {FLASH_SR_PROGERR, FLASH_SR_WRPERR, FLASH_SR_PGAERR,
                              FLASH_SR_SIZERR, FLASH_SR_OPERR};
    for (size_t k = 0U; k < sizeof flags / sizeof flags[0]; ++k) {
        s_fake_reset();
        s_f.raise = flags[k];
        assert_int_equal(hal_flash_program64(254U, 8U, 7U), -2);
        s_check_idle_locked();
        assert_int_equal(s_f.programs, 0);
        s_f.raise = flags[k];
        memset(&s_cells[254U * HAL_FLASH_PAGE_SIZE], 0, 8U);
        memcpy(fake_flash_array, s_cells, sizeof s_cells);
        assert_int_equal(hal_flash_erase_page(254U), -2);
        s_check_idle_locked();
        assert_false(s_all_erased(254U));
    }
}

static void test_stale_errors_cleared_first(void **state)
{
    (void)state;
    s_fake_reset();
    s_sr_set(FLASH_SR_PGSERR | FLASH_SR_PROGERR | FLASH_SR_OPERR); /* from before */
    assert_int_equal(hal_flash_program64(254U, 0U, 5U), 0);
    s_check_idle_locked();
}

static void test_keys_refused_stays_locked(void **state)
{
    (void)state;
    s_fake_reset();
    s_f.keys_ignored = 1;
    assert_int_equal(hal_flash_erase_page(254U), -4);
    assert_int_equal(hal_flash_program64(254U, 0U, 5U), -4);
    assert_int_equal(s_f.erases + s_f.programs, 0);
    assert_true((FLASH->CR & FLASH_CR_LOCK) != 0U);
}

static void test_bad_arguments_touch_nothing(void **state)
{
    (void)state;
    s_fake_reset();
    uint8_t b[8];
    assert_int_equal(hal_flash_erase_page(HAL_FLASH_PAGES), -1);
    assert_int_equal(hal_flash_program64(254U, 4U, 0U), -1);
    assert_int_equal(hal_flash_program64(254U, HAL_FLASH_PAGE_SIZE, 0U), -1);
    assert_int_equal(hal_flash_program64(HAL_FLASH_PAGES, 0U, 0U), -1);
    assert_int_equal(hal_flash_read(254U, HAL_FLASH_PAGE_SIZE - 4U, b, 8U), -1);
    assert_int_equal(hal_flash_read(254U, 0xFFFFFFF8U, b, 16U), -1);
    assert_int_equal(s_f.polls, 0);
    assert_int_equal(FLASH->CR, FLASH_CR_LOCK);
}

static void test_single_bank_refused(void **state)
{
    (void)state;
    s_fake_reset();
    FLASH->OPTR = 0U; /* DBANK = 0: 4 KB pages, the page numbers mean others */
    assert_int_equal(hal_flash_erase_page(254U), -5);
    assert_int_equal(s_f.erases, 0);
    assert_true((FLASH->CR & FLASH_CR_LOCK) != 0U);
}

static void test_ecc_nmi_outside_a_read_is_not_ours(void **state)
{
    (void)state;
    s_fake_reset();
    FLASH->ECCR = 1UL << 31; /* ECCD: e.g. a code fetch: a real fault */
    assert_int_equal(isr_hal_flash_ecc_nmi(), 0);
    assert_true((FLASH->ECCR & (1UL << 31)) != 0U);
}

/* The configuration store on this driver: save twice, the slots alternate
 * between bank 2's last pages, and the newest set loads back exactly. */
static void test_cfg_store_on_the_driver(void **state)
{
    (void)state;
    s_fake_reset();
    const cfg_store_t st = {{HAL_FLASH_CFG_PAGE0, HAL_FLASH_CFG_PAGE1}};
    ctl_params_t p, got;
    cfg_info_t info;
    assert_int_equal(cfg_load(&st, &got, &info), CFG_DEFAULTS);
    ctl_params_defaults(&p);
    assert_int_equal(ctl_params_set(&p, "cal.lc_l_offset", 33001.5f), PRM_OK);
    assert_int_equal(cfg_save(&st, &p, &info), CFG_OK);
    assert_int_equal(ctl_params_set(&p, "cal.lc_r_gain", 2.9e-4f), PRM_OK);
    assert_int_equal(cfg_save(&st, &p, &info), CFG_OK);
    assert_int_equal(s_f.erases, 2);
    assert_int_equal(s_f.programs, 2L * (CTL_P_COUNT + 3));
    s_check_idle_locked();
    memset(&got, 0, sizeof got);
    assert_int_equal(cfg_load(&st, &got, &info), CFG_OK);
    assert_int_equal(info.live_slot, 1);
    assert_int_equal(info.seq, 2U);
    assert_memory_equal(&got, &p, sizeof p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_erase_bank1_and_bank2),
        cmocka_unit_test(test_program_read_and_no_reprogram),
        cmocka_unit_test(test_busy_for_a_while_then_done),
        cmocka_unit_test(test_busy_stuck_times_out),
        cmocka_unit_test(test_error_flags_reported_and_cleared),
        cmocka_unit_test(test_stale_errors_cleared_first),
        cmocka_unit_test(test_keys_refused_stays_locked),
        cmocka_unit_test(test_bad_arguments_touch_nothing),
        cmocka_unit_test(test_single_bank_refused),
        cmocka_unit_test(test_ecc_nmi_outside_a_read_is_not_ours),
        cmocka_unit_test(test_cfg_store_on_the_driver),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
