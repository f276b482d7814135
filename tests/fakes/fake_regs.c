/* Register fakes; see fake_regs.h. Register offsets and bits from the same
 * RM0440 facts as hal/stm32g4/stm32g4_regs.h. */
#include "fake_regs.h"

#include <string.h>

uint32_t fake_mem[FAKE_NPERIPH][FAKE_WORDS];
fake_knobs_t fake_knobs;
uint32_t fake_primask;

#define W(p, off) fake_mem[(p)][(off) / 4U]

void fake_reset(void)
{
    memset(fake_mem, 0, sizeof fake_mem);
    memset(&fake_knobs, 0, sizeof fake_knobs);
    W(FAKE_RCC, 0x00) = (1UL << 8) | (1UL << 10); /* HSION, HSIRDY */
    W(FAKE_RCC, 0x08) = 1UL | (1UL << 2);          /* SW = SWS = HSI16 */
    W(FAKE_RCC, 0x94) = (1UL << 26);               /* CSR: PINRSTF */
    W(FAKE_PWR, 0x80) = 1UL << 8;                  /* CR5: R1MODE = 1 */
    W(FAKE_FLASH, 0x00) = 0U;
    W(FAKE_ADC1, 0x08) = 1UL << 29;                /* CR: DEEPPWD */
    W(FAKE_ADC2, 0x08) = 1UL << 29;
    W(FAKE_FDCAN1, 0x18) = 1UL;                    /* CCCR: INIT */
    W(FAKE_IWDG, 0x0C) = 0U;
    fake_mem[FAKE_GPIOA][0] = 0xABFFFFFFUL;        /* MODER reset values */
    fake_mem[FAKE_GPIOB][0] = 0xFFFFFEBFUL;
    fake_mem[FAKE_GPIOC][0] = 0xFFFFFFFFUL;
}

void fake_poll(void)
{
    fake_knobs.polls++;
    uint32_t *cr = &W(FAKE_RCC, 0x00);
    if ((*cr & (1UL << 16)) != 0U && fake_knobs.hse_stuck == 0U) {
        *cr |= 1UL << 17;
    } else if ((*cr & (1UL << 16)) == 0U) {
        *cr &= ~(1UL << 17);
    }
    if ((*cr & (1UL << 24)) != 0U && fake_knobs.pll_stuck == 0U) {
        *cr |= 1UL << 25;
    } else if ((*cr & (1UL << 24)) == 0U) {
        *cr &= ~(1UL << 25);
    }
    uint32_t *cfgr = &W(FAKE_RCC, 0x08);
    const uint32_t sw = *cfgr & 3U;
    if (sw == 3U && !fake_knobs.sw_seen) {
        fake_knobs.sw_seen = 1;
        fake_knobs.latency_at_switch = W(FAKE_FLASH, 0x00) & 0xFU;
        fake_knobs.hpre_at_switch = (*cfgr >> 4) & 0xFU;
        fake_knobs.r1mode_at_switch = (W(FAKE_PWR, 0x80) >> 8) & 1U;
    }
    *cfgr = (*cfgr & ~(3UL << 2)) | (sw << 2);
    for (unsigned a = FAKE_ADC1; a <= FAKE_ADC2; ++a) {
        uint32_t *acr = &fake_mem[a][0x08 / 4U];
        if ((*acr & (1UL << 31)) != 0U && fake_knobs.adc_cal_stuck == 0U) {
            *acr &= ~(1UL << 31);
        }
        if ((*acr & 1UL) != 0U) {
            fake_mem[a][0] |= 1UL; /* ADRDY */
        }
    }
    fake_knobs.iwdg_kr_at_poll = W(FAKE_IWDG, 0x00);
    W(FAKE_IWDG, 0x0C) = fake_knobs.iwdg_stuck ? 7U : 0U;
    if (fake_knobs.fdcan_stuck) {
        W(FAKE_FDCAN1, 0x18) |= 1U; /* stays in INIT: never joins the bus */
    }
}

void fake_gpio_apply(unsigned port)
{
    uint32_t *g = fake_mem[port];
    const uint32_t bsrr = g[0x18 / 4U];
    g[0x14 / 4U] = (g[0x14 / 4U] | (bsrr & 0xFFFFU)) & ~(bsrr >> 16);
    g[0x18 / 4U] = 0U;
}
