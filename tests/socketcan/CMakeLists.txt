# SocketCAN integration tests (docs/socketcan.md), label socketcan:
# host_sim's virtual board (sma_sim run --can) on a real Linux vcan bus with
# can-utils and smactl on the other end, natively where this kernel has vcan,
# else in tools/vm's qemu VM (TCG). Skipped (77) only where neither runs.
if(NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3)   # Debian's: python3-can, canmatrix, yaml
endif()
find_package(Python3 COMPONENTS Interpreter REQUIRED)

set(sma_sc_env "SMA_SIM=$<TARGET_FILE:sma_sim>")

# No bus needed: bus-load arithmetic, and the DBC through canmatrix on a
# sma_sim --candump log.
add_test(NAME socketcan/busload
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_busload.py)
add_test(NAME socketcan/dbc
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_dbc_candump.py)
set_tests_properties(socketcan/busload socketcan/dbc PROPERTIES
  LABELS socketcan ENVIRONMENT "${sma_sc_env}")

# On a bus. One VM boot per test; the bus test records everything in one
# boot (about 60-120 s here) and checks it on the host. PROCESSORS 2: under
# ctest -j2 nothing else competes with the emulated CPUs, whose speed the
# real-time streaming needs. RESOURCE_LOCK: natively both use vcan0/vcan1.
# Under SMA_SANITIZE the bus test runs too (ASan/UBSan on the socket path
# under real traffic) with its frame-rate checks off: an ASan build under
# TCG does not keep real time closely enough (test_bus.py, TIMING). The
# runner test does not involve sma_sim: host configuration only.
if(NOT SMA_SANITIZE)
  add_test(NAME socketcan/vm_runner
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_vm_runner.py)
  set_tests_properties(socketcan/vm_runner PROPERTIES
    LABELS socketcan ENVIRONMENT "${sma_sc_env}" SKIP_RETURN_CODE 77
    RESOURCE_LOCK sma_vcan PROCESSORS 2 TIMEOUT 600)
  set(sma_sc_timing 1)
else()
  set(sma_sc_timing 0)
endif()
add_test(NAME socketcan/bus
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_bus.py)
set_tests_properties(socketcan/bus PROPERTIES
  LABELS socketcan SKIP_RETURN_CODE 77 RESOURCE_LOCK sma_vcan PROCESSORS 2 TIMEOUT 900
  ENVIRONMENT "${sma_sc_env};SMA_SOCKETCAN_OUT=${CMAKE_CURRENT_BINARY_DIR}/bus;SMA_SOCKETCAN_TIMING=${sma_sc_timing}")

# The next two check real-time figures (rise times from bus stamps, the
# live log's span) and run several boards at once: in the host build only,
# as the bus test's timing (an ASan sma_sim under TCG does not keep real
# time closely enough); the sanitize build runs the bus test.
if(NOT SMA_SANITIZE)
  # Boards on one bus (docs/protocol.md "Boards on a bus"): three virtual
  # boards, smactl scan, each addressed and streaming; a node id set over CAN
  # surviving a restart on the same flash image (test_boards.py).
  add_test(NAME socketcan/boards
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_boards.py)
  set_tests_properties(socketcan/boards PROPERTIES
    LABELS socketcan SKIP_RETURN_CODE 77 RESOURCE_LOCK sma_vcan PROCESSORS 2 TIMEOUT 600
    ENVIRONMENT "${sma_sc_env};SMA_SOCKETCAN_OUT=${CMAKE_CURRENT_BINARY_DIR}/boards")

  # The Python API's example (tools/smactl/examples/fig54_steps.py: fig. 5.4's
  # steps, rise times against the thesis) and a live smactl log whose t_s is
  # checked against candump's stamps of the same frames (test_example.py).
  add_test(NAME socketcan/example
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_example.py)
  set_tests_properties(socketcan/example PROPERTIES
    LABELS socketcan SKIP_RETURN_CODE 77 RESOURCE_LOCK sma_vcan PROCESSORS 2 TIMEOUT 600
    ENVIRONMENT "${sma_sc_env};SMA_SOCKETCAN_OUT=${CMAKE_CURRENT_BINARY_DIR}/example")
endif()

# smactl's decode rate on one core (prints frames/s; checks the decode, not
# the time: a shared CI machine's speed is not a pass criterion).
add_test(NAME smactl/decode_bench
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bench_decode.py)
set_tests_properties(smactl/decode_bench PROPERTIES LABELS "unit;bench"
  ENVIRONMENT "${sma_sc_env}")
