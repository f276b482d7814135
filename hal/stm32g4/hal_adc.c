/* ADC1/ADC2 injected sequences triggered by TIM2 TRGO, 16x hardware
 * oversampling (RM0440 21.4: 21.4.6 deep power-down and regulator, 21.4.8
 * calibration, 21.4.9 enable, 21.4.21 injected channels, 21.4.31
 * oversampler; 29.4.3 TIMx_CR2 MMS). */
#include "hal_adc.h"

#include "board.h"
#include "hal_clock.h"
#include "hal_isr_stm32g4.h"
#include "stm32g4_regs.h"

#define S_TIMEOUT 200000UL
/* JEXTSEL event 2 = TIM2_TRGO for ADC1/ADC2 injected (RM0440 table 164). */
#define S_JEXTSEL_TIM2_TRGO 2UL
/* SMP 011 = 24.5 ADC clock cycles of sampling (RM0440 21.7.6). */
#define S_SMP 3UL

static int s_wait(volatile uint32_t *reg, uint32_t mask, uint32_t want)
{
    for (uint32_t n = 0; n < S_TIMEOUT; ++n) {
        SMA_HAL_POLL(); /* host tests: the fake hardware moves on */
        if ((*reg & mask) == want) {
            return 0;
        }
    }
    return -1;
}

static hal_adc_err_t s_adc_up(adc_regs_t *a, uint32_t ch1, uint32_t ch2)
{
    a->CR &= ~ADC_CR_DEEPPWD;
    a->CR |= ADC_CR_ADVREGEN;
    /* tADCVREG_STUP 20 us (datasheet): ~4000 loop turns at 170 MHz. */
    for (volatile uint32_t d = 0; d < 4000U; ++d) {
    }
    a->CR &= ~ADC_CR_ADCALDIF_SINGLE;
    a->CR |= ADC_CR_ADCAL;
    if (s_wait(&a->CR, ADC_CR_ADCAL, 0U) != 0) {
        return HAL_ADC_TIMEOUT;
    }
    a->SMPR1 = (S_SMP << (3U * ch1)) | (S_SMP << (3U * ch2));
    /* 12-bit resolution, right aligned, injected queue disabled. */
    a->CFGR = ADC_CFGR_JQDIS;
    /* Injected oversampling 16x (OVSR 011), no shift: 16 x 12 bits = 16 bits. */
    a->CFGR2 = ADC_CFGR2_JOVSE | (3UL << ADC_CFGR2_OVSR_Pos) | (0UL << ADC_CFGR2_OVSS_Pos);
    a->ISR = ADC_ISR_ADRDY; /* write 1 to clear */
    a->CR |= ADC_CR_ADEN;
    if (s_wait(&a->ISR, ADC_ISR_ADRDY, ADC_ISR_ADRDY) != 0) {
        return HAL_ADC_TIMEOUT;
    }
    /* Two injected conversions on a rising TIM2 TRGO. */
    a->JSQR = (1UL << ADC_JSQR_JL_Pos) | (S_JEXTSEL_TIM2_TRGO << ADC_JSQR_JEXTSEL_Pos) |
              (1UL << ADC_JSQR_JEXTEN_Pos) | (ch1 << ADC_JSQR_JSQ1_Pos) |
              (ch2 << ADC_JSQR_JSQ2_Pos);
    a->ISR = ADC_ISR_JEOC | ADC_ISR_JEOS;
    a->CR |= ADC_CR_JADSTART; /* armed: converts on each trigger */
    return HAL_ADC_OK;
}

hal_adc_err_t hal_adc_init(uint32_t rate_hz)
{
    if (rate_hz < 100U || rate_hz > 50000U) {
        return HAL_ADC_BAD_RATE;
    }
    RCC->AHB2ENR |= RCC_AHB2ENR_ADC12EN | RCC_AHB2ENR_GPIOAEN;
    RCC->APB1ENR1 |= RCC_APB1ENR1_TIM2EN;
    GPIOA->MODER |= (3UL << (2U * BOARD_LC_L_PIN)) | (3UL << (2U * BOARD_V_L_PIN)) |
                    (3UL << (2U * BOARD_LC_R_PIN)) | (3UL << (2U * BOARD_V_R_PIN));
    /* ADC clock HCLK/4 = 42.5 MHz (synchronous, CKMODE 11; max 60 MHz). */
    ADC12_COMMON->CCR = (ADC12_COMMON->CCR & ~(3UL << ADC_CCR_CKMODE_Pos)) |
                        (3UL << ADC_CCR_CKMODE_Pos);
    hal_adc_err_t e = s_adc_up(ADC1, BOARD_ADC_CH_LC_L, BOARD_ADC_CH_V_L);
    if (e == HAL_ADC_OK) {
        e = s_adc_up(ADC2, BOARD_ADC_CH_LC_R, BOARD_ADC_CH_V_R);
    }
    if (e != HAL_ADC_OK) {
        return e;
    }
    ADC1->IER = ADC_IER_JEOSIE; /* the tick interrupt: ADC1 end of sequence */
    /* TIM2 (32 bits, 170 MHz): update every 1 / rate_hz -> TRGO. */
    TIM2->CR1 = TIM_CR1_URS;
    TIM2->PSC = 0U;
    TIM2->ARR = (uint32_t)(HAL_SYSCLK_HZ / rate_hz) - 1U;
    TIM2->CR2 = TIM_CR2_MMS_UPDATE;
    TIM2->EGR = TIM_EGR_UG;
    /* Highest priority (0) for the tick, then enable it in the NVIC. */
    NVIC->IPR[IRQN_ADC1_2] = 0U;
    NVIC->ISER[IRQN_ADC1_2 / 32U] = 1UL << (IRQN_ADC1_2 % 32U);
    return HAL_ADC_OK;
}

void hal_adc_start(void)
{
    TIM2->CNT = 0U;
    TIM2->CR1 |= TIM_CR1_CEN;
}

void hal_adc_stop(void)
{
    TIM2->CR1 &= ~TIM_CR1_CEN;
}

uint8_t isr_hal_adc_read(uint16_t lc_code[2], uint16_t v_code[2])
{
    return isr_hal_adc_read_inline(lc_code, v_code); /* hal_isr_stm32g4.h */
}
