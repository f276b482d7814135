/* TARE over the bus; see svc_tare.h. */
#include "svc_tare.h"

#include "ctl_cfgbuf.h"
#include "sma_proto.h"
#include "sup_supervisor.h"

int svc_tare_step(svc_cmd_t *b, svc_tare_buf_t *buf, uint8_t sup_state,
                      const uint16_t lc[2], svc_frame_t *out, cal_tare_refusal_t *why)
{
    if (why != NULL) {
        why->valid = 0U;
    }
    if ((sup_state == (uint8_t)SUP_ARMED) || (sup_state == (uint8_t)SUP_RUNNING)) {
        buf->n = 0U;
        svc_cmd_answer_tare(b, (uint8_t)SMA_PROTO_ERR_STATE, 0U, out);
        return 1;
    }
    if (svc_cmd_tare_feed(b, buf, lc) == 0) {
        return 0;
    }
    ctl_params_t p = b->live;
    uint8_t err = (uint8_t)SMA_PROTO_ERR_OK;
    uint16_t detail = 0U;
    for (unsigned ch = 0U; (ch < 2U) && (err == (uint8_t)SMA_PROTO_ERR_OK); ++ch) {
        cal_stats_t st;
        const cal_err_t e = cal_tare(&p, ch, buf->code[ch], SVC_TARE_TICKS,
                                     CAL_TARE_STD_CODES, &st);
        if (e != CAL_OK) {
            err = (uint8_t)SMA_PROTO_ERR_RANGE;
            detail = (uint16_t)(((unsigned)e << 8) | ch);
            if (why != NULL) {
                why->valid = 1U;
                why->ch = ch;
                why->err = e;
                why->st = st;
            }
        }
    }
    int bad = -1;
    if ((err == (uint8_t)SMA_PROTO_ERR_OK) && (ctl_cfgbuf_apply(b->cfgbuf, &p, &bad) != PRM_OK)) {
        err = (uint8_t)SMA_PROTO_ERR_RANGE;
        detail = (uint16_t)((bad >= 0) ? bad : 0xffff);
    }
    if (err == (uint8_t)SMA_PROTO_ERR_OK) {
        b->live = p;
    }
    buf->n = 0U;
    svc_cmd_answer_tare(b, err, detail, out);
    return 1;
}
