/* host_sim's board identity; see hal_id_sim.h. */
#define _GNU_SOURCE /* dl_iterate_phdr (glibc <link.h>) */
#include "hal_id_sim.h"

#include <link.h>
#include <string.h>

#include "hal_id.h"

/* "SMAS" (smadrive simulated) in word 2, where a G474 has its lot number:
 * a virtual board's UID is never taken for a real chip's. */
#define S_UID_W2 0x53414D53U

static uint32_t s_uid[3] = {0U, 0U, S_UID_W2};

void hal_id_sim_set_uid(const uint32_t uid[3])
{
    memcpy(s_uid, uid, sizeof s_uid);
}

void hal_id_sim_uid_of(uint32_t serial, uint32_t out[3])
{
    /* Word 0 the serial itself (a reader finds it in the UID), word 1 a
     * mix of it (FNV-1a over its bytes) so that serials 1, 2, 3 give UIDs
     * that differ in more than the last digit. */
    uint32_t h = 2166136261U;
    for (unsigned i = 0U; i < 4U; ++i) {
        h ^= (serial >> (8U * i)) & 0xFFU;
        h *= 16777619U;
    }
    out[0] = serial;
    out[1] = h;
    out[2] = S_UID_W2;
}

void hal_uid(uint32_t out[3])
{
    memcpy(out, s_uid, sizeof s_uid);
}

/* The main executable's PT_NOTE segments: the first NT_GNU_BUILD_ID note
 * named "GNU". dl_iterate_phdr visits the executable first. */
static int s_note(struct dl_phdr_info *info, size_t size, void *data)
{
    (void)size;
    uint32_t *out = data;
    for (ElfW(Half) i = 0U; i < info->dlpi_phnum; ++i) {
        const ElfW(Phdr) *ph = &info->dlpi_phdr[i];
        if (ph->p_type != PT_NOTE) {
            continue;
        }
        const uint8_t *p = (const uint8_t *)(info->dlpi_addr + ph->p_vaddr);
        size_t left = ph->p_memsz;
        while (left >= sizeof(ElfW(Nhdr))) {
            ElfW(Nhdr) nh;
            memcpy(&nh, p, sizeof nh);
            const size_t name = ((size_t)nh.n_namesz + 3U) & ~(size_t)3U;
            const size_t desc = ((size_t)nh.n_descsz + 3U) & ~(size_t)3U;
            const size_t whole = sizeof nh + name + desc;
            if (whole > left) {
                break;
            }
            if (nh.n_type == NT_GNU_BUILD_ID && nh.n_namesz == 4U && nh.n_descsz >= 4U &&
                memcmp(p + sizeof nh, "GNU", 4U) == 0) {
                const uint8_t *d = p + sizeof nh + name;
                *out = ((uint32_t)d[0] << 24) | ((uint32_t)d[1] << 16) | ((uint32_t)d[2] << 8) |
                       (uint32_t)d[3];
                return 1;
            }
            p += whole;
            left -= whole;
        }
    }
    return 1; /* only the executable (the first object) is looked at */
}

uint32_t hal_build_id(void)
{
    static uint32_t s_id;
    static int s_done;
    if (s_done == 0) {
        s_done = 1;
        (void)dl_iterate_phdr(s_note, &s_id);
    }
    return s_id;
}
