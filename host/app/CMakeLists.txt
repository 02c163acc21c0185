arkiosk_module(app KIND app
  SOURCES
    src/calib_output.cpp
    src/calibration_commands.cpp
    src/registration_commands.cpp
    src/run_command.cpp
    src/camera_commands.cpp
    src/cli.cpp
    src/drop_command.cpp
    src/field_command.cpp
    src/render_commands.cpp
    src/self_check.cpp
    src/test_emulation_options.cpp
    src/test_emulation_unavailable.cpp
    src/tracker_commands.cpp
  MODULES core calib world render physics control field runtime tracker display camera gpio
  PRIVATE_LIBS CLI11::CLI11 opencv_core opencv_imgcodecs opencv_imgproc)
# The demo drives the emulators: test builds only (core/test_hooks.hpp).
if(ARKIOSK_TEST_HOOKS)
  target_sources(arkiosk_app PRIVATE src/demo_command.cpp)
endif()
target_compile_definitions(arkiosk_app PRIVATE ARKIOSK_VERSION="${PROJECT_VERSION}")

add_executable(arkiosk src/main.cpp)
target_link_libraries(arkiosk PRIVATE arkiosk::app arkiosk_project_options)
include(GNUInstallDirs)
install(TARGETS arkiosk RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# What the box needs beside the program: the scenes, the configuration (the unit reads
# /etc/arkiosk/arkiosk.toml) and the deployment notes the unit's Documentation= names
# (beside the scenes, so that they are in the program's package, not a -doc one).
install(FILES ${PROJECT_SOURCE_DIR}/hil/scenes/table.json ${PROJECT_SOURCE_DIR}/hil/scenes/doorway.json
              ${PROJECT_SOURCE_DIR}/hil/scenes/wall.json ${PROJECT_SOURCE_DIR}/hil/scenes/carry.json
        DESTINATION ${CMAKE_INSTALL_DATADIR}/arkiosk/scenes)
install(FILES ${PROJECT_SOURCE_DIR}/etc/arkiosk.toml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/arkiosk)
install(FILES ${PROJECT_SOURCE_DIR}/docs/deploy.md DESTINATION ${CMAKE_INSTALL_DATADIR}/arkiosk)
