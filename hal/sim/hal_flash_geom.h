/* host_sim's configuration flash has the reference board's geometry
 * (hal/stm32g4/hal_flash_geom.h, RM0440 3.3.1): its file is an image of the
 * board's two configuration pages, byte for byte. */
#ifndef HAL_FLASH_GEOM_H
#define HAL_FLASH_GEOM_H

#define HAL_FLASH_PAGE_SIZE 2048U
#define HAL_FLASH_PAGES 256U
#define HAL_FLASH_CFG_PAGE0 254U
#define HAL_FLASH_CFG_PAGE1 255U

#endif
