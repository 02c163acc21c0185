#pragma once
// Compiling and linking GLSL, with the driver's log in the error.
#include <GLES3/gl3.h>

#include <string_view>

#include "arkiosk/core/error.hpp"

namespace arkiosk::render::detail {

Result<GLuint> link_program(std::string_view name, const char* vertex, const char* fragment);

}  // namespace arkiosk::render::detail
