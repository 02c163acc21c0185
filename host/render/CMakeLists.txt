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

# The overlay's font: stb_truetype (its implementation from Debian's libstb, or compiled
# here: below) and DejaVu Sans from fonts-dejavu-core, whose paths are compiled in as the default.
arkiosk_find_pkgconfig(STB stb libstb-dev)
set(_dejavu_dirs /usr/share/fonts/truetype/dejavu)
find_file(ARKIOSK_FONT DejaVuSans.ttf PATHS ${_dejavu_dirs} DOC "the text overlay's default font")
find_file(ARKIOSK_BOLD_FONT DejaVuSans-Bold.ttf PATHS ${_dejavu_dirs} DOC "the text overlay's default bold font")
if(NOT ARKIOSK_FONT OR NOT ARKIOSK_BOLD_FONT)
  message(FATAL_ERROR
    "arkiosk: the fonts DejaVuSans.ttf and DejaVuSans-Bold.ttf were not found in ${_dejavu_dirs}.\n"
    "  Install the Debian package 'fonts-dejavu-core' (scripts/setup installs it),\n"
    "  or name the files with -DARKIOSK_FONT=... -DARKIOSK_BOLD_FONT=...")
endif()

# Debian's stb.pc names its libstb, which holds the implementations. A headers-only stb
# (the Yocto layer's recipe) names no library: then stb_truetype's implementation is
# compiled here. The box preset compiles it here too, so CI builds what the box does.
get_target_property(_stb_libs PkgConfig::STB INTERFACE_LINK_LIBRARIES)
if(_stb_libs)
  set(_stb_default OFF)
else()
  set(_stb_default ON)
endif()
option(ARKIOSK_STB_IMPLEMENTATION "compile stb_truetype's implementation (for an stb without libstb)" ${_stb_default})
if(ARKIOSK_STB_IMPLEMENTATION)
  set(_stb_sources src/stb_truetype_implementation.cpp)
  set(_stb_link "")
  # Sean Barrett's code, not ours: our warnings are not its warnings.
  set_source_files_properties(src/stb_truetype_implementation.cpp PROPERTIES COMPILE_OPTIONS "-w")
else()
  set(_stb_sources "")
  set(_stb_link PkgConfig::STB)
endif()

arkiosk_module(render KIND render
  SOURCES
    ${_stb_sources}
    src/compositor.cpp
    src/compositor_passes.cpp
    src/gl_context.cpp
    src/gl_program.cpp
    src/gl_util.cpp
    src/gltf.cpp
    src/gltf_material.cpp
    src/light_estimate.cpp
    src/lod.cpp
    src/mesh.cpp
    src/model_depth_source.cpp
    src/pbr.cpp
    src/scene.cpp
    src/shadow_pass.cpp
    src/text_overlay.cpp
    src/video_frame.cpp
    src/video_textures.cpp
    src/world_view.cpp
  MODULES core world
  PRIVATE_LIBS PkgConfig::EGL PkgConfig::GLESV2 tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF meshoptimizer::meshoptimizer ${_stb_link})
get_target_property(_stb_includes PkgConfig::STB INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(arkiosk_render PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated" ${_stb_includes})
target_compile_definitions(arkiosk_render PRIVATE ARKIOSK_FONT="${ARKIOSK_FONT}" ARKIOSK_BOLD_FONT="${ARKIOSK_BOLD_FONT}")
set(ARKIOSK_SHADER_DIR "${CMAKE_CURRENT_SOURCE_DIR}/shaders" PARENT_SCOPE)
