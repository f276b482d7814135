/* hal_can.h for host_sim (hal/sim): the controller as two frame queues the
 * simulator fills and empties between two passes of the board service.
 * hal_can_send puts a frame on the TX queue (host_sim writes it to its
 * candump log or socket after the pass); hal_can_recv takes the next frame
 * host_sim delivered. Knobs: bus-off (the fault plan's bus_off), and a TX
 * queue that refuses frames (a controller whose buffers stay full). */
#ifndef HAL_CAN_SIM_H
#define HAL_CAN_SIM_H

#include <stdint.h>

#include "hal_can.h"

/* Frames a pass can produce at most, and frames waiting to be received. */
#define HAL_CAN_SIM_TXQ 256U
#define HAL_CAN_SIM_RXQ 256U

/* Empty both queues, leave bus-off, accept frames. */
void hal_can_sim_reset(void);

/* A frame arrives from the bus: 0, or -1 when the RX queue is full (the
 * frame is lost, as an overrun FIFO loses it; counted). */
int hal_can_sim_deliver(const hal_can_frame_t *f);

/* The next frame the board sent: 1, or 0 when none is waiting. */
int hal_can_sim_take(hal_can_frame_t *f);

/* Knobs. */
void hal_can_sim_set_bus_off(uint8_t on);
void hal_can_sim_set_tx_stuck(uint8_t on);

/* Frames lost because the RX queue was full. */
uint32_t hal_can_sim_rx_lost(void);

#endif
