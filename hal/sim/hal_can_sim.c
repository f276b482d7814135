/* host_sim's CAN controller; see hal_can_sim.h. */
#include "hal_can_sim.h"

#include <string.h>

static hal_can_frame_t s_tx[HAL_CAN_SIM_TXQ];
static hal_can_frame_t s_rx[HAL_CAN_SIM_RXQ];
static uint32_t s_tx_head, s_tx_tail, s_rx_head, s_rx_tail;
static uint32_t s_rx_lost;
static uint8_t s_bus_off, s_tx_stuck;

void hal_can_sim_reset(void)
{
    s_tx_head = s_tx_tail = s_rx_head = s_rx_tail = 0U;
    s_rx_lost = 0U;
    s_bus_off = 0U;
    s_tx_stuck = 0U;
}

hal_can_err_t hal_can_init(hal_can_mode_t mode, const uint16_t *filter, const uint16_t *mask,
                           uint32_t nfilters)
{
    (void)mode;
    (void)filter;
    (void)mask;
    (void)nfilters;
    hal_can_sim_reset();
    return HAL_CAN_OK;
}

hal_can_err_t hal_can_send(const hal_can_frame_t *f)
{
    if (s_bus_off != 0U) {
        return HAL_CAN_BUS_OFF;
    }
    if (s_tx_stuck != 0U || s_tx_head - s_tx_tail >= HAL_CAN_SIM_TXQ) {
        return HAL_CAN_FULL;
    }
    s_tx[s_tx_head++ % HAL_CAN_SIM_TXQ] = *f;
    return HAL_CAN_OK;
}

hal_can_err_t hal_can_recv(hal_can_frame_t *f)
{
    if (s_rx_tail == s_rx_head) {
        return HAL_CAN_EMPTY;
    }
    *f = s_rx[s_rx_tail++ % HAL_CAN_SIM_RXQ];
    return HAL_CAN_OK;
}

uint8_t hal_can_bus_off(void)
{
    return s_bus_off;
}

void hal_can_recover(void)
{
    /* The fault plan decides when the bus comes back (hal_can_sim_set_bus_off). */
}

int hal_can_sim_deliver(const hal_can_frame_t *f)
{
    if (s_rx_head - s_rx_tail >= HAL_CAN_SIM_RXQ) {
        s_rx_lost++;
        return -1;
    }
    s_rx[s_rx_head++ % HAL_CAN_SIM_RXQ] = *f;
    return 0;
}

int hal_can_sim_take(hal_can_frame_t *f)
{
    if (s_tx_tail == s_tx_head) {
        return 0;
    }
    *f = s_tx[s_tx_tail++ % HAL_CAN_SIM_TXQ];
    return 1;
}

void hal_can_sim_set_bus_off(uint8_t on)
{
    s_bus_off = on;
}

void hal_can_sim_set_tx_stuck(uint8_t on)
{
    s_tx_stuck = on;
}

uint32_t hal_can_sim_rx_lost(void)
{
    return s_rx_lost;
}
