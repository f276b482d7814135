# Firmware for the reference board (STM32G474RE, SPEC 5): target preset only.
set(SMA_HAL_DIR ${CMAKE_SOURCE_DIR}/hal/stm32g4)
set(Python3_EXECUTABLE /usr/bin/python3) # Debian's, as the other tools

add_library(sma_hal_stm32g4 STATIC
  ${SMA_HAL_DIR}/hal_adc.c ${SMA_HAL_DIR}/hal_can.c ${SMA_HAL_DIR}/hal_clock.c
  ${SMA_HAL_DIR}/hal_dac.c ${SMA_HAL_DIR}/hal_enc.c ${SMA_HAL_DIR}/hal_fault.c
  ${SMA_HAL_DIR}/hal_gpio.c ${SMA_HAL_DIR}/hal_wdg.c ${SMA_HAL_DIR}/hal_flash_stm32g4.c
  ${SMA_HAL_DIR}/hal_irq.c)
target_include_directories(sma_hal_stm32g4 PUBLIC ${SMA_HAL_DIR} ${CMAKE_SOURCE_DIR}/hal/include)
target_compile_options(sma_hal_stm32g4 PRIVATE ${SMA_WARNINGS})

# Board-independent part of the ISR and the telemetry ring (also run by the
# QEMU cost harness).
# The bus protocol (firmware/proto: frame layouts, streamer, command path,
# capture buffer), shared with host_sim.
file(GLOB SMA_FW_PROTO_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/firmware/proto/*.c)
add_library(sma_app STATIC app_tick.c tlm_ring.c ${SMA_FW_PROTO_SRC})
target_include_directories(sma_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/hal/include
  ${CMAKE_SOURCE_DIR}/firmware/proto)
target_link_libraries(sma_app PUBLIC sma_core)
target_compile_options(sma_app PRIVATE ${SMA_WARNINGS})
target_compile_definitions(sma_app PRIVATE SMA_BOARD_STM32G4)

add_executable(smadrive main.c app_isr_stm32.c ${SMA_HAL_DIR}/startup.c
  ${CMAKE_SOURCE_DIR}/firmware/config/cfg_store.c ${CMAKE_SOURCE_DIR}/firmware/config/cal_proc.c
  ${CMAKE_SOURCE_DIR}/firmware/config/cal_tare_bus.c)
target_include_directories(smadrive PRIVATE ${CMAKE_SOURCE_DIR}/firmware/config)
set_target_properties(smadrive PROPERTIES SUFFIX ".elf")
target_link_libraries(smadrive PRIVATE sma_app sma_hal_stm32g4 sma_core m)
target_compile_options(smadrive PRIVATE ${SMA_WARNINGS})
target_link_options(smadrive PRIVATE -T${SMA_HAL_DIR}/stm32g474re.ld
  -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/smadrive.map -Wl,--print-memory-usage)
set_target_properties(smadrive PROPERTIES LINK_DEPENDS ${SMA_HAL_DIR}/stm32g474re.ld)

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

add_subdirectory(${CMAKE_SOURCE_DIR}/tools/qemu ${CMAKE_BINARY_DIR}/qemu)
