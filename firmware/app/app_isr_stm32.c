/* The control interrupt on the STM32G474: ADC1/2 injected end of sequence,
 * at the control rate. Reads the samples and discrete inputs, runs the
 * tick, writes the DAC and the amplifier enable in the same tick, measures
 * itself with the DWT cycle counter (last and maximum, in telemetry). The
 * register accesses are the drivers' own bodies, inline
 * (hal/stm32g4/hal_isr_stm32g4.h); the encoder read stays a call. */
#include "app_tick.h"
#include "hal_enc.h"
#include "hal_isr_stm32g4.h"

_Static_assert((HAL_IN_ESTOP == SUP_DIN_ESTOP) && (HAL_IN_LIMIT_LO == SUP_DIN_LIMIT_LO) &&
                   (HAL_IN_LIMIT_HI == SUP_DIN_LIMIT_HI),
               "raw.din takes the HAL's input bits as they are");

void ADC1_2_IRQHandler(void);

void ADC1_2_IRQHandler(void)
{
    const uint32_t t0 = isr_hal_cycles_inline();
    ctl_raw_t raw;
    const uint8_t fresh = isr_hal_adc_read_inline(raw.lc_code, raw.v_code);
    raw.enc_count = isr_hal_enc_read();
    /* The HAL's input bits are the supervisor's (hal_gpio.h). */
    raw.din = isr_hal_inputs_inline();
    /* Overrun: the previous tick used more than its period. */
    raw.status = (uint8_t)(((g_app.cycles_last > g_app.isr_period_cycles) ? SUP_ST_ISR_OVERRUN : 0U) |
                           (fresh != 0U ? 0U : SUP_ST_ADC_STALE));
    raw.vsup_code = 0U; /* supply sense not fitted on the reference shield */
    ctl_out_t out;
    isr_app_tick(&raw, &out);
    isr_hal_dac_write_inline(out.dac_code[0], out.dac_code[1]);
    isr_hal_amp_enable_inline(out.amp_enable);
    const uint32_t dt = isr_hal_cycles_inline() - t0;
    g_app.cycles_last = dt;
    if (dt > g_app.cycles_max) {
        g_app.cycles_max = dt;
    }
}
