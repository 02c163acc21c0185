#include "arkiosk/core/error.hpp"

namespace arkiosk {

std::string_view to_string(Errc code) {
  switch (code) {
    case Errc::invalid_argument: return "invalid argument";
    case Errc::parse: return "parse error";
    case Errc::io: return "I/O error";
    case Errc::not_found: return "not found";
    case Errc::version: return "unsupported version";
    case Errc::device: return "device error";
    case Errc::timeout: return "timeout";
    case Errc::numeric: return "numerical failure";
    case Errc::permission: return "permission";
  }
  return "unknown error";
}

}  // namespace arkiosk
