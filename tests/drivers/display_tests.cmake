# The display driver (drivers/display), included from tests/CMakeLists.txt. The gtest
# suites are named Display*, and the Xvfb entries drivers_display_*:
#   ctest -R '[Dd]isplay'
# Output selection and the letterbox: pure, against canned KMS resources.
arkiosk_unit_test(drivers_display_selection_test SOURCES drivers/display_selection_test.cpp
  LIBS arkiosk::display)
# The headless display on llvmpipe: PNGs and videos read back with OpenCV.
arkiosk_unit_test(drivers_display_headless_test SOURCES drivers/display_headless_test.cpp
  LIBS arkiosk::display PkgConfig::EGL PkgConfig::GLESV2 opencv_core opencv_imgcodecs opencv_videoio
  ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")
# The KMS display cannot run without /dev/dri: its errors can (the rest: hil/display).
arkiosk_unit_test(drivers_display_kms_test SOURCES drivers/display_kms_test.cpp LIBS arkiosk::display)

# The window display under a virtual X server: one ctest entry runs the whole binary
# through xvfb-run, a second runs the no-display checks with no display at all.
if(ARKIOSK_WITH_GLFW)
  find_program(ARKIOSK_XVFB_RUN xvfb-run)
  if(NOT ARKIOSK_XVFB_RUN)
    message(FATAL_ERROR "arkiosk: xvfb-run was not found. Install the Debian packages 'xvfb' and "
                        "'xauth', or configure with -DARKIOSK_WITH_GLFW=OFF.")
  endif()
  arkiosk_find_pkgconfig(X11 x11 libx11-dev ARKIOSK_WITH_GLFW)  # reads the window back from the server
  add_executable(drivers_display_window_test drivers/display_window_test.cpp)
  target_link_libraries(drivers_display_window_test PRIVATE arkiosk::display PkgConfig::EGL
                        PkgConfig::GLESV2 PkgConfig::X11 GTest::gtest_main arkiosk_project_options)
  add_test(NAME drivers_display_window
    COMMAND ${ARKIOSK_XVFB_RUN} -a -s "-screen 0 1280x1024x24" $<TARGET_FILE:drivers_display_window_test>)
  # xvfb-run -a picks a free display number, but two started at once can pick the same.
  set_tests_properties(drivers_display_window PROPERTIES TIMEOUT 120 RESOURCE_LOCK xvfb
    ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")
  add_test(NAME drivers_display_window_no_display
    COMMAND drivers_display_window_test --gtest_filter=DisplayWindow.WithoutADisplay*:DisplayWindow.ABadSize*)
  set_tests_properties(drivers_display_window_no_display PROPERTIES TIMEOUT 60
    ENVIRONMENT "DISPLAY=;WAYLAND_DISPLAY=;${ARKIOSK_LLVMPIPE_ASAN}")
endif()
