# sma_record: runs host_sim scenarios and records, per tick, the core's
# inputs (ctl_cmd_t, ctl_raw_t) and outputs (ctl_out_t, tlm_snapshot_t),
# plus the compiled configuration, for the QEMU ISR-cost harness.
add_executable(sma_record sma_record.c)
target_link_libraries(sma_record PRIVATE sma_simlib)
target_compile_options(sma_record PRIVATE ${SMA_HOST_WARNINGS})
target_compile_definitions(sma_record PRIVATE _POSIX_C_SOURCE=200809L)
# Every call of isr_ctl_tick from host_sim goes through the recorder's
# __wrap_isr_ctl_tick.
target_link_options(sma_record PRIVATE -Wl,--wrap=isr_ctl_tick)
