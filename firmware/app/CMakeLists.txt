# Firmware for the reference board (STM32G474RE, docs/firmware.md): target preset only.
set(SMA_HAL_DIR ${CMAKE_SOURCE_DIR}/hal/stm32g4)
set(Python3_EXECUTABLE /usr/bin/python3) # Debian's, as the other tools

add_library(sma_hal_stm32g4 STATIC
  ${SMA_HAL_DIR}/hal_adc.c ${SMA_HAL_DIR}/hal_can.c ${SMA_HAL_DIR}/hal_clock.c
  ${SMA_HAL_DIR}/hal_dac.c ${SMA_HAL_DIR}/hal_enc.c ${SMA_HAL_DIR}/hal_fault.c
  ${SMA_HAL_DIR}/hal_gpio.c ${SMA_HAL_DIR}/hal_wdg.c ${SMA_HAL_DIR}/hal_flash_stm32g4.c
  ${SMA_HAL_DIR}/hal_irq.c ${SMA_HAL_DIR}/hal_id.c)
target_include_directories(sma_hal_stm32g4 PUBLIC ${SMA_HAL_DIR} ${CMAKE_SOURCE_DIR}/hal/include)
target_compile_options(sma_hal_stm32g4 PRIVATE ${SMA_WARNINGS})

# Board-independent part of the ISR and the telemetry ring (also run by the
# QEMU cost harness); the board service and the protocol under it
# (firmware/CMakeLists.txt) are shared with host_sim.
target_compile_definitions(sma_app PRIVATE SMA_TARGET_STM32G4)

# The reset handler's copy loops run before CCM holds code: they must not
# become calls of memcpy/memset, which live in CCM (startup.c).
add_library(sma_startup OBJECT ${SMA_HAL_DIR}/startup.c)
target_link_libraries(sma_startup PRIVATE sma_hal_stm32g4)
target_compile_options(sma_startup PRIVATE ${SMA_WARNINGS} -fno-tree-loop-distribute-patterns)

# The image (startup object as argument: the boot checks' probe below links
# the one without the flag).
function(sma_firmware_image name startup)
  add_executable(${name} main.c app_isr_stm32.c $<TARGET_OBJECTS:${startup}>
    ${CMAKE_SOURCE_DIR}/firmware/config/cfg_store.c ${CMAKE_SOURCE_DIR}/firmware/config/cal_proc.c
)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/firmware/config)
  set_target_properties(${name} PROPERTIES SUFFIX ".elf")
  target_link_libraries(${name} PRIVATE sma_service sma_app sma_hal_stm32g4 sma_core m)
  target_compile_options(${name} PRIVATE ${SMA_WARNINGS})
  target_link_options(${name} PRIVATE -T${SMA_HAL_DIR}/stm32g474re.ld
    -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${name}.map -Wl,--print-memory-usage -Wl,--build-id=sha1)
  set_target_properties(${name} PROPERTIES LINK_DEPENDS ${SMA_HAL_DIR}/stm32g474re.ld)
endfunction()
sma_firmware_image(smadrive sma_startup)

set(SMA_FW_REPORT ${CMAKE_SOURCE_DIR}/tools/firmware/fw_report.py)
add_custom_command(TARGET smadrive POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:smadrive> ${CMAKE_CURRENT_BINARY_DIR}/smadrive.bin
  COMMAND ${CMAKE_OBJCOPY} -O ihex $<TARGET_FILE:smadrive> ${CMAKE_CURRENT_BINARY_DIR}/smadrive.hex
  COMMAND ${Python3_EXECUTABLE} ${SMA_FW_REPORT} report --elf $<TARGET_FILE:smadrive>
          --objdir ${CMAKE_BINARY_DIR} --out ${CMAKE_CURRENT_BINARY_DIR}/smadrive.report.txt
  COMMENT "smadrive: .bin, .hex, size and stack report"
  VERBATIM)

# (enable_testing() is called at the top level)
# No floating point in the tick path: every function reachable from the
# control ISR in the linked image (ctl_step and all it calls).
add_test(NAME fw_float_check COMMAND ${Python3_EXECUTABLE} ${SMA_FW_REPORT} float
         --elf $<TARGET_FILE:smadrive> --root ADC1_2_IRQHandler --require ctl_step)
