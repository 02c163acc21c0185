# The USB/IP device server of the VM stage (hil/vm): emulated USB devices plugged into
# the kernel's vhci_hcd. The tracker device runs the firmware core; its motions come
# from the hil module's scripted motions.
arkiosk_module(hil_usbip KIND hil
  SOURCES src/protocol.cpp src/server.cpp src/usb_tracker.cpp src/usb_cp2112.cpp src/usb_uvc_camera.cpp
    src/webcam_pictures.cpp
  MODULES core protocol firmware firmware_host hil
  PRIVATE_LIBS opencv_core opencv_imgcodecs opencv_imgproc)

add_executable(arkiosk-usbip ../tools/arkiosk_usbip.cpp)
target_link_libraries(arkiosk-usbip PRIVATE arkiosk::hil_usbip arkiosk::hil arkiosk::hil_gpio CLI11::CLI11
  nlohmann_json::nlohmann_json arkiosk_project_options)
