/* Independent watchdog (RM0440 41.3.2 configuration sequence). */
#include "hal_wdg.h"

#include "stm32g4_regs.h"

int hal_wdg_init(uint32_t timeout_ms)
{
    /* LSI 32 kHz / 16 (PR = 010) = 2 kHz: RLR = 2 * ms, at most 4095. */
    uint32_t rl = timeout_ms * 2U;
    if (rl < 1U) {
        rl = 1U;
    }
    if (rl > 4095U) {
        rl = 4095U;
    }
    IWDG->KR = IWDG_KEY_START;  /* also starts the LSI */
    IWDG->KR = IWDG_KEY_UNLOCK;
    IWDG->PR = 2U;
    IWDG->RLR = rl;
    for (uint32_t n = 0; n < 100000UL; ++n) {
        SMA_HAL_POLL();
        if ((IWDG->SR & 7U) == 0U) {
            IWDG->KR = IWDG_KEY_RELOAD;
            return 0;
        }
    }
    IWDG->KR = IWDG_KEY_RELOAD;
    return -1;
}

void hal_wdg_feed(void)
{
    IWDG->KR = IWDG_KEY_RELOAD;
}
