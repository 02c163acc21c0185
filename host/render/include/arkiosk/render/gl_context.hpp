#pragma once
// A GLES 3 context with no window: EGL on Mesa's surfaceless platform (llvmpipe here, the
// board's GPU driver on the box). The compositor draws into its own framebuffers, so the
// same context serves headless rendering, tests and benchmarks.
#include <memory>
#include <string>

#include "arkiosk/core/error.hpp"

namespace arkiosk::render {

class HeadlessGl {
 public:
  // Creates the context and makes it current on the calling thread.
  static Result<std::unique_ptr<HeadlessGl>> create();
  ~HeadlessGl();
  HeadlessGl(const HeadlessGl&) = delete;
  HeadlessGl& operator=(const HeadlessGl&) = delete;

  std::string renderer() const;  // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  bool has_extension(const char* name) const;  // an EGL extension of the display

 private:
  HeadlessGl() = default;
  void* display_ = nullptr;
  void* context_ = nullptr;
};

}  // namespace arkiosk::render