# The check itself must catch floating point: a probe that has both.
add_executable(fw_float_probe ${CMAKE_SOURCE_DIR}/tools/firmware/float_probe.c)
set_target_properties(fw_float_probe PROPERTIES SUFFIX ".elf")
target_link_options(fw_float_probe PRIVATE -Wl,-e,probe_start)
add_test(NAME fw_float_check_selftest COMMAND ${Python3_EXECUTABLE} ${SMA_FW_REPORT} float
         --elf $<TARGET_FILE:fw_float_probe> --root probe_root)
set_tests_properties(fw_float_check_selftest PROPERTIES WILL_FAIL TRUE LABELS firmware)
add_test(NAME fw_report COMMAND ${Python3_EXECUTABLE} ${SMA_FW_REPORT} report
         --elf $<TARGET_FILE:smadrive> --objdir ${CMAKE_BINARY_DIR} --check)
set_tests_properties(fw_float_check fw_report PROPERTIES LABELS firmware)

# The host half of the firmware's tests, built with the host compiler from
# this same source tree (a nested host configuration inside the target build
# dir): sma_record for the QEMU cost harness, sma_emu the emulated board.
include(ExternalProject)
ExternalProject_Add(sma_host_tools
  SOURCE_DIR ${CMAKE_SOURCE_DIR}
  BINARY_DIR ${CMAKE_BINARY_DIR}/host-tools
  CMAKE_ARGS -DCMAKE_BUILD_TYPE=Release -DSMA_TESTS=OFF
  BUILD_COMMAND ${CMAKE_COMMAND} --build <BINARY_DIR> --target sma_record sma_emu
  INSTALL_COMMAND ""
  BUILD_ALWAYS ON
  USES_TERMINAL_BUILD ON)
set(SMA_RECORD ${CMAKE_BINARY_DIR}/host-tools/tools/qemu/host/sma_record)
set(SMA_EMU ${CMAKE_BINARY_DIR}/host-tools/host_sim/sma_emu)

# The image boots: every build of it runs it from reset on the emulated
# board with trap-filled RAM to its main loop and 100 ticks beyond
# (host_sim/emu, docs/firmware.md "Emulated board"); a failure fails the
# build.
add_dependencies(smadrive sma_host_tools)
add_custom_command(TARGET smadrive POST_BUILD
  COMMAND ${SMA_EMU} boot --elf $<TARGET_FILE:smadrive> --bin ${CMAKE_CURRENT_BINARY_DIR}/smadrive.bin --ms 20
  COMMENT "smadrive: boot on the emulated board"
  VERBATIM)

# Boot: everything the reset handler reaches before its copies finish is in
# flash (a static check of the linked image), and the probe built from the
# same sources with GCC's loop-to-memcpy conversion left on fails it.
add_test(NAME fw_boot_check COMMAND ${Python3_EXECUTABLE} ${SMA_FW_REPORT} boot
         --elf $<TARGET_FILE:smadrive> --root Reset_Handler --after main)
add_library(sma_startup_probe OBJECT ${SMA_HAL_DIR}/startup.c)
target_link_libraries(sma_startup_probe PRIVATE sma_hal_stm32g4)
target_compile_options(sma_startup_probe PRIVATE ${SMA_WARNINGS})
sma_firmware_image(fw_boot_probe sma_startup_probe)
add_test(NAME fw_boot_check_selftest COMMAND ${Python3_EXECUTABLE} ${SMA_FW_REPORT} boot
         --elf $<TARGET_FILE:fw_boot_probe> --root Reset_Handler --after main)
set_tests_properties(fw_boot_check_selftest PROPERTIES
  PASS_REGULAR_EXPRESSION "FAIL memcpy at 0x1000[0-9a-f]+ \\(ccm\\), reached from (__memcpy_veneer|Reset_Handler)")
set_tests_properties(fw_boot_check fw_boot_check_selftest PROPERTIES LABELS firmware)

# The same on the emulated board, at length: 100 ms of ticks after the main
# loop; the probe's image must trap at its first call into CCM (memcpy,
# before the copy) and name the reset handler as the caller; the bring-up's
# timeout paths with hardware that does not come up.
add_custom_command(TARGET fw_boot_probe POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:fw_boot_probe> ${CMAKE_CURRENT_BINARY_DIR}/fw_boot_probe.bin
  VERBATIM)
