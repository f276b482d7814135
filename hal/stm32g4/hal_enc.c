/* Encoder on TIM4 in encoder mode 3 (RM0440 29.3.22), 16 -> 32 bits. */
#include "hal_enc.h"

#include "board.h"
#include "stm32g4_regs.h"

/* The extended count, unsigned: wraps like the hardware, no UB. Its low 16
 * bits are the counter's last reading (both start at 0 and the count moves
 * by the counter's differences mod 2^16), so it is the driver's only state:
 * one load and one store a tick. */
static uint32_t s_count;

void hal_enc_init(void)
{
    RCC->APB1ENR1 |= RCC_APB1ENR1_TIM4EN;
    RCC->AHB2ENR |= RCC_AHB2ENR_GPIOBEN;
    gpio_regs_t *g = GPIOB;
    g->MODER = (g->MODER & ~((3UL << (2U * BOARD_ENC_A_PIN)) | (3UL << (2U * BOARD_ENC_B_PIN)))) |
               (2UL << (2U * BOARD_ENC_A_PIN)) | (2UL << (2U * BOARD_ENC_B_PIN));
    g->AFR[0] = (g->AFR[0] & ~((0xFUL << (4U * BOARD_ENC_A_PIN)) | (0xFUL << (4U * BOARD_ENC_B_PIN)))) |
                (BOARD_ENC_AF << (4U * BOARD_ENC_A_PIN)) | (BOARD_ENC_AF << (4U * BOARD_ENC_B_PIN));
    TIM4->CR1 = 0U;
    TIM4->SMCR = TIM_SMCR_SMS_ENC3;
    /* CC1S = CC2S = 01 (TI1, TI2 inputs), input filter 0011 (fCK_INT N=8). */
    TIM4->CCMR1 = (1UL << 0) | (3UL << 4) | (1UL << 8) | (3UL << 12);
    TIM4->CCER = 0U; /* both non-inverted */
    TIM4->ARR = 0xFFFFU;
    TIM4->CNT = 0U;
    TIM4->CR1 = TIM_CR1_CEN;
    s_count = 0U;
}

int32_t isr_hal_enc_read(void)
{
    const uint16_t now = (uint16_t)TIM4->CNT;
    /* Signed 16-bit difference from the last reading (the count's low
     * half): the shortest way round the wrap, sign-extended mod 2^32. */
    const uint16_t d = (uint16_t)(now - (uint16_t)s_count);
    const uint32_t delta = (d >= 0x8000U) ? ((uint32_t)d | 0xFFFF0000U) : (uint32_t)d;
    s_count += delta;
    /* Two's-complement reinterpretation without an implementation-defined
     * conversion: values above INT32_MAX map to negatives. */
    return (s_count <= 0x7FFFFFFFUL) ? (int32_t)s_count
                                      : -(int32_t)(~s_count) - 1;
}
