/* Interrupt masking for the main loop's few sections that the control
 * interrupt must not split: the replay stream's keyframe, a copy of the
 * core's state between two ticks (firmware/app/main.c). A section is a
 * few hundred cycles at most; the ADC conversions stay on their timer, so
 * a tick that falls into one starts late by that much, nothing is lost. */
#ifndef HAL_IRQ_H
#define HAL_IRQ_H

#include <stdint.h>

/* Mask every maskable interrupt; returns the previous mask (nesting). */
uint32_t hal_irq_off(void);
/* Back to the mask hal_irq_off returned. */
void hal_irq_restore(uint32_t prev);

#endif
