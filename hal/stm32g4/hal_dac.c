/* DAC1 driver (RM0440 22). */
#include "hal_dac.h"

#include "board.h"
#include "hal_isr_stm32g4.h"
#include "stm32g4_regs.h"

void hal_dac_init(void)
{
    RCC->AHB2ENR |= RCC_AHB2ENR_DAC1EN | RCC_AHB2ENR_GPIOAEN;
    GPIOA->MODER |= (3UL << (2U * BOARD_DAC1_PIN)) | (3UL << (2U * BOARD_DAC2_PIN));
    DAC1->DHR12RD = 0U;
    /* Normal mode, buffer on (MODEx = 000); HFSEL for AHB > 160 MHz. */
    DAC1->MCR = DAC_MCR_HFSEL_160;
    DAC1->CR = DAC_CR_EN1 | DAC_CR_EN2; /* no trigger: DOR follows DHR */
}

void isr_hal_dac_write(uint16_t left, uint16_t right)
{
    isr_hal_dac_write_inline(left, right); /* hal_isr_stm32g4.h */
}
