/* The command path on its own for the service tests (tests/service): the
 * parameter double buffer and the board's command path over the default
 * parameter set, FD, 5 kHz. Header-only (static inline) so every test stays
 * one translation unit. Include after <cmocka.h>; free() the rig. */
#ifndef SVC_TEST_RIG_H
#define SVC_TEST_RIG_H

#include <stdint.h>
#include <stdlib.h>

#include "ctl_cfgbuf.h"
#include "svc_cmd.h"

typedef struct {
    ctl_cfgbuf_t cb;
    svc_cmd_t b;
} rig_t;

static inline rig_t *rig_new(uint8_t node)
{
    rig_t *r = calloc(1, sizeof *r);
    assert_non_null(r);
    ctl_params_t p;
    ctl_params_defaults(&p);
    int bad = -1;
    assert_int_equal(ctl_cfgbuf_init(&r->cb, &p, &bad), PRM_OK);
    svc_cmd_init(&r->b, node, 1U, 5000U, &p, &r->cb);
    return r;
}

#endif
