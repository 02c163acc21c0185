# Emulated devices for hardware-in-the-loop tests and the demo.
add_subdirectory(camera)
if(ARKIOSK_WITH_UMOCKDEV)
  # The tracker and the GPIO chip share hil_umockdev's testbed (one per process).
  add_subdirectory(umockdev)
  add_subdirectory(tracker)
  add_subdirectory(gpio)
endif()

