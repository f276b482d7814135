/* STM32G474RE: 512 KiB flash, 96 KiB SRAM (SRAM1 80 KiB + SRAM2 16 KiB,
 * contiguous), 32 KiB CCM SRAM on the I and D buses (RM0440 2.4, table 4;
 * DS12288 3.5). The control tick's code and data run from CCM SRAM: no
 * flash wait states, no ART cache misses in the 5 kHz path. */
ENTRY(Reset_Handler)

MEMORY
{
    /* The last 4 KiB (bank 2 pages 126-127 in dual-bank mode, 0x0807F000)
     * hold the two configuration slots (hal_flash_stm32g4.c): the image
     * can never grow into them. */
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 508K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 96K
    CCM   (rwx) : ORIGIN = 0x10000000, LENGTH = 32K
}

_stack_size = 4K;

SECTIONS
{
    .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

    /* The reset handler and its copy loops (startup.c S_BOOT): they run
     * before CCM and SRAM are initialised, so they are never claimed by a
     * pattern below. fw_report.py boot checks everything they reach. */
    .text_boot : { *(.text.boot .text.boot.*) . = ALIGN(4); } > FLASH

    /* Output sections claim input sections in script order, so the
     * configuration-time functions of the core are claimed for flash
     * first, then the tick path for CCM, then everything else for flash. */
    .text_cfg : {
        *libsma_core.a:*(.text.*_design .text.ctl_config_* .text.ctl_params_* .text.prm_*
                         .text.ctl_cfgbuf_init .text.ctl_cfgbuf_apply .text.s_fit
                         .text.s_round_q30 .text.sup_*_name)
        *(.text.isr_hard_fault_c)  /* the fault path stays in flash */
        *libsma_core.a:ctl_params.c.obj(.rodata .rodata.*)
        *libsma_core.a:ctl_config.c.obj(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    /* Tick path: the ISR glue (.text.isr_*), the core (less the functions
     * above), the helpers they call. Copied from flash by the reset
     * handler. */
    .ccm_text : {
        . = ALIGN(4);
        _sccm_text = .;
        *(.text.ADC1_2_IRQHandler .text.isr_*)
        *libsma_core.a:*(.text .text.* .rodata .rodata.*)
        *libgcc.a:*_aeabi_ldivmod.o(.text .text.*)
        *libgcc.a:*_aeabi_uldivmod.o(.text .text.*)
        *libgcc.a:*_divdi3.o(.text .text.*)
        *libgcc.a:*_udivdi3.o(.text .text.*)
        *libgcc.a:*_udivmoddi4.o(.text .text.*)
        *libgcc.a:*_dvmd_tls.o(.text .text.*)
        *libc_nano.a:*memcpy*.o(.text .text.*)
        *libc_nano.a:*memset*.o(.text .text.*)
        *libc_nano.a:*memcmp*.o(.text .text.*)
        *(.ccm_data .ccm_data.*)
        . = ALIGN(4);
        _eccm_text = .;
    } > CCM AT > FLASH
    _siccm_text = LOADADDR(.ccm_text);

    .text : {
        *(.text .text.*)
        *(.rodata .rodata.*)
        *(.glue_7) *(.glue_7t)
        KEEP(*(.init)) KEEP(*(.fini))
        . = ALIGN(4);
    } > FLASH
    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH
    /* ld --build-id=sha1's note (a hash of the linked image), kept in
     * flash for the answer to IDENTIFY: hal_id.c reads it at _sbuild_id as
     * a 16-byte note header and a 20-byte sha1. */
    .note.gnu.build-id : {
        . = ALIGN(4);
        _sbuild_id = .;
        KEEP(*(.note.gnu.build-id))
    } > FLASH
    ASSERT(SIZEOF(.note.gnu.build-id) == 36, "link with -Wl,--build-id=sha1: hal_id.c reads a 36-byte note")

    .ccm_bss (NOLOAD) : {
        . = ALIGN(4);
        _sccm_bss = .;
        *(.ccm_bss .ccm_bss.*)
        . = ALIGN(4);
        _eccm_bss = .;
    } > CCM

    .data : {
        . = ALIGN(4);
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > FLASH
    _sidata = LOADADDR(.data);

    .bss (NOLOAD) : {
        . = ALIGN(4);
        _sbss = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > RAM

    /* Survives a reset: the fault record. Not cleared by start-up. */
    .noinit (NOLOAD) : { . = ALIGN(4); *(.noinit .noinit.*) . = ALIGN(4); } > RAM

    .stack (NOLOAD) : {
        . = ALIGN(8);
        _sstack = .;
        . = . + _stack_size;
        . = ALIGN(8);
        _estack = .;
    } > RAM

    /DISCARD/ : { *(.ARM.attributes.discard) }
}
