# Emulated devices for hardware-in-the-loop tests and the demo.
add_subdirectory(camera)
if(ARKIOSK_WITH_UMOCKDEV)
  # The tracker and the GPIO chip share hil_umockdev's testbed (one per process).
  add_subdirectory(umockdev)
  add_subdirectory(tracker)
  add_subdirectory(gpio)
  add_subdirectory(usbip)  # the VM stage's devices on the kernel's USB stack (its buttons play hil_gpio's presses)
endif()

# Test only: the emulated GPIO chip and tracker loaded into the arkiosk process itself
# (calibrate field --test-emulate-buttons; app/test_emulation.hpp). ARKIOSK_TEST_EMULATION
# (top-level CMakeLists.txt) is off without umockdev or the test hooks: a box build's
# arkiosk carries no emulation.
if(ARKIOSK_TEST_EMULATION)
  target_sources(arkiosk PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/tools/test_emulation.cpp")
  target_link_libraries(arkiosk PRIVATE arkiosk::hil arkiosk::hil_gpio arkiosk::app nlohmann_json::nlohmann_json)
endif()
