/* Safe state and fault record. The record lives in RAM that start-up does
 * not clear (.noinit), so the next boot can report why the last one ended. */
#ifndef HAL_FAULT_H
#define HAL_FAULT_H

#include <stdint.h>

#define HAL_FAULT_MAGIC 0x5AFE0F17UL

typedef struct {
    uint32_t magic;   /* HAL_FAULT_MAGIC when valid */
    uint32_t count;   /* faults since the record was last cleared */
    uint32_t pc, lr, psr;
    uint32_t cfsr, hfsr, mmfar, bfar;
} hal_fault_record_t;

/* Heaters off: DAC codes 0, amplifier enable low. Touches only the DAC and
 * GPIO registers, needs no clock set-up beyond their enables. */
void hal_safe_state(void);

/* Called by the HardFault handler with the stacked exception frame. */
void hal_fault_record(const uint32_t *frame);

/* The record left by the last boot (or NULL), and its erasure. */
const hal_fault_record_t *hal_fault_last(void);
void hal_fault_clear(void);

#endif
