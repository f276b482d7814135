/* The emulated STM32G474 board: the firmware image as flashed
 * (smadrive.bin at 0x08000000), run from its reset vector on Unicorn's
 * Cortex-M4 with the chip's memory map (RM0440 2.2, table 4), the
 * peripherals the firmware touches modelled from ST's SVD and RM0440, and
 * every RAM byte tracked from a trap pattern. docs/firmware.md "Emulated
 * board" says what is modelled and what is not.
 *
 * Time: one instruction is one CPU cycle at 170 MHz (no cycle model:
 * wait states, pipeline and bus contention are not modelled). Peripheral
 * time (TIM2, IWDG, the ADC's and RCC's start-up delays, CAN bit times,
 * flash erase and program times) runs off that cycle count. */
#ifndef EMU_H
#define EMU_H

#include <stdint.h>
#include <stdio.h>

#include <unicorn/unicorn.h>

#include "emu_elf.h"
#include "emu_periph.h"

#define EMU_SYSCLK_HZ 170000000ULL
#define EMU_FLASH_BASE 0x08000000UL
#define EMU_FLASH_SIZE (512U * 1024U)
#define EMU_SRAM_BASE 0x20000000UL
#define EMU_SRAM_SIZE (96U * 1024U) /* SRAM1 80 KiB + SRAM2 16 KiB */
#define EMU_CCM_BASE 0x10000000UL
#define EMU_CCM_ALIAS 0x20018000UL /* CCM SRAM also right after SRAM2 */
#define EMU_CCM_SIZE (32U * 1024U)
/* The page of the system memory area holding OTP and the device
 * electronic signature (RM0440 "Device electronic signature"): read-only,
 * the 96-bit unique ID at 0x1FFF7590 (EMU_UID_ADDR), the rest erased OTP. */
#define EMU_SYSINFO_BASE 0x1FFF7000UL
#define EMU_SYSINFO_SIZE 0x1000U
#define EMU_UID_ADDR 0x1FFF7590UL
/* Trap pattern: every RAM halfword starts as 0xDEFE, UDF #254 in Thumb,
 * so code run from RAM nobody wrote stops at once even without the
 * tracking below. */
#define EMU_TRAP_BYTE0 0xFEU
#define EMU_TRAP_BYTE1 0xDEU

/* Why a run stopped. */
typedef enum {
    EMU_RUNNING = 0,
    EMU_STOP_TIME,     /* the requested time was reached */
    EMU_STOP_MARK,     /* a mark address was reached (emu_run_until) */
    EMU_STOP_FAIL,     /* a trap: emu.why says which */
} emu_stop_t;

/* Board-level reset causes, as RCC_CSR reports them (RM0440 7.4.29). */
typedef enum {
    EMU_RESET_POWER = 0,
    EMU_RESET_IWDG,
    EMU_RESET_SOFT,   /* SYSRESETREQ */
    EMU_RESET_PIN,
} emu_reset_t;

/* Counts for reports. */
typedef struct {
    uint64_t insns;        /* instructions executed (= cycles) */
    uint64_t idle_skipped; /* cycles skipped by the idle shortcut */
    uint64_t irqs;         /* exception entries */
    uint64_t resets;
    uint64_t ram_reads, ram_writes;
} emu_stats_t;

