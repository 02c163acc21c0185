#pragma once
// Errors as values: every fallible call returns Result<T>, an expected-or-error
// (tl::expected, which std::expected replaces once the toolchain is C++23).
// Exceptions never cross a module boundary.
#include <string>
#include <string_view>
#include <utility>

#include <tl/expected.hpp>

namespace arkiosk {

enum class Errc {
  invalid_argument,  // a value the caller passed or a file held is not allowed
  parse,             // text or bytes that do not follow their format
  io,                // the operating system refused (open, write, fsync, rename ...)
  not_found,         // a file, key or device that is not there
  version,           // a format version this build does not understand
  device,            // a device misbehaved or vanished
  timeout,
  numeric,           // an iteration did not converge, a matrix was singular
  permission,        // a file another user could have written (mode or owner)
};

std::string_view to_string(Errc code);

struct Error {
  Errc code;
  std::string message;  // names the file, key, device or input and what would be right
};

template <class T>
using Result = tl::expected<T, Error>;
using Status = Result<void>;

inline tl::unexpected<Error> fail(Errc code, std::string message) {
  return tl::unexpected<Error>(Error{code, std::move(message)});
}

}  // namespace arkiosk
