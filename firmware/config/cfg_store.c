/* Two-slot configuration store; see cfg_store.h.
 *
 * Record layout in a 2 KB page, all little-endian, in 64-bit words:
 *   word 0: magic (32) | layout version (16) | pair count (16)
 *   word 1: sequence number (32) | CRC-32 (32) of word 0, seq and pairs
 *   words 2 .. 2+count-1: key hash (32) | value bits (32)
 *   word 2+count: commit mark = CFG_COMMIT ^ seq, programmed last
 * An erased word reads all ones, which is never a valid magic or mark.
 */
#include "cfg_store.h"

#include <string.h>

#include "ctl_config.h"
#include "hal_flash.h"

#define CFG_COMMIT 0x54494D4D4F43534DULL /* "MSCOMMIT" */
#define CFG_MAX_PAIRS ((HAL_FLASH_PAGE_SIZE / 8U) - 3U)

uint32_t cfg_key_hash(const char *key)
{
    uint32_t h = 2166136261U;
    for (const unsigned char *p = (const unsigned char *)key; *p != '\0'; ++p) {
        h ^= *p;
        h *= 16777619U;
    }
    return h;
}

uint32_t cfg_crc32(uint32_t crc, const void *data, size_t len)
{
    const uint8_t *d = data;
    crc = ~crc;
    for (size_t i = 0U; i < len; ++i) {
        crc ^= d[i];
        for (int b = 0; b < 8; ++b) {
            crc = (crc >> 1) ^ (0xEDB88320U & (0U - (crc & 1U)));
        }
    }
    return ~crc;
}

int cfg_cal_present(const ctl_params_t *p)
{
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        if (strncmp(ctl_param_defs[i].key, "cal.", 4U) == 0 &&
            p->v[i] != ctl_param_defs[i].def) {
            return 1;
        }
    }
    return 0;
}

static uint32_t s_f2u(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static float s_u2f(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

static uint32_t s_record_crc(uint64_t w0, uint32_t seq, const uint32_t *hashes,
                             const uint32_t *vbits, uint16_t count)
{
    uint8_t buf[8];
    for (int i = 0; i < 8; ++i) {
        buf[i] = (uint8_t)(w0 >> (8 * i));
    }
    uint32_t crc = cfg_crc32(0U, buf, 8U);
    for (int i = 0; i < 4; ++i) {
        buf[i] = (uint8_t)(seq >> (8 * i));
    }
    crc = cfg_crc32(crc, buf, 4U);
    for (uint16_t k = 0U; k < count; ++k) {
        for (int i = 0; i < 4; ++i) {
            buf[i] = (uint8_t)(hashes[k] >> (8 * i));
            buf[4 + i] = (uint8_t)(vbits[k] >> (8 * i));
        }
        crc = cfg_crc32(crc, buf, 8U);
    }
    return crc;
}

cfg_status_t cfg_write_record(const cfg_store_t *st, int slot, uint16_t layout,
                              uint32_t seq, const uint32_t *hashes,
                              const float *values, uint16_t count)
{
    if (count > CFG_MAX_PAIRS) {
        return CFG_E_INVALID;
    }
    /* Main loop only (never the ISR): the 1 KiB image is kept off the
     * 4 KiB stack (docs/firmware.md, Reports: stack). */
    static uint32_t vbits[CFG_MAX_PAIRS];
    for (uint16_t k = 0U; k < count; ++k) {
        vbits[k] = s_f2u(values[k]);
    }
    const uint32_t page = st->page[slot];
    const uint64_t w0 = (uint64_t)CFG_MAGIC | ((uint64_t)layout << 32) |
                        ((uint64_t)count << 48);
    const uint32_t crc = s_record_crc(w0, seq, hashes, vbits, count);
    if (hal_flash_erase_page(page) != 0) {
        return CFG_E_FLASH;
    }
    /* Pairs first, then the header, then the commit mark: until the mark
     * is programmed the slot does not count, whatever else it holds. */
    for (uint16_t k = 0U; k < count; ++k) {
        const uint64_t w = (uint64_t)hashes[k] | ((uint64_t)vbits[k] << 32);
        if (hal_flash_program64(page, 8U * (2U + k), w) != 0) {
            return CFG_E_FLASH;
        }
    }
    if (hal_flash_program64(page, 0U, w0) != 0 ||
        hal_flash_program64(page, 8U, (uint64_t)seq | ((uint64_t)crc << 32)) != 0 ||
        hal_flash_program64(page, 8U * (2U + count), CFG_COMMIT ^ seq) != 0) {
        return CFG_E_FLASH;
    }
    return CFG_OK;
}

typedef struct {
    uint32_t seq;
    uint16_t count;
    uint32_t hashes[CFG_MAX_PAIRS];
    uint32_t vbits[CFG_MAX_PAIRS];
} record_t;

/* Read and check one slot; on failure the reason says why. */
static int s_read_slot(const cfg_store_t *st, int slot, record_t *r, char *why,
                       size_t whylen)
{
    const uint32_t page = st->page[slot];
    uint64_t w[2];
    if (hal_flash_read(page, 0U, w, sizeof w) != 0) {
        strncpy(why, "flash read failed", whylen - 1U);
        return -1;
    }
    if ((uint32_t)w[0] != CFG_MAGIC) {
        strncpy(why, "empty or not a configuration record", whylen - 1U);
        return -1;
    }
    const uint16_t layout = (uint16_t)(w[0] >> 32);
    const uint16_t count = (uint16_t)(w[0] >> 48);
    if (layout != CFG_LAYOUT_VERSION) {
        /* Never guess at a layout this firmware does not know. */
        const char *msg = layout > CFG_LAYOUT_VERSION
                              ? "record layout is newer than this firmware's; refused"
                              : "record layout is older than any this firmware migrates; refused";
        strncpy(why, msg, whylen - 1U);
        return -1;
    }
    if (count > CFG_MAX_PAIRS) {
        strncpy(why, "record pair count out of range", whylen - 1U);
        return -1;
    }
    r->seq = (uint32_t)w[1];
    r->count = count;
    for (uint16_t k = 0U; k < count; ++k) {
        uint64_t pw;
        if (hal_flash_read(page, 8U * (2U + k), &pw, sizeof pw) != 0) {
            strncpy(why, "flash read failed", whylen - 1U);
            return -1;
        }
        r->hashes[k] = (uint32_t)pw;
        r->vbits[k] = (uint32_t)(pw >> 32);
    }
    uint64_t mark;
    if (hal_flash_read(page, 8U * (2U + count), &mark, sizeof mark) != 0 ||
        mark != (CFG_COMMIT ^ r->seq)) {
        strncpy(why, "no commit mark: the save did not finish", whylen - 1U);
        return -1;
    }
    if (s_record_crc(w[0], r->seq, r->hashes, r->vbits, count) != (uint32_t)(w[1] >> 32)) {
        strncpy(why, "CRC mismatch: the record is corrupt", whylen - 1U);
        return -1;
    }
    return 0;
}

/* Decode a record onto the defaults and validate the result. */
static int s_decode(const record_t *r, ctl_params_t *p, cfg_info_t *info,
                    char *why, size_t whylen)
{
    ctl_params_t q;
    ctl_params_defaults(&q);
    uint8_t seen[CTL_P_COUNT];
    memset(seen, 0, sizeof seen);
    uint16_t unknown = 0U;
    for (uint16_t k = 0U; k < r->count; ++k) {
        int idx = -1;
        for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
            if (cfg_key_hash(ctl_param_defs[i].key) == r->hashes[k]) {
                idx = i;
                break;
            }
        }
        if (idx < 0) {
            unknown++;
            continue;
        }
        q.v[idx] = s_u2f(r->vbits[k]);
        seen[idx] = 1U;
    }
    uint16_t defaulted = 0U;
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        defaulted = (uint16_t)(defaulted + (seen[i] == 0U ? 1U : 0U));
    }
    int bad = -1;
    if (ctl_config_compile(&q, NULL, &bad) != PRM_OK) { /* validate only */
        strncpy(why, "stored set fails validation; refused", whylen - 1U);
        return -1;
    }
    *p = q;
    info->n_defaulted = defaulted;
    info->n_unknown = unknown;
    return 0;
}