add_dependencies(fw_boot_probe sma_host_tools)
set(SMA_BIN ${CMAKE_CURRENT_BINARY_DIR}/smadrive.bin)
add_test(NAME fw_emu_boot COMMAND ${SMA_EMU} boot --elf $<TARGET_FILE:smadrive> --bin ${SMA_BIN} --ms 100)
add_test(NAME fw_emu_boot_selftest COMMAND ${SMA_EMU} boot --elf $<TARGET_FILE:fw_boot_probe>
         --bin ${CMAKE_CURRENT_BINARY_DIR}/fw_boot_probe.bin)
set_tests_properties(fw_emu_boot_selftest PROPERTIES PASS_REGULAR_EXPRESSION
  "boot: FAIL before main: execution of a RAM byte never written: 0x1000[0-9a-f]+ [(]memcpy[+]0x0[)]; pc 0x1000[0-9a-f]+ [(]memcpy[+]0x0[)], caller lr 0x080[0-9a-f]+ [(]Reset_Handler[+]")
# HSE never starts: hal_clock_init gives up, the board runs on (docs:
# the emulator's clock stays 170 MHz). The ADC never calibrates: no ticks,
# the watchdog resets the board over and over, heaters never on. FDCAN
# stays in INIT: the board runs its ticks and sends nothing.
add_test(NAME fw_emu_hse_never COMMAND ${SMA_EMU} boot --elf $<TARGET_FILE:smadrive> --bin ${SMA_BIN}
         --ms 50 --knob hse_never --expect main-loop)
add_test(NAME fw_emu_adc_never_cal COMMAND ${SMA_EMU} boot --elf $<TARGET_FILE:smadrive> --bin ${SMA_BIN}
         --ms 300 --knob adc_never_cal --expect watchdog-loop)
add_test(NAME fw_emu_fdcan_stuck COMMAND ${SMA_EMU} boot --elf $<TARGET_FILE:smadrive> --bin ${SMA_BIN}
         --ms 50 --knob fdcan_stuck --expect no-can)
# The vector check: the shipped image with one empty slot (7, reserved,
# as the old table left it) must be refused at reset.
add_test(NAME fw_emu_vector_selftest COMMAND sh -c
  "cp '${SMA_BIN}' vec0.bin && printf '\\000\\000\\000\\000' | dd of=vec0.bin bs=1 seek=28 conv=notrunc 2>/dev/null && '${SMA_EMU}' boot --elf '$<TARGET_FILE:smadrive>' --bin vec0.bin")
set_tests_properties(fw_emu_vector_selftest PROPERTIES PASS_REGULAR_EXPRESSION "vector 7 is 0x00000000: not a Thumb handler")
set_tests_properties(fw_emu_boot fw_emu_boot_selftest fw_emu_hse_never fw_emu_adc_never_cal
  fw_emu_fdcan_stuck fw_emu_vector_selftest PROPERTIES LABELS firmware)

# Processor in the loop (docs/firmware.md): the image commanded over CAN
# against host_sim's bed, its tlm_fd telemetry tick for tick against
# host_sim's own run of the same scenario and frames. Whole scenarios on
# the thesis plant, fig6.22 on the thermal plant for 8 s; the self-test
# gives host_sim's run a force gain 1 % off and must see the difference.
set(SMA_EMU_RUN ${SMA_EMU} run --elf $<TARGET_FILE:smadrive> --bin ${SMA_BIN} --idle-shortcut --quiet)
set(SMA_PIL ${SMA_EMU_RUN} --compare)
foreach(scn fig5.4 fig6.22 fig7.7)
  add_test(NAME fw_pil_${scn} COMMAND ${SMA_PIL} --scenario ${scn})
endforeach()
add_test(NAME fw_pil_fig7.7_20k COMMAND ${SMA_PIL} --scenario fig7.7 --set ctl.rate_hz=20000 --duration 2)
add_test(NAME fw_pil_fig6.22_thermal COMMAND ${SMA_PIL} --scenario fig6.22 --plant thermal --duration 5)
add_test(NAME fw_pil_selftest COMMAND ${SMA_PIL} --scenario fig5.4 --duration 2 --host-set force.kp=70.7)
set_tests_properties(fw_pil_selftest PROPERTIES PASS_REGULAR_EXPRESSION
  "compare: [0-9]+ ticks of tlm_fd telemetry compared [^\n]*, [1-9][0-9]* differ; first: tick")
