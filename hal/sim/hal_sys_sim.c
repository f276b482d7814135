/* host_sim's system HAL; see hal_sys_sim.h. */
#include "hal_sys_sim.h"

#include <string.h>

#include "hal_adc.h"
#include "hal_clock.h"
#include "hal_fault.h"
#include "hal_gpio.h"
#include "hal_irq.h"
#include "hal_wdg.h"

static hal_sys_sim_t s_sys;
static uint32_t s_cycles;

void hal_sys_sim_set_cycles(uint32_t cycles)
{
    s_cycles = cycles;
}

const hal_sys_sim_t *hal_sys_sim(void)
{
    return &s_sys;
}

void hal_sys_sim_reset(void)
{
    memset(&s_sys, 0, sizeof s_sys);
    s_cycles = 0U;
}

uint32_t hal_irq_off(void)
{
    return 0U;
}

void hal_irq_restore(uint32_t prev)
{
    (void)prev;
}

void hal_wdg_feed(void)
{
    s_sys.wdg_feeds++;
}

uint32_t hal_cycles_now(void)
{
    return s_cycles;
}

void hal_led(uint8_t on)
{
    s_sys.led = on;
}

void hal_adc_stop(void)
{
    s_sys.adc_stopped = 1U;
}

void hal_safe_state(void)
{
    s_sys.safe_states++;
}
