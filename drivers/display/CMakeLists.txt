# The display driver. Its pure parts (KMS output selection, the letterbox) and the
# headless display always build; the window needs ARKIOSK_WITH_GLFW, KMS ARKIOSK_WITH_KMS.
set(device_sources "")
set(device_libs "")
set(device_defs "")
if(ARKIOSK_WITH_GLFW)
  list(APPEND device_sources src/window_display.cpp)
  list(APPEND device_libs PkgConfig::GLFW)
  list(APPEND device_defs ARKIOSK_DISPLAY_WITH_GLFW)
endif()
if(ARKIOSK_WITH_KMS)
  list(APPEND device_sources src/kms_display.cpp src/dumb_buffers.cpp)
  list(APPEND device_libs PkgConfig::GBM PkgConfig::DRM)
  list(APPEND device_defs ARKIOSK_DISPLAY_WITH_KMS)
endif()
arkiosk_module(display KIND driver
  SOURCES
    src/backends.cpp
    src/fit_rect.cpp
    src/gl_blit.cpp
    src/headless_display.cpp
    src/kms_selection.cpp
    ${device_sources}
  MODULES core
  PRIVATE_LIBS PkgConfig::EGL PkgConfig::GLESV2 opencv_core opencv_imgcodecs opencv_imgproc
               opencv_videoio ${device_libs})
target_compile_definitions(arkiosk_display PRIVATE ${device_defs})
