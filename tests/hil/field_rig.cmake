# hil_field_calibration (FieldRig): the field-calibration flows end to end in one
# process: emulated buttons (the real libgpiod), tracker (the real hidapi) and target
# camera, the stored results against the emulation's truth. Included by
# tests/CMakeLists.txt (the asan-ubsan build, on libgpiod 2) and by full_speed_tests.cmake
# (the ci build, on libgpiod 1.6), so the flows' button handling runs on both libgpiod
# APIs. Its cases run under umockdev-wrapper (arkiosk_hil_gtest).
add_executable(hil_field_calibration_test "${CMAKE_CURRENT_LIST_DIR}/field_calibration_hil_test.cpp")
target_link_libraries(hil_field_calibration_test PRIVATE arkiosk::hil arkiosk::hil_gpio arkiosk::hil_camera
                      arkiosk::app arkiosk::tracker arkiosk::gpio GTest::gtest_main arkiosk_project_options)
target_compile_definitions(hil_field_calibration_test PRIVATE ARKIOSK_TEST_SCENES="${PROJECT_SOURCE_DIR}/hil/scenes")
arkiosk_hil_gtest(hil_field_calibration hil_field_calibration_test 600)
