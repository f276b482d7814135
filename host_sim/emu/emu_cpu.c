/* The emulated board's core: Unicorn's Cortex-M4 (opened as Thumb with the
 * M4 model: UC_MODE_MCLASS gives a Cortex-M33 in Unicorn 2.0.1), the
 * STM32G474's memories with the flash alias at 0 and the CCM alias after
 * SRAM2 (RM0440 2.2.2, table 4), trap-tracked RAM, and the exception
 * entry and return Unicorn does not have (ARMv7-M ARM B1.5.6-B1.5.8: the
 * 8-word frame, or 26 with the FP context, EXC_RETURN, PRIMASK, BASEPRI).
 *
 * The CPU always runs in Thread mode as Unicorn sees it (IPSR stays 0:
 * Unicorn's own exception exit would need the NVIC it lacks); the harness
 * keeps the active exceptions. A handler's return is its branch to an
 * EXC_RETURN value: the fetch from 0xFFFFFFxx is caught and the frame
 * popped. */
#include "emu.h"

#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "emu_cpu_int.h"
#include "emu_svd.h"

#define S_CFG_PAGES 0x0807F000UL /* the configuration store's two pages */
#define S_SCB_CPACR 0xE000ED88UL

void emu_fail(emu_t *e, const char *fmt, ...)
{
    if (e->stop == EMU_STOP_FAIL) {
        return; /* the first failure is the one reported */
    }
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    uint32_t pc = 0U, lr = 0U;
    uc_reg_read(e->uc, UC_ARM_REG_PC, &pc);
    uc_reg_read(e->uc, UC_ARM_REG_LR, &lr);
    char w1[96];
    snprintf(w1, sizeof w1, "%s", emu_where(e, pc));
    snprintf(e->why, sizeof e->why, "%s; pc 0x%08x (%s), caller lr 0x%08x (%s), block 0x%08x, cycle %llu",
             msg, pc, w1, lr, emu_where(e, lr & ~1U), e->last_block, (unsigned long long)e->cycles);
    e->stop = EMU_STOP_FAIL;
    uint32_t r[16];
    for (int i = 0; i < 13; ++i) {
        uc_reg_read(e->uc, UC_ARM_REG_R0 + i, &r[i]);
    }
    uc_reg_read(e->uc, UC_ARM_REG_SP, &r[13]);
    snprintf(e->regs, sizeof e->regs,
             "r0 %08x r1 %08x r2 %08x r3 %08x r4 %08x r5 %08x r6 %08x r7 %08x r8 %08x r9 %08x r10 %08x "
             "r11 %08x r12 %08x sp %08x",
             r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10], r[11], r[12], r[13]);
    uc_emu_stop(e->uc);
}

const char *emu_where(const emu_t *e, uint32_t addr)
{
    static char buf[96];
    const emu_sym_t *s = emu_elf_at(&e->elf, addr);
    if (s == NULL && addr < EMU_FLASH_SIZE) {
        s = emu_elf_at(&e->elf, addr + EMU_FLASH_BASE); /* the flash alias */
    }
    if (s == NULL) {
        snprintf(buf, sizeof buf, "?");
    } else {
        snprintf(buf, sizeof buf, "%s+0x%x", s->name, (unsigned)(addr - s->addr));
    }
    return buf;
}

/* The FPU: Unicorn does not enforce CPACR (ARMv7-M ARM B3.2.20), so the
 * first VFP instruction is checked here: CP10/CP11 must be enabled. */
