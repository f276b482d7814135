/* host_sim's configuration flash has the reference board's geometry: its
 * file is an image of the board's two configuration pages, byte for byte. */
#ifndef HAL_SIM_FLASH_GEOM_H
#define HAL_SIM_FLASH_GEOM_H

#include "../stm32g4/hal_flash_geom.h"

#endif
