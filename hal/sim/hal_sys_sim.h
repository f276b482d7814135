/* The rest of the HAL the board service uses, for host_sim (hal/sim):
 * interrupt masking (one thread: nothing to mask), the watchdog (fed
 * passes counted), the cycle counter (simulated time, set by host_sim each
 * tick), the LED, the tick's stop and the safe state (recorded, so that a
 * test can see the main loop's watch act). */
#ifndef HAL_SYS_SIM_H
#define HAL_SYS_SIM_H

#include <stdint.h>

/* The core clock's cycle count (HAL_SYSCLK_HZ) at this point of the run. */
void hal_sys_sim_set_cycles(uint32_t cycles);

typedef struct {
    uint32_t wdg_feeds;   /* hal_wdg_feed calls */
    uint8_t led;
    uint8_t adc_stopped;  /* hal_adc_stop was called */
    uint32_t safe_states; /* hal_safe_state calls */
} hal_sys_sim_t;

const hal_sys_sim_t *hal_sys_sim(void);
void hal_sys_sim_reset(void);

#endif
