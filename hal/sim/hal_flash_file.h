/* hal_flash.h for host_sim (hal/sim): the board's configuration flash as a file, so
 * a simulated board keeps its configuration across runs (power cycles).
 *
 * The file is an image of the two pages the store uses on the STM32G474,
 * HAL_FLASH_CFG_PAGE0 and HAL_FLASH_CFG_PAGE1 (bank 2's last two 2 KB
 * pages, RM0440 3.3.1 table 7): 4096 bytes, page 254 first. It behaves
 * like the flash: an erase sets a page to all ones, programming writes one
 * 64-bit double word that must be erased before (else it fails, as
 * PROGERR would), and every operation reaches the file before the call
 * returns, so a process killed between two steps leaves the image exactly
 * as a power cut between them leaves the chip. A missing or empty file is
 * an erased flash; the file is created by the first erase. Without a file
 * (never opened, or closed) the flash is memory, erased, for the process.
 */
#ifndef HAL_FLASH_FILE_H
#define HAL_FLASH_FILE_H

#include <stddef.h>

#include "hal_flash.h"

#define HAL_FLASH_FILE_BYTES (2U * HAL_FLASH_PAGE_SIZE)

/* Read the image (0, or -1 with one line in err: unreadable, or a size
 * other than 0 or 4096 bytes). Later operations act on this file. */
int hal_flash_file_open(const char *path, char *err, size_t errlen);

/* Flush and close; 0, or -1 if a write failed at any point. */
int hal_flash_file_close(void);

#endif
