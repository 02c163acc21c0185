# The room that runs the appliance: the configuration, the devices and their watch, the
# world's state, the frame, the service's reporting and the one event loop
# (runtime/runtime.hpp).
arkiosk_module(runtime KIND runtime
  SOURCES
    src/settings.cpp
    src/devices.cpp
    src/device_watch.cpp
    src/room_settings.cpp
    src/service_notify.cpp
    src/snapshots.cpp
    src/appliance.cpp
    src/appliance_devices.cpp
    src/appliance_world.cpp
    src/frame_builder.cpp
    src/service_report.cpp
  MODULES core calib world render physics control field tracker display camera gpio
  PRIVATE_LIBS opencv_core opencv_imgcodecs opencv_imgproc)
# Where a scene named without a path (world.scene = "table") is found: the source tree's
# for development, the installed copy on the box (meta-layer's recipe sets it).
set(ARKIOSK_SCENES_DIR "${PROJECT_SOURCE_DIR}/hil/scenes" CACHE PATH
    "where arkiosk looks for a scene named without a path (the box: /usr/share/arkiosk/scenes)")
set_property(SOURCE src/settings.cpp APPEND PROPERTY COMPILE_DEFINITIONS ARKIOSK_SCENES_DIR="${ARKIOSK_SCENES_DIR}")