typedef struct emu {
    uc_engine *uc;
    uint8_t flash[EMU_FLASH_SIZE];
    uint8_t sram[EMU_SRAM_SIZE];
    uint8_t ccm[EMU_CCM_SIZE];
    uint8_t sysinfo[EMU_SYSINFO_SIZE]; /* OTP and the UID (EMU_SYSINFO_BASE) */
    /* One byte a RAM byte: nonzero once written since power-up. */
    uint8_t sram_w[EMU_SRAM_SIZE];
    uint8_t ccm_w[EMU_CCM_SIZE];
    emu_elf_t elf;
    emu_periph_t per;
    uint64_t cycles; /* since power-up */
    /* Exception state the harness keeps (Unicorn has no NVIC): the active
     * exception numbers, innermost last. */
    uint32_t active[8];
    uint32_t nactive;
    uint8_t exc_return;   /* a branch to EXC_RETURN seen: pop the frame */
    uint32_t exc_return_value;
    uint8_t fpu_checked;  /* CPACR was enabled before the first VFP op */
    /* The run loop. */
    uint64_t stop_at;     /* cycle at which the block hook stops the CPU */
    uint32_t resume_pc;   /* where the block hook stopped it */
    uint8_t idle_resume;  /* the next loop top is the resumed one */
    /* Faults the harness injects at the main loop's top (one-shot): a
     * stalled main loop (the thread runs no more; interrupts still do) and
     * a hard fault raised there. */
    uint64_t stall_at, hardfault_at;
    uint8_t thread_stalled;
    uint32_t pending_exc;
    uint32_t last_block;  /* start of the block being executed */
    uint32_t last_block_size;
    emu_stop_t stop;
    char why[768];
    char regs[200];       /* the core registers at the failure */
    int idle_shortcut;    /* skip idle main-loop passes (emu_run) */
    uint64_t loop_writes; /* non-stack RAM and peripheral writes since the last loop top */
    uint32_t idle_mark;   /* address of the main loop's top (hal_wdg_feed) */
    uint32_t main_lo, main_hi, stack_lo, stack_hi;
    uint64_t loop_tops;   /* passes of the main loop */
    uint64_t loop_reached_at, loop_reached_insns; /* first pass, since power-up */
    uint32_t mark;        /* emu_run_until's address, 0 = none */
    uint8_t mark_hit;
    uc_hook fpu_hook, mark_hook, idle_hook;
    uint8_t trace;
    emu_stats_t st;
} emu_t;

/* Creates the board, loads the image (the .bin as flashed; the ELF gives
 * the symbols and section bounds for reports and .noinit) and powers it
 * up. 0, or -1 with the reason in e->why. e must be zeroed by the caller
 * (it is large: allocate it). */
int emu_open(emu_t *e, const char *elf_path, const char *bin_path);
void emu_close(emu_t *e);

/* The emulated chip's unique ID (words as hal_uid returns them); emu_open
 * gives it emu_default_uid's. */
void emu_set_uid(emu_t *e, const uint32_t uid[3]);
void emu_default_uid(uint32_t out[3]);

/* Runs until cycle `until` (absolute), a failure, or the mark. */
emu_stop_t emu_run(emu_t *e, uint64_t until);

/* Resets the board as the cause says: core and peripherals to their reset
 * state, RAM kept (its contents and what is known written), flash kept. */
void emu_reset(emu_t *e, emu_reset_t cause);

/* Ends the flash operation in flight; cut: the power failed during it
 * (half an erased page's cells, the second word of a double word left). */
void emu_flash_finish(emu_t *e, int cut);
/* Power off and on (flash kept, an operation in flight cut, RAM lost). */
void emu_power_cycle(emu_t *e);

/* A failure: the run stops and e->why names the address, the symbol and
 * the caller. printf-style. */
void emu_fail(emu_t *e, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* RAM bytes known written (the harness's own stores: exception frames,
 * the message RAM's RX elements). */
void emu_mark_written(emu_t *e, uint32_t addr, uint32_t n);
/* The CPU's store of `size` bytes to the configuration pages (emu_flash.c:
 * programming when FLASH_CR.PG is set, a failure otherwise). */
void emu_flash_program(emu_t *e, uint32_t addr, uint32_t size, uint32_t value);
/* Raises a fault exception (3: HardFault) as the core would on a fault. */
void emu_take_fault(emu_t *e, uint32_t exc);
/* Stops emu_run with EMU_STOP_MARK whenever addr is reached (0: none). */
void emu_set_mark(emu_t *e, uint32_t addr);

/* "symbol+0xoff" for an address (static buffer, for messages). */
const char *emu_where(const emu_t *e, uint32_t addr);

#endif
