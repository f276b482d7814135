/* A RAM flash implementing hal_flash.h, with failure knobs: a power cut
 * at the n-th erase or program step (the interrupted step leaves garbage,
 * every later step fails until power returns), bit flips in stored data,
 * and worn pages whose erase or programming fails. */
#ifndef FAKE_FLASH_H
#define FAKE_FLASH_H

#include <stdint.h>

#include "hal_flash.h"

#define FAKE_FLASH_PAGES 8U

void fake_flash_init(void);            /* all pages erased, power on, no knobs */
void fake_flash_cut_at(long step);     /* interrupt the step-th next op (1 = next); <0 never */
void fake_flash_power_on(void);        /* reboot after a cut: ops work again */
long fake_flash_steps(void);           /* erase + program operations so far */
int fake_flash_powered(void);
void fake_flash_flip(uint32_t page, uint32_t offset, unsigned bit);
void fake_flash_wear(uint32_t page, int worn);
void fake_flash_snapshot(uint8_t *dst); /* FAKE_FLASH_PAGES * page bytes */
void fake_flash_restore(const uint8_t *src);

#endif
