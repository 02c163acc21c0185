#pragma once
// Compiling and linking GLSL, with the driver's log in the error.
#include <GLES3/gl3.h>

#include <string_view>

#include "arkiosk/core/error.hpp"

namespace arkiosk::render::detail {

Result<GLuint> link_program(std::string_view name, const char* vertex, const char* fragment);

// The same with "#define <macro> <value>" inserted after the fragment shader's #version
// line: one program per variant, so no fragment pays for a branch it does not take.
Result<GLuint> link_variant(std::string_view name, const char* vertex, const char* fragment, std::string_view macro,
                            int value);

}  // namespace arkiosk::render::detail
