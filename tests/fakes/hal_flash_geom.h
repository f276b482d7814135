/* The flash fake (fake_flash.c) has the reference board's geometry
 * (hal/stm32g4/hal_flash_geom.h, RM0440 3.3.1), so the store's tests run
 * on the pages and sizes the board has. */
#ifndef HAL_FLASH_GEOM_H
#define HAL_FLASH_GEOM_H

#define HAL_FLASH_PAGE_SIZE 2048U
#define HAL_FLASH_PAGES 256U
#define HAL_FLASH_CFG_PAGE0 254U
#define HAL_FLASH_CFG_PAGE1 255U

#endif
