#pragma once
// Compiling and linking GLSL, with the driver's log in the error.
#include <GLES3/gl3.h>

#include <initializer_list>
#include <string_view>
#include <utility>

#include "arkiosk/core/error.hpp"

namespace arkiosk::render::detail {

Result<GLuint> link_program(std::string_view name, const char* vertex, const char* fragment);

// The same with "#define <macro> <value>" lines inserted after the fragment shader's
// #version line: one program per variant, so no fragment pays for a branch it does not take.
Result<GLuint> link_variant(std::string_view name, const char* vertex, const char* fragment,
                            std::initializer_list<std::pair<std::string_view, int>> defines);

}  // namespace arkiosk::render::detail
