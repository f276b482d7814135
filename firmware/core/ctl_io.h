/* The tick's inputs and outputs: raw samples, the command, the DAC output
 * and the telemetry snapshot. Plain data, in a header of their own so the
 * supervisor (sup_supervisor.h) reads them where the tick put them instead
 * of through a copy (docs/firmware.md, "ISR cost").
 */
#ifndef CTL_IO_H
#define CTL_IO_H

#include <stdint.h>

typedef struct {
    uint16_t lc_code[2]; /* load cells, 16-bit (oversampled) ADC codes */
    uint16_t v_code[2];  /* wire voltage sense, 16-bit ADC codes */
    int32_t enc_count;   /* encoder, counter extended to 32 bits */
    /* For the supervisor (sup_supervisor.h); zero = all well. */
    uint8_t status;      /* SUP_ST_*: stale conversion, ISR overrun */
    uint8_t din;         /* SUP_DIN_*: e-stop, limit switches (1 = asserted) */
    uint16_t vsup_code;  /* supply sense, where fitted */
} ctl_raw_t;

typedef struct {
    uint8_t mode;        /* ctl_mode_t */
    int32_t ref_q22;     /* N (force modes), degrees (pos), W (openloop) */
    /* For the supervisor (ctl_tick.h): one-shot requests and link state. */
    uint8_t req;         /* sup_req_t, acted on when req_seq changes */
    uint8_t req_seq;
    uint8_t link;        /* SUP_LINK_*: CAN bus-off */
    uint32_t keepalive_seq; /* bumped by the main loop per keepalive */
} ctl_cmd_t;

typedef struct {
    uint16_t dac_code[2];
    uint8_t amp_enable;  /* 0 = amplifiers disabled (safe) */
} ctl_out_t;

/* Everything a tick knows, for CSV, CAN and debugging. Q22 N / W / deg,
 * Q16 ohm, Q24 A. */
typedef struct {
    uint32_t tick;
    uint8_t mode;           /* the mode the supervisor admits after this
                             * tick (ctl_tick.c): OFF unless RUNNING */
    uint8_t fault;          /* first latched fault (sup_fault_t), 0 = none */
    uint8_t limits;
    uint8_t sup_state;      /* sup_state_t (set by ctl_tick) */
    uint32_t faults;        /* latched fault mask, bit n = sup_fault_t n */
    int32_t f_ref_q22;      /* force reference the force loop tracks */
    int32_t theta_ref_q22;
    int32_t fraw_q22[2];    /* calibrated, unfiltered */
    int32_t fm_q22[2];      /* filtered: what the controller uses */
    int32_t theta_q22;
    int32_t r_q16[2];       /* R the ceiling used (last trusted), -1 = none */
    int32_t r_fresh_q16[2]; /* this tick's V/I, -1 = not measurable */
    int32_t pmax_q22[2];
    int32_t p_diff_q22;
    int32_t p_as_q22;
    int32_t p_ao_q22;
    int32_t p_q22[2];       /* commanded power per wire */
    int32_t i_q24[2];       /* commanded current (after DAC quantisation) */
} tlm_snapshot_t;

#endif
