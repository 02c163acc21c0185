#pragma once
// Whole-file reads with errors that say what went wrong (a missing file, a directory
// where a file belongs, an I/O error part-way), so a bad read never looks like an empty
// or truncated document.
#include <filesystem>
#include <string>
#include <string_view>

#include "arkiosk/core/error.hpp"

namespace arkiosk {

// Errors: not_found; invalid_argument when the path is not a regular file; io otherwise.
Result<std::string> read_file(const std::filesystem::path& path);

// Refuses a configuration or state file (or their directory) that a user other than root
// or this process's could have written: one writable by every user, or owned by another
// user. Such a file may have been tampered with, so it is not read. Errors: not_found,
// permission (naming the path, its mode and owner, and what would be right), io.
Status require_private(const std::filesystem::path& path, std::string_view what);

// Writes `bytes` so that a power cut leaves the old file or the new one, never a part:
// into `temp` (same directory; created exclusively), fsync, rename over `path`, fsync the
// directory. On failure `temp` is removed and the old file is untouched. An empty `temp`
// is "<path>.tmp-<pid>".
Status write_file_atomically(const std::filesystem::path& path, std::string_view bytes,
                             const std::filesystem::path& temp = {});

}  // namespace arkiosk
