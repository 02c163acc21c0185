# The tracker driver. Its pure parts (parsers, clock mapping, pose history) always
# build; the hidapi device code needs ARKIOSK_WITH_HIDAPI.
set(device_sources "")
set(device_libs "")
if(ARKIOSK_WITH_HIDAPI)
  set(device_sources src/hid_tracker.cpp src/stream.cpp)
  set(device_libs PkgConfig::HIDAPI PkgConfig::LIBUSB)  # libusb: the USB device below the HID node
endif()
arkiosk_module(tracker KIND driver
  SOURCES
    src/clock_sync.cpp
    src/pose_history.cpp
    src/recording.cpp
    src/report.cpp
    ${device_sources}
  MODULES core protocol
  PRIVATE_LIBS ${device_libs})
