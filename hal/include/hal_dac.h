/* DAC1 channels 1 (left heater) and 2 (right), 12 bits, 0.8 A full scale
 * through the transconductance amplifiers. */
#ifndef HAL_DAC_H
#define HAL_DAC_H

#include <stdint.h>

void hal_dac_init(void);    /* both channels enabled at code 0 */
/* Both channels in one register write (DHR12RD); codes clamp to 4095. */
void isr_hal_dac_write(uint16_t left, uint16_t right);

#endif
