/* Quadrature encoder on TIM4 (encoder mode 3), the 16-bit hardware count
 * extended to 32 bits by the signed difference between reads. Reads must
 * come more often than every 32767 counts (the tick does: 5 kHz). */
#ifndef HAL_ENC_H
#define HAL_ENC_H

#include <stdint.h>

void hal_enc_init(void);
int32_t isr_hal_enc_read(void);

#endif