# Faults through the firmware's own paths, 2 s into fig6.22 with the
# heaters on: heaters at 0 within each fault's bound and the reason in the
# heartbeat afterwards, after the reboot where there is one (docs/safety.md
# "On the emulated board"; sma_emu run --fault).
foreach(f stall hardfault bus_off estop adc_stop)
  add_test(NAME fw_pil_fault_${f} COMMAND ${SMA_EMU_RUN} --scenario fig6.22 --duration 2.5 --fault ${f}@2)
  set_tests_properties(fw_pil_fault_${f} PROPERTIES LABELS "firmware;fault")
endforeach()

# A CAN RX flood at full bus rate (1 Mbit/s, back-to-back 2-byte frames)
# through 5.5 s of fig6.22 (its ramps included), 2 s before the end (the
# status frame is 1 Hz): control identical to host_sim's run
# without it, every refused frame counted by the board, none lost.
add_test(NAME fw_pil_rx_flood COMMAND ${SMA_PIL} --scenario fig6.22 --duration 8 --rx-flood 0.5:6)
set_tests_properties(fw_pil_rx_flood PROPERTIES LABELS "firmware;fault")

# Frames for RX FIFO 0 from a candump -l log (epoch times, as candump
# writes them: tests/host_sim/emu/disarm_rearm.log sends an unknown command,
# DISARM at 1.5 s, a config INFO request and ARM at 2.2 s): both boards get
# them at the same ticks and must still agree. A missing log and a bad line
# end with exit 2 and one line naming them.
set(SMA_EMU_TESTDATA ${CMAKE_SOURCE_DIR}/tests/host_sim/emu)
add_test(NAME fw_pil_rx_candump COMMAND ${SMA_PIL} --scenario fig5.4 --duration 3
         --rx ${SMA_EMU_TESTDATA}/disarm_rearm.log)
add_test(NAME fw_pil_rx_missing COMMAND ${SMA_PIL} --scenario fig5.4 --rx ${SMA_EMU_TESTDATA}/no_such.log)
add_test(NAME fw_pil_rx_bad_line COMMAND ${SMA_PIL} --scenario fig5.4 --rx ${SMA_EMU_TESTDATA}/bad_line.log)
set_tests_properties(fw_pil_rx_missing PROPERTIES PASS_REGULAR_EXPRESSION "sma_emu: --rx .*no_such.log: cannot open it")
set_tests_properties(fw_pil_rx_bad_line PROPERTIES PASS_REGULAR_EXPRESSION
  "sma_emu: --rx .*bad_line.log:2: not a candump log line [(]record one with candump -l[)]")
set_tests_properties(fw_pil_rx_candump fw_pil_rx_missing fw_pil_rx_bad_line PROPERTIES LABELS firmware)

# The configuration store over CAN: SET, SAVE, a power cycle, GET; and the
# SAVE cut by a power loss during each of its flash operations.
add_test(NAME fw_emu_config COMMAND ${SMA_EMU} config --elf $<TARGET_FILE:smadrive> --bin ${SMA_BIN} --quiet)
set_tests_properties(fw_emu_config PROPERTIES LABELS "firmware;config")

# The emulated board on a real SocketCAN bus (natively where the kernel
# has vcan, else in tools/vm's qemu VM): smactl and can-utils drive it as
# they drive a board (tests/socketcan/test_emu_bus.py).
add_test(NAME fw_emu_socketcan COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/socketcan/test_emu_bus.py)
set_tests_properties(fw_emu_socketcan PROPERTIES LABELS "firmware;socketcan" SKIP_RETURN_CODE 77
  TIMEOUT 1200 RESOURCE_LOCK sma_vcan PROCESSORS 2
  ENVIRONMENT "SMA_EMU=${SMA_EMU};SMA_ELF=$<TARGET_FILE:smadrive>;SMA_BIN=${SMA_BIN};SMA_SOCKETCAN_OUT=${CMAKE_CURRENT_BINARY_DIR}/emu_bus")

# The emulator's speed (printed, not judged: docs/firmware.md).
add_test(NAME fw_emu_bench COMMAND ${SMA_EMU} bench --elf $<TARGET_FILE:smadrive> --bin ${SMA_BIN} --seconds 2)
set_tests_properties(fw_emu_bench PROPERTIES LABELS "firmware;bench")
set_tests_properties(fw_pil_fig5.4 fw_pil_fig6.22 fw_pil_fig7.7 fw_pil_fig7.7_20k fw_pil_fig6.22_thermal fw_pil_selftest
  PROPERTIES LABELS firmware)

add_subdirectory(${CMAKE_SOURCE_DIR}/tools/qemu ${CMAKE_BINARY_DIR}/qemu)
