cmake_minimum_required(VERSION 3.20)
# The tree's one version (VERSION; sma_sim --version and smactl --version).
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/VERSION SMA_VERSION LIMIT_COUNT 1)
project(smadrive VERSION ${SMA_VERSION} LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SMA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SMA_TESTS "Build the test suite" ON)

# Warnings are errors in our own code.
set(SMA_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wcast-align
    -Wstrict-prototypes -Wmissing-prototypes -Wdouble-promotion -Werror)
# Host-only code (simulator, tests) computes in double from float parameters.
set(SMA_HOST_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wcast-align
    -Wstrict-prototypes -Wmissing-prototypes -Werror)
set(SMA_CXX_WARNINGS -Wall -Wextra -Wpedantic -Werror)

if(SMA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# The pure control core: the same sources the firmware's ISR runs.
file(GLOB SMA_CORE_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/firmware/core/*.c)
add_library(sma_core STATIC ${SMA_CORE_SRC})
target_include_directories(sma_core PUBLIC ${CMAKE_SOURCE_DIR}/firmware/core)
target_compile_options(sma_core PRIVATE $<$<COMPILE_LANGUAGE:C>:${SMA_WARNINGS}>)
target_link_libraries(sma_core PUBLIC m)
add_subdirectory(firmware)

if(SMA_FIRMWARE)
  # Target preset (cmake/arm-none-eabi.cmake): firmware, its reports and the
  # QEMU cost harness; docs/firmware.md.
  # One core: the interrupt and the main loop hand data over with compiler
  # barriers, no DMB (firmware/core/ctl_sync.h).
  target_compile_definitions(sma_core PUBLIC SMA_SINGLE_CORE)
  enable_testing()
  add_subdirectory(firmware/app)
  return()
endif()

add_subdirectory(host_sim)
# Host side of the QEMU ISR-cost harness: records host_sim inputs/outputs.
add_subdirectory(tools/qemu/host)

if(SMA_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
