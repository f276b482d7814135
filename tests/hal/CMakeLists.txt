# hal/stm32g4 drivers on the host against register fakes (tests/fakes):
# every driver source compiled with SMA_HAL_FAKE, one cmocka test program.
set(SMA_HAL_DIR ${CMAKE_SOURCE_DIR}/hal/stm32g4)
add_executable(hal_test_stm32g4 test_stm32g4.c
  ${CMAKE_SOURCE_DIR}/tests/fakes/fake_regs.c
  ${SMA_HAL_DIR}/hal_adc.c ${SMA_HAL_DIR}/hal_can.c ${SMA_HAL_DIR}/hal_clock.c
  ${SMA_HAL_DIR}/hal_dac.c ${SMA_HAL_DIR}/hal_enc.c ${SMA_HAL_DIR}/hal_fault.c
  ${SMA_HAL_DIR}/hal_gpio.c ${SMA_HAL_DIR}/hal_wdg.c ${SMA_HAL_DIR}/hal_irq.c)
target_compile_definitions(hal_test_stm32g4 PRIVATE SMA_HAL_FAKE)
target_include_directories(hal_test_stm32g4 PRIVATE ${CMAKE_SOURCE_DIR}/tests/fakes
  ${SMA_HAL_DIR} ${CMAKE_SOURCE_DIR}/hal/include)
target_link_libraries(hal_test_stm32g4 PRIVATE PkgConfig::CMOCKA)
target_compile_options(hal_test_stm32g4 PRIVATE ${SMA_WARNINGS})
add_test(NAME hal/test_stm32g4 COMMAND hal_test_stm32g4)
set_tests_properties(hal/test_stm32g4 PROPERTIES LABELS unit)

# firmware/app's telemetry ring on the host.
add_executable(hal_test_app_ring test_app_ring.c ${CMAKE_SOURCE_DIR}/firmware/app/tlm_ring.c)
target_include_directories(hal_test_app_ring PRIVATE ${CMAKE_SOURCE_DIR}/firmware/app)
target_link_libraries(hal_test_app_ring PRIVATE sma_core PkgConfig::CMOCKA)
target_compile_options(hal_test_app_ring PRIVATE ${SMA_WARNINGS})
add_test(NAME hal/test_app_ring COMMAND hal_test_app_ring)
set_tests_properties(hal/test_app_ring PROPERTIES LABELS unit)

# The flash driver against its own register-level fake of the flash
# controller (in the test file), with the configuration store on top.
add_executable(hal_test_flash_stm32g4 test_flash_stm32g4.c
  ${SMA_HAL_DIR}/hal_flash_stm32g4.c ${CMAKE_SOURCE_DIR}/firmware/config/cfg_store.c)
target_compile_definitions(hal_test_flash_stm32g4 PRIVATE SMA_HAL_FAKE)
target_include_directories(hal_test_flash_stm32g4 PRIVATE ${CMAKE_SOURCE_DIR}/tests/fakes
  ${SMA_HAL_DIR} ${CMAKE_SOURCE_DIR}/hal/include ${CMAKE_SOURCE_DIR}/firmware/config)
target_link_libraries(hal_test_flash_stm32g4 PRIVATE sma_core PkgConfig::CMOCKA)
target_compile_options(hal_test_flash_stm32g4 PRIVATE ${SMA_WARNINGS})
add_test(NAME hal/test_flash_stm32g4 COMMAND hal_test_flash_stm32g4)
set_tests_properties(hal/test_flash_stm32g4 PROPERTIES LABELS "unit;config")
