/* RAM flash with failure knobs; see fake_flash.h. */
#include "fake_flash.h"

#include <string.h>

static uint8_t s_mem[FAKE_FLASH_PAGES][HAL_FLASH_PAGE_SIZE];
static long s_cut_at = -1;
static long s_steps;
static int s_powered = 1;
static int s_worn[FAKE_FLASH_PAGES];
static uint64_t s_rng = 0x9E3779B97F4A7C15ULL;

static uint64_t s_rand(void)
{
    s_rng ^= s_rng << 13;
    s_rng ^= s_rng >> 7;
    s_rng ^= s_rng << 17;
    return s_rng;
}

void fake_flash_init(void)
{
    memset(s_mem, 0xFF, sizeof s_mem);
    memset(s_worn, 0, sizeof s_worn);
    s_cut_at = -1;
    s_steps = 0;
    s_powered = 1;
}

void fake_flash_cut_at(long step)
{
    s_cut_at = step < 0 ? -1 : s_steps + step;
}

void fake_flash_power_on(void)
{
    s_powered = 1;
    s_cut_at = -1;
}

long fake_flash_steps(void)
{
    return s_steps;
}

int fake_flash_powered(void)
{
    return s_powered;
}

void fake_flash_flip(uint32_t page, uint32_t offset, unsigned bit)
{
    s_mem[page][offset] ^= (uint8_t)(1U << bit);
}

void fake_flash_wear(uint32_t page, int worn)
{
    s_worn[page] = worn;
}

void fake_flash_snapshot(uint8_t *dst)
{
    memcpy(dst, s_mem, sizeof s_mem);
}

void fake_flash_restore(const uint8_t *src)
{
    memcpy(s_mem, src, sizeof s_mem);
}

/* Counts the step; returns 1 if power fails during it. */
static int s_step_cut(void)
{
    ++s_steps;
    if (s_cut_at >= 0 && s_steps == s_cut_at) {
        s_powered = 0;
        return 1;
    }
    return 0;
}

int hal_flash_erase_page(uint32_t page)
{
    if (page >= FAKE_FLASH_PAGES || !s_powered) {
        return -1;
    }
    if (s_step_cut()) {
        /* Interrupted erase: a random prefix is erased, the rest garbled. */
        const uint32_t n = (uint32_t)(s_rand() % HAL_FLASH_PAGE_SIZE);
        memset(s_mem[page], 0xFF, n);
        for (uint32_t i = n; i < HAL_FLASH_PAGE_SIZE; ++i) {
            s_mem[page][i] ^= (uint8_t)s_rand();
        }
        return -1;
    }
    if (s_worn[page]) {
        /* A worn page does not erase fully: some bits stay programmed. */
        for (uint32_t i = 0; i < HAL_FLASH_PAGE_SIZE; i += 97U) {
            s_mem[page][i] &= 0xFEU;
        }
        return -1;
    }
    memset(s_mem[page], 0xFF, HAL_FLASH_PAGE_SIZE);
    return 0;
}

int hal_flash_program64(uint32_t page, uint32_t offset, uint64_t dword)
{
    if (page >= FAKE_FLASH_PAGES || offset % 8U != 0U ||
        offset + 8U > HAL_FLASH_PAGE_SIZE || !s_powered) {
        return -1;
    }
    uint64_t cur;
    memcpy(&cur, &s_mem[page][offset], 8U);
    if (s_step_cut()) {
        /* Interrupted programming clears a random subset of the bits the
         * word was to clear (programming can only turn 1s into 0s). */
        const uint64_t partial = cur & (dword | s_rand());
        memcpy(&s_mem[page][offset], &partial, 8U);
        return -1;
    }
    if (cur != UINT64_MAX || s_worn[page]) {
        return -2; /* programming a word that is not erased (RM0440 PROGERR) */
    }
    memcpy(&s_mem[page][offset], &dword, 8U);
    return 0;
}

int hal_flash_read(uint32_t page, uint32_t offset, void *dst, uint32_t len)
{
    if (page >= FAKE_FLASH_PAGES || offset + len > HAL_FLASH_PAGE_SIZE) {
        return -1;
    }
    memcpy(dst, &s_mem[page][offset], len);
    return 0;
}
