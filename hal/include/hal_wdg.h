/* Independent watchdog (LSI 32 kHz): started once, never stopped. */
#ifndef HAL_WDG_H
#define HAL_WDG_H

#include <stdint.h>

/* Start with a timeout of about timeout_ms (1..512 ms at prescaler /16).
 * Returns 0, or -1 if the register update never completed. */
int hal_wdg_init(uint32_t timeout_ms);
void hal_wdg_feed(void);

#endif
