/* Fault injection for host_sim: `--fault NAME@SECONDS[:ARG]`, repeatable.
 * Each fault acts on what the board would see (raw codes, inputs, link
 * state) or on the bed itself (a wire that opens, shorts or slips), from
 * its start time on (or for ARG seconds where a duration makes sense).
 * Operator requests ride on the same mechanism: `clear@T`, `arm@T`,
 * `disarm@T`, `estop_request@T`.
 */
#ifndef FAULT_H
#define FAULT_H

#include <stddef.h>
#include <stdint.h>

#include "ctl_step.h"

typedef enum {
    FLT_WIRE_OPEN_L, FLT_WIRE_OPEN_R, FLT_WIRE_SHORT_L, FLT_WIRE_SHORT_R,
    FLT_LC_OPEN_L, FLT_LC_OPEN_R, FLT_LC_SHORT_L, FLT_LC_SHORT_R,
    FLT_ADC_STALE, FLT_ADC_STUCK, FLT_ENC_GLITCH, FLT_OVERFORCE,
    FLT_ESTOP, FLT_LIMIT, FLT_KEEPALIVE_LOST, FLT_BUS_OFF, FLT_ISR_OVERRUN,
    FLT_OVERTEMP_L, FLT_OVERTEMP_R, FLT_SLIP_L, FLT_SLIP_R, FLT_SUPPLY_LOW,
    FLT_WATCHDOG_RESET,
    FLT_REQ_CLEAR, FLT_REQ_ARM, FLT_REQ_DISARM, FLT_REQ_ESTOP,
    FLT_KIND_COUNT
} flt_kind_t;

typedef struct {
    flt_kind_t kind;
    double t0;   /* s */
    double arg;  /* duration in s for most faults (0 = until the end) */
    int has_arg;
    const char *spec; /* the option as given, for messages */
} flt_event_t;

#define FLT_MAX_EVENTS 32

typedef struct {
    flt_event_t ev[FLT_MAX_EVENTS];
    int n;
    /* state */
    uint16_t stuck_codes[4];
    int stuck_taken;
    uint8_t req_seq;
    uint32_t keepalive_seq;
} flt_plan_t;

void flt_init(flt_plan_t *p);

/* Parse one `NAME@SECONDS[:ARG]`; -1 with one line in err on bad input. */
int flt_parse(flt_plan_t *p, const char *spec, char *err, size_t errlen);

/* Every fault must strike within the run: its time at or before the last
 * tick's ((round(duration * rate) - 1) / rate; a fault takes the first
 * tick at or after its time). -1 with one line in err naming the first
 * fault that would never strike, its time and the run's end. */
int flt_check_end(const flt_plan_t *p, double duration_s, double rate_hz, char *err,
                  size_t errlen);

/* Names, one per line, with what they do (for the CLI's help). */
const char *flt_name(flt_kind_t k);

/* Boot flags the plan implies (watchdog_reset@0). */
uint8_t flt_boot_flags(const flt_plan_t *p);

/* Hooks, once per tick at time t:
 *  - currents: what actually flows in the wires (an open wire carries none);
 *  - raw: what the ADCs, encoder and inputs read;
 *  - cmd: the virtual operator's keepalive (on cmd) and the plan's
 *    request for this tick (*req, SUP_REQ_NONE when none) and bus-off
 *    state (*bus_off), which host_sim hands to the board's own paths
 *    (svc_cmd_request, the simulated controller's bus-off). */
void flt_currents(const flt_plan_t *p, double t, double i_a[2]);
void flt_raw(flt_plan_t *p, double t, double rate_hz, const double i_a_cmd[2],
             double v_range, ctl_raw_t *raw);
void flt_cmd(flt_plan_t *p, double t, double rate_hz, int operator_keepalive, ctl_cmd_t *cmd,
             uint8_t *req, uint8_t *bus_off);

#endif
