# Fuzz targets (docs/fuzzing.md): a project of its own, configured by
# tools/fuzz.sh with clang (libFuzzer needs it); the host, sanitize and
# target presets never see it.
#   cmake -S tests/fuzz -B build/fuzz -DCMAKE_C_COMPILER=clang
cmake_minimum_required(VERSION 3.20)
project(smadrive_fuzz C)

if(NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "fuzz targets need clang (-fsanitize=fuzzer); got ${CMAKE_C_COMPILER_ID}")
endif()
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

get_filename_component(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
# Debian's interpreter has python3-yaml (tools/setup.sh).
if(EXISTS /usr/bin/python3 AND NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter)

set(FZ_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wcast-align
    -Wstrict-prototypes -Wmissing-prototypes -Werror)
set(FZ_SAN -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)

file(GLOB CORE_SRC CONFIGURE_DEPENDS ${ROOT}/firmware/core/*.c)
file(GLOB PROTO_SRC CONFIGURE_DEPENDS ${ROOT}/proto/generated/*.c ${ROOT}/firmware/service/*.c)
# The targets drive the decoders and the command path; the main loop's pass
# (svc_loop.c) runs over the HAL and the tick wrapper, which are not here.
list(FILTER PROTO_SRC EXCLUDE REGEX "/svc_loop\\.c$")
set(FW_SRC ${CORE_SRC} ${PROTO_SRC} ${ROOT}/firmware/config/cfg_store.c
    ${ROOT}/firmware/config/cal_proc.c
    ${ROOT}/tests/fakes/fake_flash.c)
set(FW_INC ${ROOT}/firmware/core ${ROOT}/proto/generated ${ROOT}/firmware/service ${ROOT}/firmware/config
    ${ROOT}/hal/include ${ROOT}/tests/fakes)

# The code under test, instrumented for coverage-guided fuzzing.
add_library(fz_fw STATIC ${FW_SRC} fz_params.c)
target_include_directories(fz_fw PUBLIC ${FW_INC} ${CMAKE_CURRENT_SOURCE_DIR}
                           ${CMAKE_CURRENT_BINARY_DIR})
target_compile_options(fz_fw PRIVATE ${FZ_WARNINGS} PUBLIC ${FZ_SAN} -fsanitize=fuzzer-no-link)
target_compile_definitions(fz_fw PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(fz_fw PUBLIC m)

# The reference reading of proto/protocol.yaml.
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/fuzz_oracle.h
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gen_oracle.py
          ${CMAKE_CURRENT_BINARY_DIR}/fuzz_oracle.h ${ROOT}/proto/protocol.yaml
  DEPENDS gen_oracle.py ${ROOT}/proto/protocol.yaml ${ROOT}/proto/protocol.py
  COMMENT "fuzz_oracle.h from protocol.yaml" VERBATIM)
add_custom_target(fz_oracle DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/fuzz_oracle.h)

# ON: also check the invariants of reported bugs not fixed yet
# (docs/fuzzing.md, Findings); the CI run leaves it OFF.
option(FZ_STRICT "Check the invariants of known, unfixed bugs too" OFF)
# The laptop's replay of the replay stream (host_sim/replay_rx.c).
target_sources(fz_fw PRIVATE ${ROOT}/host_sim/replay_rx.c)
target_include_directories(fz_fw PUBLIC ${ROOT}/host_sim)
foreach(t can_rx param cfg_store replay_rx)
  add_executable(fuzz_${t} fuzz_${t}.c)
  add_dependencies(fuzz_${t} fz_oracle)
  target_link_libraries(fuzz_${t} PRIVATE fz_fw)
  target_compile_options(fuzz_${t} PRIVATE ${FZ_WARNINGS} -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${t} PRIVATE _POSIX_C_SOURCE=200809L
                             FZ_STRICT=$<IF:$<BOOL:${FZ_STRICT}>,1,0>)
  target_link_options(fuzz_${t} PRIVATE ${FZ_SAN} -fsanitize=fuzzer)
endforeach()

# Seeds: the same sources without instrumentation, run at build time.
add_executable(gen_seeds gen_seeds.c ${FW_SRC})
target_include_directories(gen_seeds PRIVATE ${FW_INC})
target_compile_options(gen_seeds PRIVATE ${FZ_WARNINGS})
target_link_libraries(gen_seeds PRIVATE m)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/seeds/.stamp
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_CURRENT_BINARY_DIR}/seeds
  COMMAND gen_seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds
  COMMAND ${CMAKE_COMMAND} -E touch ${CMAKE_CURRENT_BINARY_DIR}/seeds/.stamp
  DEPENDS gen_seeds COMMENT "seed corpora" VERBATIM)
add_custom_target(fz_seeds ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/seeds/.stamp)
