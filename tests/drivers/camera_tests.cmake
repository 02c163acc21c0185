# The camera driver (drivers/camera), included from tests/CMakeLists.txt.
# The file backend, and a recorded sequence replayed into the real compositor (llvmpipe).
arkiosk_unit_test(drivers_camera_file_test SOURCES drivers/camera_file_test.cpp
  LIBS arkiosk::camera arkiosk::render opencv_core opencv_imgcodecs opencv_videoio
  ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")
if(EXISTS "${CMAKE_CURRENT_LIST_DIR}/camera_libcamera_tests.cmake")
  include(drivers/camera_libcamera_tests.cmake)
endif()
