# Emulated devices for hardware-in-the-loop tests and the demo.
add_subdirectory(camera)
if(ARKIOSK_WITH_UMOCKDEV)
  add_subdirectory(tracker)
  add_subdirectory(gpio)
endif()
