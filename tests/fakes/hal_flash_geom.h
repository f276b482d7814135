/* The flash fake (fake_flash.c) has the reference board's geometry, so the
 * store's tests run on the pages and sizes the board has. */
#ifndef FAKE_FLASH_GEOM_H
#define FAKE_FLASH_GEOM_H

#include "../../hal/stm32g4/hal_flash_geom.h"

#endif
