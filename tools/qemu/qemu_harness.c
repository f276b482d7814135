/* ISR-cost and bit-identity harness for QEMU's mps2-an386 (Cortex-M4).
 * Reads rec.bin (tools/qemu/host/rec_format.h) through semihosting, runs
 * the firmware's tick body isr_app_tick() -- the core built exactly as for
 * the board -- on every recorded tick, between two marker calls that
 * tools/qemu/isr_cost.py finds in QEMU's execution log, and compares the
 * outputs and telemetry byte for byte with the host build's. Prints one
 * summary line and exits 0 (all identical) or 1 through semihosting. */
#include <stdint.h>
#include <string.h>

#include "app_tick.h"
#include "rec_format.h"
#include "rec_sweep.h"

/* ---- semihosting (ARM DUI 0471 "Semihosting operations") ---- */
#define SH_OPEN 0x01U
#define SH_CLOSE 0x02U
#define SH_WRITE0 0x04U
#define SH_READ 0x06U
#define SH_EXIT 0x18U
#define SH_ADP_EXIT_OK 0x20026U    /* ADP_Stopped_ApplicationExit */
#define SH_ADP_EXIT_ERR 0x20023U   /* ADP_Stopped_RunTimeErrorUnknown */

static uint32_t s_sh(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

static void s_puts(const char *s)
{
    (void)s_sh(SH_WRITE0, s);
}

static void s_putu(uint32_t v)
{
    char b[12];
    int i = 11;
    b[i] = '\0';
    do {
        b[--i] = (char)('0' + (v % 10U));
        v /= 10U;
    } while (v != 0U && i > 0);
    s_puts(&b[i]);
}

static __attribute__((noreturn)) void s_exit(int ok)
{
    (void)s_sh(SH_EXIT, (const void *)(uintptr_t)(ok ? SH_ADP_EXIT_OK : SH_ADP_EXIT_ERR));
    for (;;) {
    }
}

static uint32_t s_fd;

static int s_read(void *dst, uint32_t n)
{
    uint32_t a[3] = {s_fd, (uint32_t)(uintptr_t)dst, n};
    return s_sh(SH_READ, a) == 0U ? 0 : -1; /* returns bytes NOT read */
}

/* Harness-side copies and compares that stay outside the logged range
 * (memset/memcpy are in it, for the tick's own calls). */
static void s_zero(void *p, uint32_t n)
{
    volatile uint8_t *b = p;
    for (uint32_t i = 0; i < n; ++i) {
        b[i] = 0U;
    }
}

static int s_differ(const void *a, const void *b, uint32_t n)
{
    const volatile uint8_t *x = a;
    const volatile uint8_t *y = b;
    for (uint32_t i = 0; i < n; ++i) {
        if (x[i] != y[i]) {
            return 1;
        }
    }
    return 0;
}

/* ---- markers: the log parser counts what runs between them ---- */
void qh_mark_begin(void);
void qh_mark_end(void);
__attribute__((noinline)) void qh_mark_begin(void)
{
    __asm__ volatile("" ::: "memory");
}
__attribute__((noinline)) void qh_mark_end(void)
{
    __asm__ volatile("" ::: "memory");
}

int qh_main(void);

int qh_main(void)
{
    static const char path[] = "rec.bin";
    uint32_t oa[3] = {(uint32_t)(uintptr_t)path, 1U /* "rb" */, sizeof path - 1U};
    s_fd = s_sh(SH_OPEN, oa);
    if (s_fd == 0xFFFFFFFFUL) {
        s_puts("qemu_harness: cannot open rec.bin\n");
        s_exit(0);
    }
    rec_header_t h;
    if (s_read(&h, sizeof h) != 0 || h.magic != REC_MAGIC || h.version != REC_VERSION ||
        h.sz_cfg != sizeof(ctl_cfg_t) || h.sz_cmd != sizeof(ctl_cmd_t) ||
        h.sz_raw != sizeof(ctl_raw_t) || h.sz_out != sizeof(ctl_out_t) ||
        h.sz_tlm != sizeof(tlm_snapshot_t)) {
        s_puts("qemu_harness: recording header or struct sizes do not match\n");
        s_exit(0);
    }
    ctl_params_t p;
    ctl_params_defaults(&p);
    int bad = -1;
    (void)app_init(&p, 0U, &bad);
    /* The host's compiled configuration, byte for byte (so libm
     * differences at configuration time cannot hide in the comparison). */
    static ctl_cfg_t cfg;
    if (s_read(&cfg, sizeof cfg) != 0) {
        s_exit(0);
    }
    g_app.cfg.slot[0] = cfg;
    atomic_store(&g_app.cfg.active, 0U);
    /* The board's command side, attached as main.c attaches it: the tick
     * runs the waveform generator and the sweep (idle unless the recording
     * names a program or a schedule) exactly as on the board. */
    static svc_cmd_t bus;
    svc_cmd_init(&bus, 1U, 1U, cfg.rate_hz, &p, &g_app.cfg);
    if (h.wave_shape != 0U &&
        ctl_wave_load_one(&bus.wave, (uint8_t)h.wave_shape, h.wave_amp_q22, h.wave_off_q22,
                          h.wave_ticks) != CTL_WAVE_OK) {
        s_puts("qemu_harness: board_wave refused\n");
        s_exit(0);
    }
    app_attach_bus(&bus);

    uint32_t mismatches = 0U, first = 0xFFFFFFFFUL;
    for (uint32_t k = 0; k < h.n_ticks; ++k) {
        static ctl_cmd_t cmd;
        static ctl_raw_t raw;
        static ctl_out_t want_out, out;
        static tlm_snapshot_t want_tlm;
        if (s_read(&cmd, sizeof cmd) != 0 || s_read(&raw, sizeof raw) != 0 ||
            s_read(&want_out, sizeof want_out) != 0 || s_read(&want_tlm, sizeof want_tlm) != 0) {
            s_puts("qemu_harness: short recording\n");
            s_exit(0);
        }
        /* A recorded sweep reaches the board between the ticks where the
         * host's did (sma_record --sweep): main-loop work, outside the
         * markers. */
        if (h.sweep_n != 0U && k == h.sweep_tick && rec_sweep_load(&h, &bus.sweep) != 0) {
            s_puts("qemu_harness: sweep refused\n");
            s_exit(0);
        }
        /* The main loop's part, inline: publish the command (app_set_cmd's
         * scheme) without calling into the logged range. */
        {
            const unsigned cur = atomic_load(&g_app.cmd_active);
            volatile uint8_t *d = (volatile uint8_t *)&g_app.cmd_slot[cur ^ 1U];
            const uint8_t *src = (const uint8_t *)&cmd;
            for (uint32_t i = 0; i < sizeof cmd; ++i) {
                d[i] = src[i];
            }
            atomic_store(&g_app.cmd_active, cur ^ 1U);
        }
        s_zero(&out, sizeof out);
        /* The slot the tick will fill, zeroed as the recorder zeroes. */
        tlm_snapshot_t *slot =
            &g_app.ring.rec[atomic_load(&g_app.ring.head) % TLM_RING_LEN].tlm;
        s_zero(slot, sizeof *slot);
        qh_mark_begin();
        isr_app_tick(&raw, &out);
        qh_mark_end();
        /* The tick posted into *slot; empty the ring by index. */
        const unsigned head = atomic_load(&g_app.ring.head);
        const int posted = head != atomic_load(&g_app.ring.tail);
        atomic_store(&g_app.ring.tail, head);
        if (!posted || s_differ(&out, &want_out, sizeof out) ||
            s_differ(slot, &want_tlm, sizeof want_tlm)) {
            if (mismatches++ == 0U) {
                first = k;
            }
        }
    }
    s_puts("qemu_harness: ticks ");
    s_putu(h.n_ticks);
    s_puts(" mismatches ");
    s_putu(mismatches);
    if (mismatches != 0U) {
        s_puts(" first ");
        s_putu(first);
    }
    s_puts("\n");
    s_exit(mismatches == 0U);
}

/* ---- start-up ---- */
extern uint32_t _qh_estack, _qh_sidata, _qh_sdata, _qh_edata, _qh_sbss, _qh_ebss;
void qh_reset(void);
void qh_fault(void);

void qh_fault(void)
{
    s_puts("qemu_harness: fault\n");
    s_exit(0);
}

__attribute__((section(".qh_vectors"), used)) static const uintptr_t s_vec[16] = {
    (uintptr_t)&_qh_estack, (uintptr_t)qh_reset, (uintptr_t)qh_fault, (uintptr_t)qh_fault,
    (uintptr_t)qh_fault,    (uintptr_t)qh_fault, (uintptr_t)qh_fault, 0, 0, 0, 0,
    (uintptr_t)qh_fault,    (uintptr_t)qh_fault, 0, (uintptr_t)qh_fault, (uintptr_t)qh_fault};

void qh_reset(void)
{
    for (uint32_t *d = &_qh_sdata, *s = &_qh_sidata; d < &_qh_edata;) {
        *d++ = *s++;
    }
    for (uint32_t *d = &_qh_sbss; d < &_qh_ebss;) {
        *d++ = 0U;
    }
    /* FPU on (CPACR CP10/CP11): configuration code is hard-float. */
    *(volatile uint32_t *)(uintptr_t)0xE000ED88UL |= 0xFUL << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    (void)qh_main();
    s_exit(0);
}
