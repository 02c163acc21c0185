# The camera driver (drivers/camera), included from tests/CMakeLists.txt.
# The file backend, and a recorded sequence replayed into the real compositor (llvmpipe).
arkiosk_unit_test(drivers_camera_file_test SERIAL SOURCES drivers/camera_file_test.cpp
  LIBS arkiosk::camera arkiosk::render opencv_core opencv_imgcodecs opencv_videoio
  ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")
if(EXISTS "${CMAKE_CURRENT_LIST_DIR}/camera_libcamera_tests.cmake")
  include(drivers/camera_libcamera_tests.cmake)
endif()
# The shared-memory camera: writer and reader in one process, across a fork, flat out.
arkiosk_unit_test(drivers_camera_shared_test SERIAL SOURCES drivers/camera_shared_test.cpp LIBS arkiosk::camera)
# A writer for the CLI test (tests/app/camera_cli_test.sh): a known picture in a shared camera.
add_executable(shared_camera_writer drivers/shared_camera_writer.cpp)
target_link_libraries(shared_camera_writer PRIVATE arkiosk::camera arkiosk_project_options)
# The USB webcam's YUYV and MJPEG frames into what the renderer samples.
arkiosk_unit_test(drivers_camera_webcam_formats_test SINGLE_THREADED SOURCES drivers/camera_webcam_formats_test.cpp
  LIBS arkiosk::camera opencv_core opencv_imgcodecs)
