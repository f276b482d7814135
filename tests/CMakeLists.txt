# The test suite mirrors the tree. Every tests/<dir>/test_*.c (cmocka) or
# test_*.cpp (C++/Eigen) file is one CTest test, labelled by its directory.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

function(sma_add_tests dir label)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/test_*.c
                                   ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/test_*.cpp)
  foreach(src ${srcs})
    get_filename_component(name ${src} NAME_WE)
    set(target ${dir}_${name})
    add_executable(${target} ${src})
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    target_link_libraries(${target} PRIVATE sma_simlib PkgConfig::CMOCKA Eigen3::Eigen)
    target_compile_definitions(${target} PRIVATE _POSIX_C_SOURCE=200809L
                                         SMA_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    if(src MATCHES "\\.cpp$")
      target_compile_options(${target} PRIVATE ${SMA_CXX_WARNINGS})
    else()
      target_compile_options(${target} PRIVATE ${SMA_HOST_WARNINGS})
    endif()
    add_test(NAME ${dir}/${name} COMMAND ${target})
    set_tests_properties(${dir}/${name} PROPERTIES LABELS "${label}"
      ENVIRONMENT "SMA_SCENARIO_DIR=${CMAKE_SOURCE_DIR}/host_sim/scenarios")
  endforeach()
endfunction()

sma_add_tests(core unit)
sma_add_tests(host_sim unit)
sma_add_tests(reference reference)
sma_add_tests(closed_loop closed_loop)

# The closed-loop tests again with the core at 20 kHz (SMA_RATE_HZ overrides
# ctl.rate_hz in tests/support/cl_run.h); same thresholds.
file(GLOB sma_cl_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/closed_loop/test_*.c)
foreach(src ${sma_cl_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME closed_loop_20k/${name} COMMAND closed_loop_${name})
  set_tests_properties(closed_loop_20k/${name} PROPERTIES LABELS "closed_loop;rate20k"
    ENVIRONMENT "SMA_SCENARIO_DIR=${CMAKE_SOURCE_DIR}/host_sim/scenarios;SMA_RATE_HZ=20000")
endforeach()

# Drivers for the reference board against register fakes (tests/fakes).
add_subdirectory(hal)
sma_add_tests(plant plant)
sma_add_tests(proto unit)
# The generated protocol up to date, its C and its DBC in agreement.
add_test(NAME proto/gen COMMAND /usr/bin/python3 -m unittest tests/proto/test_proto_gen.py
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(proto/gen PROPERTIES LABELS unit)
sma_add_tests(service unit)
# hal_build_id reads the executable's build-id note (hal/sim/hal_id_sim.c).
target_link_options(service_test_ident PRIVATE -Wl,--build-id=sha1)
sma_add_tests(fault fault)
# The simulated hour of fig. 6.22 on the thermal plant (tests/soak).
add_subdirectory(soak)
# host_sim on a real SocketCAN bus, natively or in a qemu VM (tests/socketcan).
add_subdirectory(socketcan)

# Configuration store and calibration (firmware/config) against the flash
# fake (tests/fakes/fake_flash.c).
add_library(sma_config_host STATIC
  ${CMAKE_SOURCE_DIR}/firmware/config/cfg_store.c
  ${CMAKE_SOURCE_DIR}/firmware/config/cal_proc.c
  ${CMAKE_CURRENT_SOURCE_DIR}/fakes/fake_flash.c)
target_include_directories(sma_config_host PUBLIC
  ${CMAKE_SOURCE_DIR}/firmware/config ${CMAKE_SOURCE_DIR}/hal/include
  ${CMAKE_CURRENT_SOURCE_DIR}/fakes)
target_link_libraries(sma_config_host PUBLIC sma_core)
target_compile_options(sma_config_host PRIVATE ${SMA_WARNINGS})
file(GLOB SMA_CONFIG_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/config/test_*.c)
foreach(src ${SMA_CONFIG_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(config_${name} ${src})
  target_link_libraries(config_${name} PRIVATE sma_config_host PkgConfig::CMOCKA)
  target_compile_options(config_${name} PRIVATE ${SMA_HOST_WARNINGS})
  add_test(NAME config/${name} COMMAND config_${name})
  set_tests_properties(config/${name} PROPERTIES LABELS unit)
endforeach()
# The host_sim round trip across power cycles (tests/config/CMakeLists.txt).
add_subdirectory(config)

# Static analysis of the core and the configuration store (zero findings).
add_test(NAME lint/core COMMAND ${CMAKE_SOURCE_DIR}/tools/lint.sh ${CMAKE_BINARY_DIR})
set_tests_properties(lint/core PROPERTIES LABELS unit)

# The command-line contract (exit codes, messages) and the Python tools.
add_test(NAME host_sim/cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/host_sim/cli_test.sh
         $<TARGET_FILE:sma_sim>)
set_tests_properties(host_sim/cli PROPERTIES LABELS unit
  ENVIRONMENT "SMA_SCENARIO_DIR=${CMAKE_SOURCE_DIR}/host_sim/scenarios")
# sma_sim's candump log through can-utils' log2asc: one header, times
# from the first frame (skipped, 77, without can-utils).
add_test(NAME host_sim/candump_log2asc
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/host_sim/test_candump_log2asc.py)
set_tests_properties(host_sim/candump_log2asc PROPERTIES LABELS unit SKIP_RETURN_CODE 77
  ENVIRONMENT "SMA_SIM=$<TARGET_FILE:sma_sim>")
add_test(NAME tools/python
         COMMAND /usr/bin/python3 -m unittest discover -s tests/tools -p test_*.py
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(tools/python PROPERTIES LABELS unit
  ENVIRONMENT "SMA_SIM=$<TARGET_FILE:sma_sim>")

# smactl's long-run figures (tools/smactl/bench.py; printed, not asserted):
# CI plots 10 minutes at 5 kHz (3 M rows); the hour is `bench.py --minutes 60`.
add_test(NAME smactl/bench
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/smactl/bench.py --minutes 10)
set_tests_properties(smactl/bench PROPERTIES LABELS "unit;bench"
  ENVIRONMENT "SMA_SIM=$<TARGET_FILE:sma_sim>")

# System identification (tools/sysid, docs/sysid.md): tests/sysid/CMakeLists.txt.
add_subdirectory(sysid)
