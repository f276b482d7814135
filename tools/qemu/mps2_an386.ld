/* QEMU mps2-an386 (Cortex-M4): code in the 4 MiB SSRAM at 0, data in the
 * SSRAM at 0x20000000 (QEMU hw/arm/mps2.c memory map). */
ENTRY(qh_reset)
MEMORY
{
    CODE (rwx) : ORIGIN = 0x00000000, LENGTH = 4M
    RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 1M
}
SECTIONS
{
    .vectors : { KEEP(*(.qh_vectors)) } > CODE
    /* The tick path first and contiguous: isr_cost.py restricts QEMU's
     * log to [_qh_tick_start, _qh_tick_end) with -dfilter. */
    .text : {
        _qh_tick_start = .;
        *(.text.qh_mark*)
        *libsma_app.a:*(.text .text.*)
        *libsma_core.a:*(.text .text.*)
        *libgcc.a:*(.text .text.*)
        /* The C library's string functions the core calls: from
         * libc_nano.a, or from libg_nano.a (its debugging build), which is
         * what the toolchain links for this image (-lg with nano.specs);
         * naming only libc_nano.a left memcpy and memset outside the range,
         * so QEMU did not log them and a tick's copy went uncounted. */
        *libc_nano.a:*memcpy*.o(.text .text.*)
        *libc_nano.a:*memset*.o(.text .text.*)
        *libc_nano.a:*memcmp*.o(.text .text.*)
        *libg_nano.a:*memcpy*.o(.text .text.*)
        *libg_nano.a:*memset*.o(.text .text.*)
        *libg_nano.a:*memcmp*.o(.text .text.*)
        *libg_nano.a:*memmove*.o(.text .text.*)
        *libc_nano.a:*memmove*.o(.text .text.*)
        _qh_tick_end = .;
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > CODE
    .ARM.exidx : { *(.ARM.exidx*) } > CODE
    .data : { . = ALIGN(4); _qh_sdata = .; *(.data .data.*) . = ALIGN(4); _qh_edata = .; } > RAM AT > CODE
    _qh_sidata = LOADADDR(.data);
    .bss (NOLOAD) : { . = ALIGN(4); _qh_sbss = .; *(.bss .bss.* COMMON .ccm_bss .ccm_bss.*) . = ALIGN(4); _qh_ebss = .; } > RAM
    .stack (NOLOAD) : { . = ALIGN(8); . = . + 16K; _qh_estack = .; } > RAM
}
