/* Safe state and the hard-fault record. */
#include "hal_fault.h"

#include "board.h"
#include "stm32g4_regs.h"

#ifdef SMA_HAL_FAKE
static hal_fault_record_t s_record; /* host tests: plain RAM */
#else
/* Not zeroed by start-up (linker script .noinit), survives a reset. */
__attribute__((section(".noinit"))) static hal_fault_record_t s_record;
#endif

void hal_safe_state(void)
{
    /* Amplifier enable low first (GPIOB clock on, latch low, output). */
    RCC->AHB2ENR |= RCC_AHB2ENR_GPIOBEN | RCC_AHB2ENR_DAC1EN;
    GPIOB->BSRR = 1UL << (BOARD_AMP_EN_PIN + 16U);
    GPIOB->MODER = (GPIOB->MODER & ~(3UL << (2U * BOARD_AMP_EN_PIN))) |
                   (1UL << (2U * BOARD_AMP_EN_PIN));
    DAC1->DHR12RD = 0U;
}

void hal_fault_record(const uint32_t *frame)
{
    hal_safe_state();
    const uint32_t n = (s_record.magic == HAL_FAULT_MAGIC) ? s_record.count + 1U : 1U;
    /* Exception frame: r0 r1 r2 r3 r12 lr pc xpsr (ARMv7-M ARM B1.5.6). */
    s_record.lr = frame[5];
    s_record.pc = frame[6];
    s_record.psr = frame[7];
    s_record.cfsr = SCB->CFSR;
    s_record.hfsr = SCB->HFSR;
    s_record.mmfar = SCB->MMFAR;
    s_record.bfar = SCB->BFAR;
    s_record.count = n;
    s_record.magic = HAL_FAULT_MAGIC;
}

const hal_fault_record_t *hal_fault_last(void)
{
    return (s_record.magic == HAL_FAULT_MAGIC) ? &s_record : NULL;
}

void hal_fault_clear(void)
{
    s_record.magic = 0U;
    s_record.count = 0U;
}
