/* The sweep frame's handler; see svc_sweep_rx.h. */
#include "svc_sweep_rx.h"

sma_proto_err_t svc_sweep_rx(ctl_sweep_t *s, const sma_sweep_msg_t *m, uint32_t rate_hz,
                             int32_t off_q22, uint8_t *published, uint16_t *detail)
{
    *published = 0U;
    *detail = 0U;
    if (m->record == 0U) {
        if (m->point == 0U) {
            ctl_sweep_stop(s);
            return SMA_PROTO_ERR_OK;
        }
        if (m->point != s->edit.npt) {
            return SMA_PROTO_ERR_STATE;   /* not the end of what was received */
        }
        if (ctl_sweep_publish(s, off_q22) != CTL_SWEEP_OK) {
            return SMA_PROTO_ERR_STATE;
        }
        *published = 1U;
        return SMA_PROTO_ERR_OK;
    }
    /* Bus units -> core: freq 0.01 Hz -> mHz (x 10, < 2^20); amplitude
     * Q12 -> Q22 (x 2^10, < 2^26): neither can overflow. */
    const ctl_sweep_err_t e = ctl_sweep_point(s, m->point, (uint32_t)m->freq * 10U, rate_hz,
                                              (int32_t)m->amplitude * 1024, m->settle, m->record);
    switch (e) {
    case CTL_SWEEP_OK:
        return SMA_PROTO_ERR_OK;
    case CTL_SWEEP_E_FREQ:
        *detail = SVC_SWEEP_SIG_FREQ;
        return SMA_PROTO_ERR_RANGE;
    case CTL_SWEEP_E_CYCLES:
        *detail = SVC_SWEEP_SIG_RECORD;
        return SMA_PROTO_ERR_RANGE;
    case CTL_SWEEP_E_AMP:
        *detail = SVC_SWEEP_SIG_AMPLITUDE;
        return SMA_PROTO_ERR_RANGE;
    default:
        return SMA_PROTO_ERR_STATE;       /* order, or no control rate */
    }
}
