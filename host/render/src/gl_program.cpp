#include "gl_program.hpp"

#include <string>
#include <vector>

namespace arkiosk::render::detail {
namespace {

Result<GLuint> compile(std::string_view name, GLenum type, const char* source) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<std::size_t>(std::max(length, 1)));
    glGetShaderInfoLog(shader, length, nullptr, log.data());
    glDeleteShader(shader);
    return fail(Errc::device, std::string(name) + (type == GL_VERTEX_SHADER ? " vertex" : " fragment") +
                                  " shader does not compile: " + log.data());
  }
  return shader;
}

}  // namespace

Result<GLuint> link_program(std::string_view name, const char* vertex, const char* fragment) {
  auto vs = compile(name, GL_VERTEX_SHADER, vertex);
  if (!vs) return vs;
  auto fs = compile(name, GL_FRAGMENT_SHADER, fragment);
  if (!fs) {
    glDeleteShader(*vs);
    return fs;
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, *vs);
  glAttachShader(program, *fs);
  glLinkProgram(program);
  glDeleteShader(*vs);
  glDeleteShader(*fs);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint length = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<std::size_t>(std::max(length, 1)));
    glGetProgramInfoLog(program, length, nullptr, log.data());
    glDeleteProgram(program);
    return fail(Errc::device, std::string(name) + " program does not link: " + log.data());
  }
  return program;
}

namespace {

std::string with_defines(const char* fragment, const std::vector<std::pair<const char*, int>>& defines,
                         std::string& label) {
  const std::string source = fragment;
  const std::size_t line = source.find('\n') + 1;
  std::string inserted;
  for (const auto& [macro, value] : defines) {
    inserted += "#define " + std::string(macro) + " " + std::to_string(value) + "\n";
    label += (label.empty() ? "" : ", ") + std::string(macro) + " " + std::to_string(value);
  }
  return source.substr(0, line) + inserted + source.substr(line);
}

}  // namespace

LazyProgram::LazyProgram(std::string name, const char* vertex, const char* fragment,
                         std::vector<std::pair<const char*, int>> defines)
    : name_(std::move(name)), vertex_(vertex), fragment_(fragment), defines_(std::move(defines)) {}

GLuint LazyProgram::get() {
  if (program_ != 0 || error_ || vertex_ == nullptr) return program_;
  std::string label;
  const std::string fragment = with_defines(fragment_, defines_, label);
  auto linked = link_program(label.empty() ? name_ : name_ + " (" + label + ")", vertex_, fragment.c_str());
  if (linked) {
    program_ = *linked;
  } else {
    error_ = linked.error();
  }
  return program_;
}

void LazyProgram::destroy() {
  if (program_ != 0) glDeleteProgram(program_);
  program_ = 0;
}

}  // namespace arkiosk::render::detail
