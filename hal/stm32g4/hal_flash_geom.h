/* The STM32G474RE's flash as hal_flash.h sees it (RM0440, 3.3 "FLASH"):
 * 2 KB pages in dual-bank mode, programming by 64-bit double words (ECC
 * per double word). */
#ifndef HAL_FLASH_GEOM_H
#define HAL_FLASH_GEOM_H

#define HAL_FLASH_PAGE_SIZE 2048U
/* 512 KB in dual-bank mode: pages 0..127 in bank 1 (0x08000000), 128..255
 * in bank 2 (0x08040000) (RM0440 3.3.1, table 7). */
#define HAL_FLASH_PAGES 256U
/* The configuration store's two pages: the last two of bank 2, away from
 * the code in bank 1, so a save erases and programs bank 2 while the CPU
 * keeps fetching from bank 1 (read-while-write between banks, RM0440
 * 3.3.8). The linker script must keep the image below 0x0807F000. */
#define HAL_FLASH_CFG_PAGE0 254U
#define HAL_FLASH_CFG_PAGE1 255U

#endif
