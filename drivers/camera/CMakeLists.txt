# The camera driver: the FrameSource interface, its file backend and the shared-memory
# channel (POSIX shm, for the emulated camera in another process) always build; the
# libcamera backend needs ARKIOSK_WITH_LIBCAMERA.
set(device_sources "")
set(device_libs "")
set(device_defs "")
if(ARKIOSK_WITH_LIBCAMERA)
  list(APPEND device_sources src/libcamera_source.cpp)
  list(APPEND device_libs PkgConfig::LIBCAMERA)
  list(APPEND device_defs ARKIOSK_CAMERA_WITH_LIBCAMERA)
endif()
arkiosk_module(camera KIND driver
  SOURCES
    src/camera_format.cpp
    src/webcam_formats.cpp
    src/file_source.cpp
    src/frame_pool.cpp
    src/shared_frame_reader.cpp
    src/shared_frame_writer.cpp
    src/shared_frames_channel.cpp
    src/shared_frames_header.cpp
    ${device_sources}
  MODULES core
  PRIVATE_LIBS opencv_core opencv_imgcodecs opencv_imgproc opencv_videoio ${device_libs})
target_compile_definitions(arkiosk_camera PRIVATE ${device_defs})
