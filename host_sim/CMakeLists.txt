# host_sim: the thesis's test bed in C, linked against the very same control
# core the firmware runs.
add_library(sma_plant STATIC
  plant/plant_params.c
  plant/plant_thesis.c
  plant/plant_thermal.c
  plant/sensors.c)
target_include_directories(sma_plant PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/plant
  ${CMAKE_SOURCE_DIR}/hal/include)
target_link_libraries(sma_plant PUBLIC sma_core m)
target_compile_options(sma_plant PRIVATE ${SMA_HOST_WARNINGS})

# hal/sim: host_sim's port of hal/include (CAN controller, configuration
# flash, system), which the board service runs over.
add_library(sma_hal_sim STATIC ${CMAKE_SOURCE_DIR}/hal/sim/hal_can_sim.c
  ${CMAKE_SOURCE_DIR}/hal/sim/hal_flash_file.c ${CMAKE_SOURCE_DIR}/hal/sim/hal_sys_sim.c
  ${CMAKE_SOURCE_DIR}/hal/sim/hal_id_sim.c)
target_include_directories(sma_hal_sim PUBLIC ${CMAKE_SOURCE_DIR}/hal/sim ${CMAKE_SOURCE_DIR}/hal/include)
target_compile_definitions(sma_hal_sim PRIVATE _POSIX_C_SOURCE=200809L)
target_compile_options(sma_hal_sim PRIVATE ${SMA_HOST_WARNINGS})

add_library(sma_simlib STATIC scenario.c sim.c bed.c bed_io.c csv.c metrics.c summary.c fault.c
  model_opts.c)
target_include_directories(sma_simlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(sma_simlib PRIVATE
  SMA_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios"
  _POSIX_C_SOURCE=200809L)
target_link_libraries(sma_simlib PUBLIC sma_plant sma_core m)
target_compile_options(sma_simlib PRIVATE ${SMA_HOST_WARNINGS})

add_executable(sma_sim main.c)
target_compile_definitions(sma_sim PRIVATE _POSIX_C_SOURCE=200809L SMA_VERSION="${PROJECT_VERSION}")
target_link_libraries(sma_sim PRIVATE sma_simlib)
target_compile_options(sma_sim PRIVATE ${SMA_HOST_WARNINGS})
# The build id IDENTIFY reports (hal/sim/hal_id_sim.c reads the note).
target_link_options(sma_sim PRIVATE -Wl,--build-id=sha1)

# CAN: the board service (firmware/service, over the generated protocol)
# and host_sim's virtual-board outputs (candump log, SocketCAN).
target_sources(sma_simlib PRIVATE can_dump.c can_sock.c can_cli.c replay_rx.c replay_cmd.c)
target_link_libraries(sma_simlib PUBLIC sma_service)

# The board's configuration store (docs/calibration.md): the firmware's store and
# calibration procedures (firmware/config) over a file-backed flash image,
# the calibrate subcommand against the simulated bed.
add_library(sma_config STATIC
  ${CMAKE_SOURCE_DIR}/firmware/config/cfg_store.c
  ${CMAKE_SOURCE_DIR}/firmware/config/cal_proc.c)
target_include_directories(sma_config PUBLIC
  ${CMAKE_SOURCE_DIR}/firmware/config ${CMAKE_SOURCE_DIR}/hal/include)
target_link_libraries(sma_config PUBLIC sma_core m sma_hal_sim) # the flash port host_sim links
target_compile_options(sma_config PRIVATE ${SMA_WARNINGS})
target_link_libraries(sma_service PUBLIC sma_config sma_hal_sim) # TARE's cal_tare; the port
add_library(sma_store STATIC board_store.c)
target_include_directories(sma_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(sma_store PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(sma_store PUBLIC sma_config sma_hal_sim)
target_compile_options(sma_store PRIVATE ${SMA_HOST_WARNINGS})
target_sources(sma_simlib PRIVATE calibrate.c)
target_link_libraries(sma_simlib PUBLIC sma_store)
target_sources(sma_simlib PRIVATE sysid_cmd.c)   # sma_sim sysid (host_sim/sysid_cmd.h)

# The emulated STM32G474 board (host_sim/emu, docs/firmware.md "Emulated
# board"): the flashed image on Unicorn's Cortex-M4 with the chip's memory
# map and peripherals.
include(${CMAKE_CURRENT_SOURCE_DIR}/emu/svd.cmake)
find_path(SMA_UNICORN_INC unicorn/unicorn.h REQUIRED)
find_library(SMA_UNICORN_LIB unicorn REQUIRED)
add_library(sma_emulib STATIC emu/emu_cpu.c emu/emu_mem.c emu/emu_exc.c emu/emu_elf.c emu/emu_periph.c emu/emu_adc.c
  emu/emu_fdcan.c emu/emu_flash.c)
target_include_directories(sma_emulib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/emu ${SMA_UNICORN_INC})
target_link_libraries(sma_emulib PUBLIC sma_emu_svd ${SMA_UNICORN_LIB})
target_compile_options(sma_emulib PRIVATE ${SMA_HOST_WARNINGS})
add_executable(sma_emu emu/emu_main.c emu/emu_pil.c emu/emu_pil_log.c emu/emu_cfgtest.c)
target_compile_definitions(sma_emu PRIVATE _POSIX_C_SOURCE=200809L SMA_VERSION="${PROJECT_VERSION}")
target_link_libraries(sma_emu PRIVATE sma_emulib sma_simlib)
target_compile_options(sma_emu PRIVATE ${SMA_HOST_WARNINGS})
