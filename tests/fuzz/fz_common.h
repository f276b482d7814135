/* Shared by the fuzz targets (tests/fuzz, docs/fuzzing.md): the invariant
 * check that turns a violated property into a crash libFuzzer records, and
 * the parameter-request checker both the CAN and the parameter targets use.
 */
#ifndef FZ_COMMON_H
#define FZ_COMMON_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "ctl_cfgbuf.h"
#include "ctl_params.h"
#include "sma_proto.h"

/* A violated invariant: one line naming it, then abort() so libFuzzer
 * saves the input (-artifact_prefix) and the run fails. */
#define FZ_CHECK(cond, ...)                                                    \
    do {                                                                       \
        if (!(cond)) {                                                         \
            fprintf(stderr, "fuzz invariant violated at %s:%d: %s: ", __FILE__, \
                    __LINE__, #cond);                                          \
            fprintf(stderr, __VA_ARGS__);                                      \
            fputc('\n', stderr);                                               \
            abort();                                                           \
        }                                                                      \
    } while (0)

/* Board-side parameter state: the live set and the published compiled
 * configuration, as svc_param_handle sees them. */
typedef struct {
    ctl_params_t live;
    ctl_cfgbuf_t cb;
} fz_params_t;

/* The key identity a param_req carries: FNV-1a of the key name, xor-folded
 * to 16 bits (protocol.yaml, param_req.key_hash), computed here on its own
 * to check svc_key_hash16 against. */
uint16_t fz_key_hash16(const char *key);

/* Defaults, compiled and published (aborts if the defaults do not compile:
 * the table itself would be broken). */
void fz_params_init(fz_params_t *s);

/* What a parameter request must do, worked out from the table (prm_check)
 * and the compiler (ctl_config_compile) directly. */
typedef struct {
    prm_err_t err;
    int bad_key;          /* INCONSISTENT: the key the compiler blames */
    int changes;          /* 1: live becomes .live and .cfg is published */
    ctl_params_t live;
    ctl_cfg_t cfg;
} fz_param_want_t;

/* run_hz: the rate of the configuration in force (ctl.rate_hz is
 * boot-time: a live set is validated at the rate it asks for and compiled
 * at the running one, ctl_cfgbuf.h). */
void fz_param_expect(const ctl_params_t *live, uint32_t run_hz, const sma_param_req_msg_t *req,
                     fz_param_want_t *w);

/* Check an answered request (before: the state it was answered in):
 *   - a refused request (err != OK) leaves live and the configuration
 *     buffer unchanged byte for byte; err is the per-value check's code
 *     (prm_check) or INCONSISTENT with bad_key naming the row the compiler
 *     blames;
 *   - an accepted SET changes exactly that key to exactly the value sent
 *     and publishes one new generation equal to compiling the new set,
 *     without touching the slot in use; LOAD_DEFAULTS installs the table's
 *     defaults; GET and SAVE change nothing;
 *   - after every request each live value passes its table row and the
 *     whole set compiles (ctl_config_compile OK). */
void fz_param_verify(const fz_param_want_t *w, const sma_param_req_msg_t *req,
                     const fz_params_t *before, const ctl_params_t *live,
                     const ctl_cfgbuf_t *cb, const sma_param_rsp_msg_t *rsp);

/* fz_param_expect, svc_param_handle, fz_param_verify on s. */
prm_err_t fz_param_request(fz_params_t *s, const sma_param_req_msg_t *req);

#endif
