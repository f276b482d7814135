# ISR cost and bit-identity on QEMU (target preset). See docs/firmware.md.
find_program(SMA_QEMU_ARM qemu-system-arm REQUIRED)

# The target half: the tick body and core, as built for the board, in a
# bare-metal image for mps2-an386.
add_executable(qemu_harness qemu_harness.c)
set_target_properties(qemu_harness PROPERTIES SUFFIX ".elf")
target_include_directories(qemu_harness PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/host)
target_link_libraries(qemu_harness PRIVATE sma_service sma_app sma_core m)
target_compile_options(qemu_harness PRIVATE ${SMA_WARNINGS})
target_link_options(qemu_harness PRIVATE -T${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld
  -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/qemu_harness.map)
set_target_properties(qemu_harness PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld)
add_dependencies(qemu_harness sma_host_tools)

# Seconds of each scenario to run (0 = whole scenario, several minutes).
set(SMA_ISR_COST_DURATION 2 CACHE STRING "isr_cost: seconds recorded per scenario, 0 = all")
add_test(NAME isr_cost
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/isr_cost.py
    --qemu ${SMA_QEMU_ARM} --record ${SMA_RECORD}
    --harness $<TARGET_FILE:qemu_harness> --firmware $<TARGET_FILE:smadrive>
    --objdump ${CMAKE_OBJDUMP} --nm ${CMAKE_NM}
    --scenarios ${CMAKE_SOURCE_DIR}/host_sim/scenarios
    --work ${CMAKE_CURRENT_BINARY_DIR}/runs --budget 2000
    --duration ${SMA_ISR_COST_DURATION})
set_tests_properties(isr_cost PROPERTIES LABELS firmware TIMEOUT 900)
