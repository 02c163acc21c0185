# The emulated camera: the scene's real world rendered headless, with its ground truth.
arkiosk_module(hil_camera KIND hil
  SOURCES
    src/camera_server.cpp
    src/emulated_camera.cpp
    src/target_camera.cpp
    src/target_views.cpp
  MODULES core camera render)