cfg_status_t cfg_load(const cfg_store_t *st, ctl_params_t *p, cfg_info_t *info)
{
    static record_t s_rec[2]; /* main loop only; 4 KB kept off the stack */
    memset(info, 0, sizeof *info);
    info->live_slot = -1;
    int ok[2];
    for (int s = 0; s < 2; ++s) {
        ok[s] = s_read_slot(st, s, &s_rec[s], info->reason[s], sizeof info->reason[s]) == 0;
    }
    /* Newest first (sequence numbers compared with wrap-around); a slot
     * that failed its checks goes last. */
    const int second_first =
        !ok[0] || (ok[1] && (int32_t)(s_rec[1].seq - s_rec[0].seq) > 0);
    const int order[2] = {second_first ? 1 : 0, second_first ? 0 : 1};
    for (int i = 0; i < 2; ++i) {
        const int s = order[i];
        if (ok[s] && s_decode(&s_rec[s], p, info, info->reason[s], sizeof info->reason[s]) == 0) {
            info->live_slot = s;
            info->seq = s_rec[s].seq;
            return CFG_OK;
        }
    }
    ctl_params_defaults(p);
    return CFG_DEFAULTS;
}

cfg_status_t cfg_save(const cfg_store_t *st, const ctl_params_t *p, cfg_info_t *info)
{
    int bad = -1;
    if (ctl_config_compile(p, NULL, &bad) != PRM_OK) { /* validate only */
        return CFG_E_INVALID;
    }
    uint32_t hashes[CTL_P_COUNT];
    for (int i = 0; i < (int)CTL_P_COUNT; ++i) {
        hashes[i] = cfg_key_hash(ctl_param_defs[i].key);
    }
    const int slot = (info->live_slot == 0) ? 1 : 0;
    const uint32_t seq = (info->live_slot < 0) ? 1U : info->seq + 1U;
    const cfg_status_t e = cfg_write_record(st, slot, CFG_LAYOUT_VERSION, seq, hashes,
                                            p->v, (uint16_t)CTL_P_COUNT);
    if (e != CFG_OK) {
        return e;
    }
    info->live_slot = slot;
    info->seq = seq;
    return CFG_OK;
}
