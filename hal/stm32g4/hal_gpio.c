/* GPIO driver (RM0440 9.4); pin map in board.h. */
#include "hal_gpio.h"

#include "board.h"
#include "hal_isr_stm32g4.h"
#include "stm32g4_regs.h"

static void s_mode(gpio_regs_t *g, uint32_t pin, uint32_t mode)
{
    g->MODER = (g->MODER & ~(3UL << (2U * pin))) | (mode << (2U * pin));
}

static void s_pull(gpio_regs_t *g, uint32_t pin, uint32_t pupd)
{
    g->PUPDR = (g->PUPDR & ~(3UL << (2U * pin))) | (pupd << (2U * pin));
}

void hal_gpio_init(void)
{
    RCC->AHB2ENR |= RCC_AHB2ENR_GPIOAEN | RCC_AHB2ENR_GPIOBEN | RCC_AHB2ENR_GPIOCEN;
    /* Amplifier enable: output latch low before the pin becomes an output,
     * and a pull-down so the pin is low while it floats at reset too. */
    GPIOB->BSRR = 1UL << (BOARD_AMP_EN_PIN + 16U);
    s_pull(GPIOB, BOARD_AMP_EN_PIN, 2U);
    s_mode(GPIOB, BOARD_AMP_EN_PIN, 1U);
    GPIOB->BSRR = 1UL << (BOARD_LED_PIN + 16U);
    s_mode(GPIOB, BOARD_LED_PIN, 1U);
    s_pull(GPIOC, BOARD_LIM_LO_PIN, 1U);
    s_pull(GPIOC, BOARD_LIM_HI_PIN, 1U);
    s_pull(GPIOC, BOARD_ESTOP_PIN, 1U);
    s_mode(GPIOC, BOARD_LIM_LO_PIN, 0U);
    s_mode(GPIOC, BOARD_LIM_HI_PIN, 0U);
    s_mode(GPIOC, BOARD_ESTOP_PIN, 0U);
}

void isr_hal_amp_enable(uint8_t on)
{
    isr_hal_amp_enable_inline(on); /* hal_isr_stm32g4.h */
}

uint8_t hal_amp_enabled(void)
{
    return (uint8_t)((GPIOB->ODR >> BOARD_AMP_EN_PIN) & 1U);
}

void hal_led(uint8_t on)
{
    GPIOB->BSRR = (on != 0U) ? (1UL << BOARD_LED_PIN) : (1UL << (BOARD_LED_PIN + 16U));
}

uint8_t isr_hal_inputs(void)
{
    return isr_hal_inputs_inline(); /* hal_isr_stm32g4.h */
}
