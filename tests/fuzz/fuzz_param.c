/* libFuzzer target: the parameter setter (svc_param_handle, which
 * validates like host_sim's --set: ctl_params_set per value, then the whole
 * set compiled by ctl_config_compile and published through ctl_cfgbuf).
 *
 * Input: a sequence of 8-byte requests [key][mode][key_hash: 2 bytes LE]
 * [value: 4 bytes LE],
 * applied in order to one board starting from the defaults, so that a
 * sequence can walk the set into corners (Rt just below Rramp, ...).
 * mode bits: 0..1 op (GET, SET, SAVE, LOAD_DEFAULTS); 2 the 4 bytes are a
 * fraction of the key's table range instead of float bits (so most values
 * are in range and the consistency checks are what is exercised); 3 round
 * that value to a whole number; 4 key modulo the table size; 5 the right
 * key_hash for the key (otherwise the 2 bytes, which the board must answer
 * with UNKNOWN_KEY unless they happen to be right).
 * The invariants are fz_param_request's (fz_common.h).
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static fz_params_t s;
    fz_params_init(&s);
    for (size_t pos = 0U; pos + 8U <= size; pos += 8U) {
        sma_param_req_msg_t req;
        memset(&req, 0, sizeof req);
        const uint8_t mode = data[pos + 1U];
        req.key = (mode & 0x10U) ? (uint8_t)(data[pos] % (uint8_t)CTL_P_COUNT) : data[pos];
        req.op = (uint8_t)(mode & 3U);
        req.key_hash = (uint16_t)(data[pos + 2U] | (data[pos + 3U] << 8));
        if ((mode & 0x20U) && req.key < CTL_P_COUNT) {
            req.key_hash = fz_key_hash16(ctl_param_defs[req.key].key);
        }
        const uint32_t u = (uint32_t)data[pos + 4U] | ((uint32_t)data[pos + 5U] << 8) |
                           ((uint32_t)data[pos + 6U] << 16) | ((uint32_t)data[pos + 7U] << 24);
        if ((mode & 0x04U) && req.key < CTL_P_COUNT) {
            const prm_def_t *d = &ctl_param_defs[req.key];
            double v = (double)d->min + ((double)d->max - (double)d->min) * ((double)u / 4294967295.0);
            if (mode & 0x08U) {
                v = (double)(int64_t)(v + 0.5);
            }
            req.value = (float)v;
        } else {
            memcpy(&req.value, &u, sizeof req.value);
        }
        (void)fz_param_request(&s, &req);
    }
    return 0;
}
