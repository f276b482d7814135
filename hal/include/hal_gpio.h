/* Board discrete I/O: amplifier enable (low = safe), status LED, limit
 * switches and e-stop. Pin map in docs/firmware.md. */
#ifndef HAL_GPIO_H
#define HAL_GPIO_H

#include <stdint.h>

/* Configure every board pin; the amplifier enable is driven low first. */
void hal_gpio_init(void);
void isr_hal_amp_enable(uint8_t on);
uint8_t hal_amp_enabled(void);
void hal_led(uint8_t on);

/* The same bits as the supervisor's SUP_DIN_* (sup_supervisor.h), so the
 * board's handler passes them on as they are (app_isr_stm32.c asserts it). */
#define HAL_IN_ESTOP 0x01U   /* e-stop pressed (or its loop open) */
#define HAL_IN_LIMIT_LO 0x02U
#define HAL_IN_LIMIT_HI 0x04U
/* Active inputs (1 = switch hit / e-stop active), debounced by the caller. */
uint8_t isr_hal_inputs(void);

#endif
