/* TARE over the bus, the main loop's part: one call per telemetry record
 * while a TARE is pending (svc_cmd.h). The firmware's main loop
 * (firmware/app/main.c) and host_sim's bus front end (host_sim/can_cli.c)
 * both call this, so the simulated board takes and answers a TARE with the
 * very same steps as the real one.
 */
#ifndef SVC_TARE_H
#define SVC_TARE_H

#include <stdint.h>

#include "cal_proc.h"
#include "svc_cmd.h"

/* Why a sample set was refused, for a log line (the ACK carries the code). */
typedef struct {
    uint8_t valid;     /* 1: cal_tare refused cell ch */
    unsigned ch;
    cal_err_t err;
    cal_stats_t st;
} cal_tare_refusal_t;

/* Refused (STATE) while armed or running: the wires may pull. Else the
 * record's load-cell codes are collected (svc_cmd_tare_feed) until
 * SVC_TARE_TICKS are in, cal_tare runs on each cell, the new offsets are
 * published through b->cfgbuf and only then become b->live. Returns 1
 * with the ACK in *out (err OK, STATE or RANGE with the detail of
 * svc_cmd_answer_tare), 0 while still collecting. why may be NULL. */
int svc_tare_step(svc_cmd_t *b, svc_tare_buf_t *buf, uint8_t sup_state,
                      const uint16_t lc[2], svc_frame_t *out, cal_tare_refusal_t *why);

#endif
