/* FDCAN1: classic CAN 1 Mbit/s, or CAN FD with 1 Mbit/s nominal and 1 or
 * 5 Mbit/s data phase; standard IDs; RX FIFO 0 through acceptance filters;
 * TX FIFO; bus-off reported and recovered on request. */
#ifndef HAL_CAN_H
#define HAL_CAN_H

#include <stdint.h>

typedef enum { HAL_CAN_CLASSIC_1M = 0, HAL_CAN_FD_1M_1M = 1, HAL_CAN_FD_1M_5M = 2 } hal_can_mode_t;

typedef struct {
    uint32_t id;     /* 11-bit standard ID */
    uint8_t len;     /* bytes: 0..8 classic, 0..8,12,16,20,24,32,48,64 FD */
    uint8_t fd;      /* FD frame format */
    uint8_t brs;     /* bit-rate switch (FD only) */
    uint8_t data[64];
} hal_can_frame_t;

typedef enum { HAL_CAN_OK = 0, HAL_CAN_TIMEOUT = 1, HAL_CAN_FULL = 2,
               HAL_CAN_BAD_LEN = 3, HAL_CAN_BUS_OFF = 4, HAL_CAN_EMPTY = 5 } hal_can_err_t;

#define HAL_CAN_MAX_FILTERS 28U

/* Init in the given mode; accept the standard IDs id & mask == filter &
 * mask for each (filter, mask) pair (at most HAL_CAN_MAX_FILTERS). */
hal_can_err_t hal_can_init(hal_can_mode_t mode, const uint16_t *filter,
                           const uint16_t *mask, uint32_t nfilters);
hal_can_err_t hal_can_send(const hal_can_frame_t *f);
hal_can_err_t hal_can_recv(hal_can_frame_t *f);
uint8_t hal_can_bus_off(void);
void hal_can_recover(void);   /* leave bus-off (restarts the 128x11-bit wait) */

/* DLC <-> length (ISO 11898-1 table for FD). */
uint8_t hal_can_len_to_dlc(uint8_t len);
uint8_t hal_can_dlc_to_len(uint8_t dlc);

#endif
