/* Flash for the configuration store: page erase, 64-bit programming and
 * reads, one implementation per target chosen at link time (the STM32G4's
 * in hal/stm32g4, host_sim's file image in hal/sim, a fake with power-cut
 * knobs in tests/fakes). Main loop only, never from the tick. Every
 * implementation behaves as flash: programming by 64-bit double words, an
 * erased bit reads 1, a double word can be programmed only once per erase.
 */
#ifndef HAL_FLASH_H
#define HAL_FLASH_H

#include <stdint.h>

/* The chip's geometry is the port's (hal_flash_geom.h beside each
 * implementation): HAL_FLASH_PAGE_SIZE (bytes), HAL_FLASH_PAGES, and the
 * configuration store's two pages HAL_FLASH_CFG_PAGE0, HAL_FLASH_CFG_PAGE1. */
#include "hal_flash_geom.h"

/* 0 on success, negative on an error (a failed or interrupted operation
 * leaves the page in an unknown state). page is 0..HAL_FLASH_PAGES-1 (an
 * implementation may serve only some pages, e.g. host_sim's file image
 * holds the store's two); offset and len are bytes within the page, a
 * programmed double word 8-byte aligned and erased (all ones) before. */
int hal_flash_erase_page(uint32_t page);
int hal_flash_program64(uint32_t page, uint32_t offset, uint64_t dword);
int hal_flash_read(uint32_t page, uint32_t offset, void *dst, uint32_t len);

#endif
