#pragma once
// Compiling and linking GLSL, with the driver's log in the error.
#include <GLES3/gl3.h>

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "arkiosk/core/error.hpp"

namespace arkiosk::render::detail {

Result<GLuint> link_program(std::string_view name, const char* vertex, const char* fragment);

// A program linked when a frame first draws with it, with "#define <macro> <value>"
// lines after the fragment shader's #version line (one program per variant, so no
// fragment pays for a branch it does not take). So a compositor links only the
// variants its frames use: a link is milliseconds on a GPU, tens of them on llvmpipe,
// and about a second under emulation (the kernel-in-the-loop VM), for each of twenty.
class LazyProgram {
 public:
  LazyProgram() = default;
  // `defines`' names are string literals (they live as long as the program).
  LazyProgram(std::string name, const char* vertex, const char* fragment,
              std::vector<std::pair<const char*, int>> defines = {});
  // The program, linked on the first call; 0 if that failed, and error() says why.
  GLuint get();
  const std::optional<Error>& error() const { return error_; }
  void destroy();  // with its context current

 private:
  std::string name_;
  const char* vertex_ = nullptr;
  const char* fragment_ = nullptr;
  std::vector<std::pair<const char*, int>> defines_;
  GLuint program_ = 0;
  std::optional<Error> error_;
};

}  // namespace arkiosk::render::detail
