# The emulated USB tracker (needs umockdev: ARKIOSK_WITH_UMOCKDEV).
arkiosk_module(hil KIND hil
  SOURCES src/motions.cpp src/trajectory.cpp src/tracker_emulator.cpp
  MODULES core firmware_host protocol hil_umockdev
  PRIVATE_LIBS PkgConfig::UMOCKDEV nlohmann_json::nlohmann_json)

add_executable(arkiosk-emulate ../tools/arkiosk_emulate.cpp)
target_link_libraries(arkiosk-emulate PRIVATE arkiosk::hil arkiosk::hil_camera CLI11::CLI11 arkiosk_project_options)
target_compile_definitions(arkiosk-emulate PRIVATE ARKIOSK_SOURCE_SCENES="${PROJECT_SOURCE_DIR}/hil/scenes")
