#pragma once
// Whole-file reads with errors that say what went wrong (a missing file, a directory
// where a file belongs, an I/O error part-way), so a bad read never looks like an empty
// or truncated document.
#include <filesystem>
#include <string>

#include "arkiosk/core/error.hpp"

namespace arkiosk {

// Errors: not_found; invalid_argument when the path is not a regular file; io otherwise.
Result<std::string> read_file(const std::filesystem::path& path);

}  // namespace arkiosk
