/* The board's handler for the `sweep` frame (proto/protocol.yaml):
 * turns a received spot frequency into a point of the frequency-response
 * sweep (firmware/core/ctl_sweep.h). Main-loop side, pure C11, no heap.
 *
 *   point 0..14, record >= 1   one spot frequency (point 0 starts a new
 *                              schedule; points in order)
 *   point n, record 0          end: publish points 0..n-1 around off_q22
 *                              (the setpoint in force: a of a + b sin wt);
 *                              n must be the number of points received
 *   point 0, record 0          stop the sweep (the setpoint stands)
 * A refused frame changes nothing and says why: RANGE (detail: the signal
 * index, 2 freq above rate / 4 or zero, 4 record cycles making the point
 * longer than 2^32 ticks) or STATE (point out of sequence).
 */
#ifndef SVC_SWEEP_RX_H
#define SVC_SWEEP_RX_H

#include <stdint.h>

#include "ctl_sweep.h"
#include "sma_proto.h"

/* Signal indices of the sweep frame (order in protocol.yaml), for the
 * ACK's detail. */
#define SVC_SWEEP_SIG_FREQ 2U
#define SVC_SWEEP_SIG_AMPLITUDE 3U
#define SVC_SWEEP_SIG_RECORD 4U

/* One decoded sweep frame at control rate rate_hz. *published is set to 1
 * when the frame started a schedule (else 0). Returns the ACK's error and
 * sets *detail. */
sma_proto_err_t svc_sweep_rx(ctl_sweep_t *s, const sma_sweep_msg_t *m, uint32_t rate_hz,
                             int32_t off_q22, uint8_t *published, uint16_t *detail);

#endif