static void s_hook_fpu(uc_engine *uc, uint64_t addr, uint32_t size, void *user)
{
    emu_t *e = user;
    if (e->fpu_checked != 0U || size != 4U) {
        return;
    }
    const uint8_t *p = emu_code_at(e, (uint32_t)addr);
    if (p == NULL) {
        return;
    }
    const uint16_t hw0 = (uint16_t)(p[0] | (p[1] << 8));
    const uint16_t hw1 = (uint16_t)(p[2] | (p[3] << 8));
    /* Coprocessor space (A5.3.18): 111x 11xx xxxx xxxx, coproc 10 or 11. */
    if ((hw0 & 0xEC00U) == 0xEC00U && ((hw1 >> 8) & 0xEU) == 0xAU) {
        e->fpu_checked = 1U;
        const uint32_t cpacr = emu_reg_get(e, S_SCB_CPACR);
        if (((cpacr >> 20) & 0xFU) != 0xFU) {
            emu_fail(e, "VFP instruction with the FPU disabled (CPACR 0x%08x)", cpacr);
        }
        uc_hook_del(uc, e->fpu_hook); /* checked once: the hook costs every instruction */
        e->fpu_hook = 0U;
    }
}

static bool s_hook_unmapped(uc_engine *uc, uc_mem_type type, uint64_t addr, int size,
                            int64_t value, void *user)
{
    (void)uc, (void)size, (void)value;
    emu_t *e = user;
    if (type == UC_MEM_FETCH_UNMAPPED && addr >= 0xFFFFFF00ULL && e->nactive > 0U) {
        e->exc_return = 1U;
        e->exc_return_value = (uint32_t)addr | 1U;
        uc_emu_stop(e->uc);
        return false;
    }
    const char *what = type == UC_MEM_FETCH_UNMAPPED ? "fetch from"
                       : type == UC_MEM_WRITE_UNMAPPED ? "write to"
                       : type == UC_MEM_WRITE_PROT ? "write to read-only"
                       : type == UC_MEM_FETCH_PROT ? "fetch from non-executable"
                                                   : "read from";
    emu_fail(e, "%s unmapped address 0x%08x (%d bytes)", what, (unsigned)addr, size);
    return false;
}

static void s_hook_intr(uc_engine *uc, uint32_t intno, void *user)
{
    emu_t *e = user;
    uint32_t pc = 0U;
    uc_reg_read(uc, UC_ARM_REG_PC, &pc);
    /* A prefetch abort at an EXC_RETURN address: the system region is
     * execute-never, so a handler's return lands here. */
    if ((pc & 0xFFFFFF00U) == 0xFFFFFF00U && e->nactive > 0U) {
        e->exc_return = 1U;
        e->exc_return_value = pc | 1U;
        uc_emu_stop(uc);
        return;
    }
    const uint8_t *p = emu_code_at(e, pc);
    const unsigned hw = p != NULL ? (unsigned)(p[0] | (p[1] << 8)) : 0U;
    emu_fail(e, "CPU exception %u (%s) at an instruction 0x%04x", intno,
             intno == 1U ? "undefined instruction" : intno == 2U ? "SVC" : intno == 3U ? "prefetch abort"
             : intno == 4U ? "data abort" : intno == 7U ? "breakpoint" : "other", hw);
}

/* uc_hook_add takes any callback as void *: the function pointer's bytes
 * copied, not a cast ISO C does not define. */
uc_err emu_hook_add(emu_t *e, uc_hook *h, int type, emu_fn_t fn, uint64_t begin, uint64_t end)
{
    void *cb = NULL;
    _Static_assert(sizeof cb == sizeof fn, "function and object pointers of one size");
    memcpy(&cb, &fn, sizeof cb);
    return uc_hook_add(e->uc, h, type, cb, e, begin, end);
}

/* The main loop's top (its call of hal_wdg_feed): a pass since the last
 * one that changed nothing outside the stack and wrote no peripheral but
 * the watchdog's key is idle; so will every pass be until a peripheral
 * event (a tick, a frame, a flash operation's end), and emu_run skips to
 * it. */
