/* The board-independent body of the control interrupt: configuration and
 * command pick-up, the core's tick (isr_ctl_tick: control law under the
 * supervisor), the telemetry post. The STM32 interrupt handler
 * (app_isr_stm32.c) wraps it with the ADC, encoder, DAC, GPIO and
 * cycle-counter accesses; the QEMU cost harness (tools/qemu) runs this very
 * function. */
#ifndef APP_TICK_H
#define APP_TICK_H

#include <stdatomic.h>
#include <stdint.h>

#include "ctl_cfgbuf.h"
#include "ctl_tick.h"
#include "svc_cmd.h"
#include "tlm_ring.h"

typedef struct {
    /* The fields the tick reads and writes every time first, the large
     * arrays after them: each of those scalars, up to the ring's indices,
     * lies within a load's 12-bit immediate offset of &g_app, so the tick
     * reaches them all from one base register (docs/firmware.md, "ISR
     * cost"). */
    /* First, and the tick's first access: GCC takes an atomic's address as
     * a constant of its own, and this one is &g_app itself, the base. */
    atomic_uint cmd_active;
    /* The bus's command state (firmware/service/svc_cmd.h), for its
     * waveform generator: the tick plays b->wave (isr_svc_cmd_ref_q22) and
     * touches nothing else of it. A plain pointer set once before the
     * first tick (app_attach_bus); NULL = no generator. */
    svc_cmd_t *bus;
    const app_tlm_t *last_rec; /* the last tick's record (ring slot or scratch):
                                * the replay stream's keyframe reads its command */
    /* The last tick's cycles and the period side by side: the handler's
     * overrun test reads both with one LDRD. */
    uint32_t cycles_last;
    uint32_t isr_period_cycles; /* core clock cycles per tick (board) */
    uint32_t cycles_max;
    ctl_cmd_t cmd_slot[2];     /* published by the main loop, read by the ISR */
    ctl_cfgbuf_t cfg;          /* its index and generations first */
    tlm_ring_t ring;           /* its indices first */
    ctl_core_t core;
    app_tlm_t scratch;         /* the tick's record when the ring is full */
} app_t;

extern app_t g_app;

/* Main loop. boot_flags: SUP_BOOT_* from the reset cause. Returns the
 * parameter set's validation result. */
prm_err_t app_init(const ctl_params_t *p, uint8_t boot_flags, int *bad_key);
/* Before the first tick: the board whose waveform generator the tick plays. */
void app_attach_bus(svc_cmd_t *b);
/* Publish a whole command (mode, reference, request, link, keepalive). */
void app_set_cmd(const ctl_cmd_t *cmd);

/* ISR: one tick. */
void isr_app_tick(const ctl_raw_t *raw, ctl_out_t *out);

#endif
