/* Board identity on the STM32G474; see hal_id.h. */
#include "hal_id.h"

#include "stm32g4_regs.h"

/* The build-id note, placed in flash by stm32g474re.ld between these two
 * symbols: an ELF note is namesz, descsz, type (3 words), the name "GNU\0",
 * then descsz bytes of the id (20 for ld's default sha1). */
extern const uint8_t _sbuild_id[];
extern const uint8_t _ebuild_id[];

void hal_uid(uint32_t out[3])
{
    const volatile uint32_t *const u = (const volatile uint32_t *)SMA_BASE_UID;
    out[0] = u[0];
    out[1] = u[1];
    out[2] = u[2];
}

uint32_t hal_build_id(void)
{
    const uint8_t *const n = _sbuild_id;
    const uint32_t size = (uint32_t)(_ebuild_id - _sbuild_id);
    if (size < 16U + 4U) {
        return 0U; /* linked without --build-id */
    }
    const uint32_t namesz = (uint32_t)n[0] | ((uint32_t)n[1] << 8) | ((uint32_t)n[2] << 16) |
                            ((uint32_t)n[3] << 24);
    const uint32_t descsz = (uint32_t)n[4] | ((uint32_t)n[5] << 8) | ((uint32_t)n[6] << 16) |
                            ((uint32_t)n[7] << 24);
    const uint32_t desc = 12U + ((namesz + 3U) & ~3U);
    if (descsz < 4U || desc + 4U > size) {
        return 0U;
    }
    return ((uint32_t)n[desc] << 24) | ((uint32_t)n[desc + 1U] << 16) |
           ((uint32_t)n[desc + 2U] << 8) | (uint32_t)n[desc + 3U];
}