static void s_hook_idle(uc_engine *uc, uint64_t addr, uint32_t size, void *user)
{
    (void)addr, (void)size;
    emu_t *e = user;
    uint32_t lr = 0U;
    uc_reg_read(uc, UC_ARM_REG_LR, &lr);
    lr &= ~1U;
    if (lr < e->main_lo || lr >= e->main_hi || e->nactive != 0U) {
        return;
    }
    if (e->stall_at != 0U && e->cycles >= e->stall_at) {
        e->stall_at = 0U;
        e->thread_stalled = 1U;
        uc_emu_stop(uc);
        return;
    }
    if (e->hardfault_at != 0U && e->cycles >= e->hardfault_at) {
        /* A precise bus fault escalated to HardFault (ARMv7-M ARM B3.2.15,
         * B3.2.16): CFSR.PRECISERR and BFARVALID, BFAR the address,
         * HFSR.FORCED. */
        e->hardfault_at = 0U;
        e->pending_exc = 3U;
        emu_periph_set_fault_regs(e, (1U << 9) | (1U << 15), 0x60000000U, 1U << 30);
        uc_emu_stop(uc);
        return;
    }
    if (e->idle_resume != 0U) {
        e->idle_resume = 0U; /* the pass that resumes after a skip */
        return;
    }
    e->loop_tops++;
    if (e->loop_tops == 1U && e->loop_reached_at == 0U) {
        e->loop_reached_at = e->cycles;
        e->loop_reached_insns = e->st.insns;
    }
    if (e->loop_writes == 0U && e->idle_shortcut != 0) {
        e->per.idle_hit = 1U;
        uc_emu_stop(uc);
    }
    e->loop_writes = 0U;
}

static void s_hook_mark(uc_engine *uc, uint64_t addr, uint32_t size, void *user)
{
    (void)size;
    emu_t *e = user;
    if ((uint32_t)addr == e->mark) {
        e->mark_hit = 1U;
        uc_emu_stop(uc);
    }
}

void emu_set_mark(emu_t *e, uint32_t addr)
{
    if (e->mark_hook != 0U) {
        uc_hook_del(e->uc, e->mark_hook);
        e->mark_hook = 0U;
    }
    e->mark = addr;
    if (addr != 0U) {
        emu_hook_add(e, &e->mark_hook, UC_HOOK_CODE, (emu_fn_t)s_hook_mark, addr, addr);
    }
    /* Hooks bind at translation: drop what was translated. */
    uc_ctl(e->uc, UC_CTL_WRITE(UC_CTL_TB_FLUSH, 0));
}

static void s_map(emu_t *e, uint64_t addr, size_t size, uint32_t perms, void *ptr)
{
    const uc_err err = uc_mem_map_ptr(e->uc, addr, size, perms, ptr);
    if (err != UC_ERR_OK) {
        emu_fail(e, "mapping 0x%08llx: %s", (unsigned long long)addr, uc_strerror(err));
    }
}

static void s_cfg_pages_write(uc_engine *uc, uint64_t off, unsigned size, uint64_t value, void *user);
static uint64_t s_cfg_pages_read(uc_engine *uc, uint64_t off, unsigned size, void *user)
{
    (void)uc;
    emu_t *e = user;
    uint64_t v = 0U;
    memcpy(&v, &e->flash[S_CFG_PAGES - EMU_FLASH_BASE + off], size);
    return v;
}

static void s_cfg_pages_write(uc_engine *uc, uint64_t off, unsigned size, uint64_t value, void *user)
{
    (void)uc;
    emu_flash_program(user, (uint32_t)(S_CFG_PAGES + off), size, (uint32_t)value);
}

void emu_default_uid(uint32_t out[3])
{
    /* Wafer X = 1, Y = 1, wafer 1, lot "SMAE" (smadrive emulated): never
     * a real chip's lot. */
    out[0] = 0x00010001U;
    out[1] = 0x00000001U;
    out[2] = 0x45414D53U;
}

void emu_set_uid(emu_t *e, const uint32_t uid[3])
{
    memcpy(&e->sysinfo[EMU_UID_ADDR - EMU_SYSINFO_BASE], uid, 3U * sizeof uid[0]);
}

