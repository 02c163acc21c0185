# The shaders live as files (glslangValidator checks them in tests/render); CMake embeds
# them into a header, and re-runs when one changes.
set(_shader_header "${CMAKE_CURRENT_BINARY_DIR}/generated/arkiosk_render_shaders.hpp")
file(GLOB _shaders CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/shaders/*")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_shaders})  # an edit re-embeds
set(_text "#pragma once\n// Generated from host/render/shaders by host/render/CMakeLists.txt.\nnamespace arkiosk::render::shaders {\n")
foreach(_shader IN LISTS _shaders)
  file(READ "${_shader}" _source)
  get_filename_component(_name "${_shader}" NAME)
  string(MAKE_C_IDENTIFIER "${_name}" _id)
  string(APPEND _text "inline constexpr const char* ${_id} = R\"glsl(${_source})glsl\";\n")
endforeach()
string(APPEND _text "}  // namespace arkiosk::render::shaders\n")
file(CONFIGURE OUTPUT "${_shader_header}" CONTENT "${_text}" @ONLY)

arkiosk_module(render KIND render
  SOURCES
    src/compositor.cpp
    src/gl_context.cpp
    src/gl_program.cpp
    src/gl_util.cpp
    src/mesh.cpp
    src/model_depth_source.cpp
    src/scene.cpp
    src/video_frame.cpp
    src/video_textures.cpp
    src/world_view.cpp
  MODULES core world
  PRIVATE_LIBS PkgConfig::EGL PkgConfig::GLESV2 tinyobjloader::tinyobjloader)
target_include_directories(arkiosk_render PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated")
set(ARKIOSK_SHADER_DIR "${CMAKE_CURRENT_SOURCE_DIR}/shaders" PARENT_SCOPE)
