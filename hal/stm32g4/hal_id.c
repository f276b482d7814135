/* Board identity on the STM32G474; see hal_id.h. */
#include "hal_id.h"

#include "stm32g4_regs.h"

/* ld --build-id=sha1's note as stm32g474re.ld places it in flash (its size
 * asserted there): an ELF note header (name size, descriptor size, type),
 * the name "GNU\0", the 20-byte sha1 of the linked image. */
typedef struct {
    uint32_t namesz;
    uint32_t descsz;
    uint32_t type;
    uint8_t name[4];
    uint8_t desc[20];
} build_note_t;

#define S_NT_GNU_BUILD_ID 3U

extern const build_note_t _sbuild_id;

void hal_uid(uint32_t out[3])
{
    const volatile uint32_t *const u = (const volatile uint32_t *)SMA_BASE_UID;
    out[0] = u[0];
    out[1] = u[1];
    out[2] = u[2];
}

uint32_t hal_build_id(void)
{
    const build_note_t *const n = &_sbuild_id;
    uint32_t id = 0U;
    if ((n->namesz == 4U) && (n->descsz == 20U) && (n->type == S_NT_GNU_BUILD_ID) &&
        (n->name[0] == (uint8_t)'G') && (n->name[1] == (uint8_t)'N') &&
        (n->name[2] == (uint8_t)'U') && (n->name[3] == 0U)) {
        id = ((uint32_t)n->desc[0] << 24U) | ((uint32_t)n->desc[1] << 16U) |
             ((uint32_t)n->desc[2] << 8U) | (uint32_t)n->desc[3];
    }
    return id;
}
