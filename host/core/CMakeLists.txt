arkiosk_module(core KIND core
  SOURCES
    src/camera.cpp
    src/config.cpp
    src/depth.cpp
    src/error.cpp
    src/event_log.cpp
    src/file.cpp
    src/gl_projection.cpp
    src/log.cpp
    src/periodic_thread.cpp
    src/state_store.cpp
    src/time.cpp
    src/transform.cpp
    src/transform_json.cpp
    src/video_frame.cpp
  PUBLIC_LIBS Eigen3::Eigen tl::expected nlohmann_json::nlohmann_json spdlog::spdlog
  PRIVATE_LIBS tomlplusplus::tomlplusplus)
