# The libcamera backend, included from tests/drivers/camera_tests.cmake. The gtest suite
# is CameraLibcamera*: ctest -R camera_libcamera. Format names are pure and always run;
# the rest runs against the real libcamera, which finds no camera on a machine without
# one (the box's own checks: docs/camera.md, "libcamera").
# LIBCAMERA_LOG_LEVELS: libcamera warns at every start that it found no IPA modules, and
# informs of its version; errors still show.
arkiosk_unit_test(drivers_camera_libcamera_test SOURCES drivers/camera_libcamera_test.cpp
  LIBS arkiosk::camera
  ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR")
if(ARKIOSK_WITH_LIBCAMERA AND TARGET drivers_camera_libcamera_test)
  target_compile_definitions(drivers_camera_libcamera_test PRIVATE ARKIOSK_TEST_WITH_LIBCAMERA)
endif()