int emu_open(emu_t *e, const char *elf_path, const char *bin_path)
{
    char err[256];
    if (emu_elf_load(&e->elf, elf_path, err, sizeof err) != 0) {
        snprintf(e->why, sizeof e->why, "%s", err);
        return -1;
    }
    FILE *f = fopen(bin_path, "rb");
    if (f == NULL) {
        snprintf(e->why, sizeof e->why, "cannot open image %s", bin_path);
        return -1;
    }
    memset(e->flash, 0xFF, sizeof e->flash); /* erased flash */
    const size_t n = fread(e->flash, 1, sizeof e->flash, f);
    const int more = fgetc(f) != EOF;
    fclose(f);
    if (n < 8U || more || n > S_CFG_PAGES - EMU_FLASH_BASE) {
        snprintf(e->why, sizeof e->why, "%s: %zu bytes is not an image for 0x08000000..0x0807F000", bin_path, n);
        return -1;
    }
    if (uc_open(UC_ARCH_ARM, UC_MODE_THUMB, &e->uc) != UC_ERR_OK ||
        uc_ctl_set_cpu_model(e->uc, UC_CPU_ARM_CORTEX_M4) != UC_ERR_OK) {
        snprintf(e->why, sizeof e->why, "unicorn: cannot open a Cortex-M4");
        return -1;
    }
    const uint32_t rx = UC_PROT_READ | UC_PROT_EXEC, rwx = UC_PROT_ALL;
    const size_t code = S_CFG_PAGES - EMU_FLASH_BASE;
    s_map(e, EMU_FLASH_BASE, code, rx, e->flash);
    s_map(e, 0U, code, rx, e->flash); /* boot from main flash: the alias at 0 */
    uc_mmio_map(e->uc, S_CFG_PAGES, EMU_FLASH_SIZE - code, s_cfg_pages_read, e, s_cfg_pages_write, e);
    emu_trap_fill(e);
    s_map(e, EMU_SRAM_BASE, EMU_SRAM_SIZE, rwx, e->sram);
    s_map(e, EMU_CCM_BASE, EMU_CCM_SIZE, rwx, e->ccm);
    s_map(e, EMU_CCM_ALIAS, EMU_CCM_SIZE, rwx, e->ccm);
    memset(e->sysinfo, 0xFF, sizeof e->sysinfo); /* OTP erased */
    uint32_t uid[3];
    emu_default_uid(uid);
    emu_set_uid(e, uid);
    s_map(e, EMU_SYSINFO_BASE, EMU_SYSINFO_SIZE, UC_PROT_READ, e->sysinfo);
    if (e->stop == EMU_STOP_FAIL || emu_periph_map(e) != 0) {
        return -1;
    }
    uc_hook h;
    emu_mem_hooks(e);
    emu_hook_add(e, &h, UC_HOOK_MEM_UNMAPPED | UC_HOOK_MEM_PROT, (emu_fn_t)s_hook_unmapped, 1, 0);
    emu_hook_add(e, &h, UC_HOOK_INTR, (emu_fn_t)s_hook_intr, 1, 0);
    /* The FPU check hooks every instruction until the first VFP one. */
    emu_hook_add(e, &e->fpu_hook, UC_HOOK_CODE, (emu_fn_t)s_hook_fpu, 1, 0);
    e->trace = (uint8_t)(getenv("SMA_EMU_TRACE") != NULL); /* each CPU start on stderr */
    e->idle_mark = emu_elf_addr(&e->elf, "hal_wdg_feed");
    const uint32_t main_at = emu_elf_addr(&e->elf, "main");
    const emu_sym_t *ms = emu_elf_at(&e->elf, main_at);
    const emu_sec_t *stk = emu_elf_sec(&e->elf, ".stack");
    if (e->idle_mark == 0U || ms == NULL || stk == NULL) {
        snprintf(e->why, sizeof e->why, "%s: no hal_wdg_feed, main or .stack: not a smadrive image", elf_path);
        return -1;
    }
    e->main_lo = ms->addr;
    e->main_hi = ms->addr + ms->size;
    e->stack_lo = stk->addr;
    e->stack_hi = stk->addr + stk->size;
    emu_hook_add(e, &e->idle_hook, UC_HOOK_CODE, (emu_fn_t)s_hook_idle, e->idle_mark, e->idle_mark);
    /* The board's wiring at rest (docs/firmware.md pin map): the e-stop's
     * NC contact closed (PC12 low), the limit switches open (their
     * pull-ups read high: not hit). */
    e->per.gpioc_drive = 1U << 12;
    e->per.gpioc_in = 0U;
    emu_reset(e, EMU_RESET_POWER);
    return e->stop == EMU_STOP_FAIL ? -1 : 0;
}

