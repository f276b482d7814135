/* Firmware main (reference board, docs/firmware.md): bring-up, then the
 * board service (firmware/service/svc_loop.h, the same code host_sim's
 * virtual board runs) once per pass, and the watchdog. Heaters stay safe
 * (DAC 0, enable low) from reset until the laptop arms the board.
 *
 * Configuration (firmware/config/cfg_store.h, docs/calibration.md): boot
 * loads the newest valid record from the two flash pages; with none the
 * board runs the compiled defaults, sets SUP_LINK_UNCAL (arming refused,
 * limits bit 7 in telemetry) until a calibrated set is saved. The previous
 * boot's hard-fault record is printed nowhere: the supervisor latches
 * HARDFAULT (heartbeat fault 17) from the boot flags. */
#include <string.h>

#include "app_tick.h"
#include "cfg_store.h"
#include "ctl_params.h"
#include "hal_adc.h"
#include "hal_can.h"
#include "hal_clock.h"
#include "hal_dac.h"
#include "hal_enc.h"
#include "hal_fault.h"
#include "hal_flash.h"
#include "hal_gpio.h"
#include "hal_irq.h"
#include "hal_wdg.h"
#include "svc_loop.h"

#define APP_WDG_MS 50U
#define APP_CAN_MODE HAL_CAN_FD_1M_5M

static ctl_params_t s_params;
static svc_t s_svc;          /* the board service's state (64 kB capture buffer in it) */

int main(void)
{
    hal_safe_state();
    (void)hal_clock_init(); /* on failure: HSI16, slow but safe */
    hal_gpio_init();
    hal_dac_init();
    hal_enc_init();
    hal_cycles_init();
    /* The stored configuration, or the defaults and UNCAL (cfg_load has
     * validated a loaded set the way app_init will). */
    svc_boot_t boot;
    memset(&boot, 0, sizeof boot);
    boot.can_mode = APP_CAN_MODE;
    boot.params = &s_params;
    boot.store.page[0] = HAL_FLASH_CFG_PAGE0;
    boot.store.page[1] = HAL_FLASH_CFG_PAGE1;
    boot.uncal = (uint8_t)(cfg_load(&boot.store, &s_params, &boot.info) != CFG_OK);
    int bad = -1;
    const uint32_t cause = hal_reset_cause();
    const hal_fault_record_t *fr = hal_fault_last();
    const uint8_t flags = (uint8_t)(((cause & HAL_RESET_WDG) != 0U ? SUP_BOOT_WDG : 0U) |
                                    (fr != NULL ? SUP_BOOT_HARDFAULT : 0U));
    prm_err_t init = app_init(&s_params, flags, &bad);
    if (init != PRM_OK && boot.uncal == 0U) {
        ctl_params_defaults(&s_params); /* a stored set this build refuses */
        boot.uncal = 1U;
        init = app_init(&s_params, flags, &bad);
    }
    if (init != PRM_OK) {
        for (;;) {
            hal_safe_state(); /* defaults must compile; the watchdog is off */
        }
    }
    hal_fault_clear(); /* reported through the boot flags (HARDFAULT) */
    boot.rate_hz = (uint32_t)s_params.v[CTL_P_RATE];
    /* The node id is the loaded set's can.node (default 1; a SET of it
     * takes effect here, at the next boot: docs/protocol.md "Boards on a
     * bus"); app_init has range-checked it (0..SMA_NODE_MAX). */
    boot.node = (uint8_t)s_params.v[CTL_P_CAN_NODE];
    /* Every frame for this node (any function: unknown ones are refused and
     * counted, not dropped unseen by the filter) and the broadcast id. */
    const uint16_t filt[2] = {boot.node, SMA_BCAST_ID};
    static const uint16_t mask[2] = {SMA_NODE_MAX, 0x7FFU};
    (void)hal_can_init(APP_CAN_MODE, filt, mask, 2U);
    (void)hal_wdg_init(APP_WDG_MS);
    if (hal_adc_init(boot.rate_hz) != HAL_ADC_OK) {
        for (;;) {
            hal_safe_state(); /* no ticks: the watchdog resets us */
        }
    }
    g_app.isr_period_cycles = HAL_SYSCLK_HZ / boot.rate_hz;
    svc_init(&s_svc, &boot);
    hal_adc_start();
    for (;;) {
        hal_wdg_feed();
        svc_poll(&s_svc);
    }
}
