/* The recorded sweep (rec_format.h) handed to a board's sweep the way the
 * board's `sweep` frame handler takes it: shared by sma_record (host) and
 * the QEMU harness (target), so both boards receive the same schedule by
 * the same calls. */
#ifndef REC_SWEEP_H
#define REC_SWEEP_H

#include <stdint.h>

#include "ctl_sweep.h"
#include "rec_format.h"
#include "svc_sweep_rx.h"

_Static_assert(REC_SWEEP_POINTS == CTL_SWEEP_POINTS, "recording holds the sweep's points");

/* Points 0..sweep_n-1, then the end frame (record 0 at point sweep_n),
 * which publishes them around sweep_off_q22. Returns 0, or -1 if the
 * handler refused a frame. */
static inline int rec_sweep_load(const rec_header_t *h, ctl_sweep_t *s)
{
    int r = 0;
    for (uint32_t i = 0U; (r == 0) && (i <= h->sweep_n); ++i) {
        sma_sweep_msg_t m = {(uint8_t)i, 0U, 0U, 0U, 0U};
        if (i < h->sweep_n) {
            m.settle = h->sweep_settle[i];
            m.freq = h->sweep_freq[i];
            m.amplitude = h->sweep_amp[i];
            m.record = h->sweep_record[i];
        }
        uint8_t pub = 0U;
        uint16_t detail = 0U;
        if (svc_sweep_rx(s, &m, h->sweep_rate_hz, h->sweep_off_q22, &pub, &detail) !=
            SMA_PROTO_ERR_OK) {
            r = -1;
        } else if ((i == h->sweep_n) && (pub == 0U)) {
            r = -1;
        } else {
            /* accepted */
        }
    }
    return r;
}

#endif