void emu_close(emu_t *e)
{
    if (e->uc != NULL) {
        uc_close(e->uc);
        e->uc = NULL;
    }
    emu_elf_free(&e->elf);
}

/* Reset (B1.5.5 TakeReset): SP and PC from the vector table at 0 (the
 * flash alias), Thread mode, PRIMASK and BASEPRI clear, FPU off. */
void emu_reset(emu_t *e, emu_reset_t cause)
{
    uint32_t sp = 0U, pc = 0U, zero = 0U, xpsr = 1U << 24;
    memcpy(&sp, &e->flash[0], 4);
    memcpy(&pc, &e->flash[4], 4);
    for (int r = UC_ARM_REG_R0; r <= UC_ARM_REG_R12; ++r) {
        uc_reg_write(e->uc, r, &zero);
    }
    uc_reg_write(e->uc, UC_ARM_REG_PRIMASK, &zero);
    uc_reg_write(e->uc, UC_ARM_REG_BASEPRI, &zero);
    uc_reg_write(e->uc, UC_ARM_REG_CONTROL, &zero);
    uc_reg_write(e->uc, UC_ARM_REG_XPSR, &xpsr);
    const uint32_t lr = 0xFFFFFFFFU;
    uc_reg_write(e->uc, UC_ARM_REG_LR, &lr);
    uc_reg_write(e->uc, UC_ARM_REG_SP, &sp);
    uc_reg_write(e->uc, UC_ARM_REG_PC, &pc);
    e->nactive = 0U;
    e->exc_return = 0U;
    e->fpu_checked = 0U;
    e->thread_stalled = 0U;
    e->pending_exc = 0U;
    e->per.reset_cause = (uint8_t)cause;
    emu_periph_reset(e, cause == EMU_RESET_POWER);
    if ((pc & 1U) == 0U || sp == 0xFFFFFFFFU) {
        emu_fail(e, "no image: reset vector 0x%08x, initial SP 0x%08x", pc, sp);
    }
    /* Every exception's vector (16 system + 102 IRQs, RM0440 table 97) is a
     * Thumb address in flash or in CCM (the tick's handler runs from there;
     * its bytes are checked when it runs): an empty slot (0) would take an
     * unexpected exception to the flash alias's first word, the initial SP. */
    for (uint32_t i = 1U; cause == EMU_RESET_POWER && i < 16U + 102U && e->stop != EMU_STOP_FAIL; ++i) {
        uint32_t v = 0U;
        memcpy(&v, &e->flash[4U * i], 4);
        const uint32_t a = v & ~1U;
        const int in_flash = a >= EMU_FLASH_BASE && a < EMU_FLASH_BASE + EMU_FLASH_SIZE;
        const int in_ccm = a >= EMU_CCM_BASE && a < EMU_CCM_BASE + EMU_CCM_SIZE;
        if ((v & 1U) == 0U || !(in_flash || in_ccm)) {
            emu_fail(e, "vector %u is 0x%08x: not a Thumb handler in flash or CCM", i, v);
        }
    }
    if (cause != EMU_RESET_POWER) {
        e->st.resets++;
    }
}

/* Power off and on: an operation on the flash is cut (emu_flash.c), the
 * RAM loses its contents (back to the trap pattern, nothing known
 * written, .noinit included), then a power-on reset. */
