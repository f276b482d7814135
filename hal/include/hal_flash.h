/* Flash for the configuration store: page erase, 64-bit programming and
 * reads, one implementation per target chosen at link time (the STM32G4's
 * in hal/stm32g4, a fake with power-cut knobs in tests/fakes). Main loop
 * only, never from the tick.
 *
 * STM32G474 facts (RM0440, 3.3 "FLASH"): 2 KB pages in dual-bank mode,
 * programming by 64-bit double words (ECC per double word), an erased bit
 * reads 1, a double word can be programmed only once per erase.
 */
#ifndef HAL_FLASH_H
#define HAL_FLASH_H

#include <stdint.h>

#define HAL_FLASH_PAGE_SIZE 2048U

/* 0 on success, negative on an error (a failed or interrupted operation
 * leaves the page in an unknown state). */
int hal_flash_erase_page(uint32_t page);
int hal_flash_program64(uint32_t page, uint32_t offset, uint64_t dword);
int hal_flash_read(uint32_t page, uint32_t offset, void *dst, uint32_t len);

#endif