void emu_power_cycle(emu_t *e)
{
    if (e->per.flash_op != 0U) {
        emu_flash_finish(e, 1);
    }
    emu_trap_fill(e);
    memset(e->per.mram_w, 0, sizeof e->per.mram_w);
    uc_ctl(e->uc, UC_CTL_WRITE(UC_CTL_TB_FLUSH, 0));
    emu_reset(e, EMU_RESET_POWER);
    e->st.resets++;
}

emu_stop_t emu_run(emu_t *e, uint64_t until)
{
    while (e->stop != EMU_STOP_FAIL && e->cycles < until) {
        emu_periph_advance(e);
        if (e->stop == EMU_STOP_FAIL || e->per.reset_req != 0U) {
            if (e->per.reset_req != 0U) {
                const emu_reset_t c = (emu_reset_t)e->per.reset_req_cause;
                e->per.reset_req = 0U;
                emu_reset(e, c);
            }
            continue;
        }
        uint32_t primask = 0U, basepri = 0U;
        uc_reg_read(e->uc, UC_ARM_REG_PRIMASK, &primask);
        uc_reg_read(e->uc, UC_ARM_REG_BASEPRI, &basepri);
        if (e->pending_exc != 0U) {
            const uint32_t f = e->pending_exc;
            e->pending_exc = 0U;
            emu_exc_enter(e, f);
            continue;
        }
        const uint32_t exc = emu_periph_irq_to_take(e, primask, basepri, emu_exc_prio(e));
        if (exc != 0U) {
            emu_periph_irq_taken(e, exc);
            emu_exc_enter(e, exc);
            continue;
        }
        uint64_t next = emu_periph_next_event(e);
        if (next > until) {
            next = until;
        }
        if (e->thread_stalled != 0U && e->nactive == 0U) {
            /* The stalled main loop runs nothing: time goes to the next
             * event (an interrupt, the watchdog). */
            e->cycles = next > e->cycles ? next : e->cycles + 1U;
            continue;
        }
        /* While an interrupt waits on PRIMASK, return every block to see
         * it unmasked (CPSIE / MSR PRIMASK) as soon as it is. */
        e->stop_at = e->per.irq_waiting != 0U ? e->cycles + 1U : next;
        if (e->stop_at <= e->cycles) {
            e->stop_at = e->cycles + 1U;
        }
        uint32_t pc = 0U;
        uc_reg_read(e->uc, UC_ARM_REG_PC, &pc);
        if (e->trace != 0U) {
            uint32_t r0 = 0U;
            uc_reg_read(e->uc, UC_ARM_REG_R0, &r0);
            fprintf(stderr, "start pc %08x last_block %08x+%u cycle %llu r0 %08x\n", pc, e->last_block,
                    e->last_block_size, (unsigned long long)e->cycles, r0);
        }
        e->resume_pc = 0U;
        const uc_err err = uc_emu_start(e->uc, pc | 1U, 0xFFFFFFFFFFFFFFFFULL, 0, 0);
        if (e->resume_pc != 0U && e->exc_return == 0U && e->stop != EMU_STOP_FAIL) {
            const uint32_t rp = e->resume_pc | 1U;
            uc_reg_write(e->uc, UC_ARM_REG_PC, &rp);
        }
        if (e->exc_return != 0U) {
            emu_exc_return(e);
            continue;
        }
        if (err != UC_ERR_OK && e->stop != EMU_STOP_FAIL) {
            uc_reg_read(e->uc, UC_ARM_REG_PC, &pc);
            emu_fail(e, "unicorn: %s", uc_strerror(err));
        }
        if (e->idle_shortcut != 0 && e->per.idle_hit != 0U) {
            e->per.idle_hit = 0U;
            e->idle_resume = 1U;
            const uint64_t t = emu_periph_next_event(e);
            if (t != UINT64_MAX && t > e->cycles && t <= until) {
                e->st.idle_skipped += t - e->cycles;
                e->cycles = t;
            }
        }
        if (e->mark_hit != 0U) {
            e->mark_hit = 0U;
            return EMU_STOP_MARK;
        }
    }
    return e->stop == EMU_STOP_FAIL ? EMU_STOP_FAIL : EMU_STOP_TIME;
}
