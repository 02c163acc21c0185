#include "arkiosk/core/state_store.hpp"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <limits>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/file.hpp"
#include "arkiosk/core/time.hpp"

namespace arkiosk {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kTempMarker = ".tmp-";

Status validate_name(std::string_view name) {
  const bool ok = !name.empty() && name.size() <= 64 &&
                  name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") ==
                      std::string_view::npos;
  if (ok) return {};
  return fail(Errc::invalid_argument, "state name '" + std::string(name) +
                                          "' must be 1-64 characters of a-z, 0-9, '_' or '-'");
}

// Temporary files are ".<name>.json.tmp-<pid>-<n>"; one whose writer is gone is debris.
bool is_orphan_temp(const fs::path& file) {
  const std::string name = file.filename().string();
  const auto marker = name.find(kTempMarker);
  if (name.empty() || name[0] != '.' || marker == std::string::npos) return false;
  const long pid = std::strtol(name.c_str() + marker + kTempMarker.size(), nullptr, 10);
  return pid <= 0 || (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH);
}

}  // namespace

Result<StateStore> StateStore::open(const fs::path& directory) {
  std::error_code ec;
  fs::create_directories(directory, ec);
  if (ec || !fs::is_directory(directory)) {
    return fail(Errc::io, "cannot create state directory " + directory.string() + ": " +
                              (ec ? ec.message() : "a file of that name is in the way"));
  }
  if (auto ok = require_private(directory, "state directory"); !ok) return tl::unexpected(ok.error());
  for (const auto& item : fs::directory_iterator(directory, ec)) {
    if (item.is_regular_file() && is_orphan_temp(item.path())) fs::remove(item.path(), ec);
  }
  return StateStore(directory);
}

fs::path StateStore::path_of(std::string_view name) const {
  return dir_ / (std::string(name) + ".json");
}

fs::path StateStore::previous_path_of(std::string_view name) const {
  return dir_ / (std::string(name) + ".prev.json");
}

bool StateStore::exists(std::string_view name) const {
  std::error_code ec;
  return validate_name(name) && fs::is_regular_file(path_of(name), ec);
}

Status StateStore::save(std::string_view name, const StateDocument& doc) const {
  if (auto ok = validate_name(name); !ok) return ok;
  if (doc.kind.empty()) return fail(Errc::invalid_argument, "state document needs a kind");

  const nlohmann::json envelope = {{"arkiosk_state", kEnvelopeVersion},
                                   {"kind", doc.kind},
                                   {"schema", doc.schema},
                                   {"saved_unix_ns", wall_clock_ns()},
                                   {"data", doc.data}};
  std::string bytes;
  try {
    bytes = envelope.dump(2) + "\n";
  } catch (const nlohmann::json::exception& e) {  // e.g. a string that is not UTF-8
    return fail(Errc::invalid_argument,
                "state document '" + std::string(name) + "' cannot be stored: " + e.what());
  }

  static std::atomic<unsigned> counter{0};
  const auto temp_for = [&](std::string_view file) {
    return dir_ / ("." + std::string(file) + std::string(kTempMarker) + std::to_string(::getpid()) + "-" +
                   std::to_string(counter++));
  };
  const fs::path final_path = path_of(name);
  const auto not_saved = [&](const Error& e) {
    return fail(e.code, "state document '" + std::string(name) + "' not saved (the stored one is unchanged): " + e.message);
  };
  // The document being replaced becomes the last good version, if it is one.
  if (auto current = read_file(final_path); current && parse_state_document(*current, final_path.string(), doc.kind)) {
    const fs::path previous = previous_path_of(name);
    if (auto kept = write_file_atomically(previous, *current, temp_for(previous.filename().string())); !kept)
      return not_saved(kept.error());
  }
  if (auto saved = write_file_atomically(final_path, bytes, temp_for(final_path.filename().string())); !saved)
    return not_saved(saved.error());
  emit_event("state_saved", {{"name", name}, {"kind", doc.kind}, {"path", final_path.string()}});
  return {};
}

Result<std::string> StateStore::set_aside(std::string_view name, std::string_view expected_kind) const {
  if (auto ok = validate_name(name); !ok) return tl::unexpected(ok.error());
  const fs::path path = path_of(name);
  const auto seconds = wall_clock_ns() / 1'000'000'000;
  std::error_code ec;
  fs::path aside = dir_ / (path.filename().string() + ".corrupt-" + std::to_string(seconds));
  for (int n = 2; fs::exists(aside, ec); ++n)
    aside = dir_ / (path.filename().string() + ".corrupt-" + std::to_string(seconds) + "-" + std::to_string(n));
  if (::rename(path.c_str(), aside.c_str()) != 0) {
    return fail(Errc::io, "cannot set " + path.string() + " aside as " + aside.string() + ": " + std::strerror(errno));
  }
  std::string done = "set aside as " + aside.filename().string();
  const fs::path previous = previous_path_of(name);
  auto text = read_file(previous);
  nlohmann::json event = {{"name", name}, {"path", path.string()}, {"aside", aside.string()},
                          {"restored", false}, {"restored_saved_unix_ns", nullptr}};
  if (!text) {
    done += "; no earlier version to put back";
  } else if (auto doc = parse_state_document(*text, previous.string(), expected_kind); !doc) {
    done += "; the earlier version is unusable too (" + doc.error().message + ")";
  } else if (::rename(previous.c_str(), path.c_str()) != 0) {
    done += "; the earlier version could not be put back: " + std::string(std::strerror(errno));
  } else {
    const std::time_t saved = static_cast<std::time_t>(doc->saved_unix_ns / 1'000'000'000);
    char when[32] = "an unknown time";
    if (std::tm utc{}; gmtime_r(&saved, &utc)) std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", &utc);
    done += "; the last good version, saved " + std::string(when) + ", put back";
    event["restored"] = true;
    event["restored_saved_unix_ns"] = doc->saved_unix_ns;
  }
  // The renames must survive a power cut too.
  if (const int fd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  emit_event("state_set_aside", event);
  return done;
}

Result<StateDocument> parse_state_document(std::string_view text, std::string_view source,
                                           std::string_view expected_kind) {
  const std::string where(source);
  const auto json = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  const auto bad = [&](const std::string& why) {
    return fail(Errc::parse, where + ": not an arkiosk state document: " + why);
  };
  if (json.is_discarded()) return bad("the JSON is malformed or truncated");
  if (!json.is_object()) return bad("the top level is not an object");
  const auto version = json.find("arkiosk_state");
  if (version == json.end() || !version->is_number_integer())
    return bad("no integer \"arkiosk_state\" version");
  const auto v = version->get<std::int64_t>();
  if (v > StateStore::kEnvelopeVersion || v < 1) {
    return fail(Errc::version, where + ": state format version " + std::to_string(v) +
                                   " is not supported (this build reads 1 to " +
                                   std::to_string(StateStore::kEnvelopeVersion) + ")");
  }
  const auto kind = json.find("kind");
  const auto schema = json.find("schema");
  const auto saved = json.find("saved_unix_ns");
  const auto data = json.find("data");
  if (kind == json.end() || !kind->is_string()) return bad("no string \"kind\"");
  if (schema == json.end() || !schema->is_number_integer()) return bad("no integer \"schema\"");
  const auto schema_version = schema->get<std::int64_t>();
  if (schema_version < 1 || schema_version > std::numeric_limits<int>::max())
    return bad("\"schema\" " + std::to_string(schema_version) + " is not a positive version");
  if (saved == json.end() || !saved->is_number_integer())
    return bad("no integer \"saved_unix_ns\"");
  if (data == json.end()) return bad("no \"data\"");
  if (kind->get<std::string>() != expected_kind) {
    return fail(Errc::invalid_argument, where + ": holds a '" + kind->get<std::string>() +
                                            "' document, expected '" +
                                            std::string(expected_kind) + "'");
  }
  return StateDocument{kind->get<std::string>(), static_cast<int>(schema_version),
                       saved->get<std::int64_t>(), *data};
}

Result<StateDocument> StateStore::load(std::string_view name,
                                       std::string_view expected_kind) const {
  if (auto ok = validate_name(name); !ok) return tl::unexpected(ok.error());
  const fs::path path = path_of(name);
  auto text = read_file(path);
  if (!text) {
    if (text.error().code == Errc::not_found)
      return fail(Errc::not_found, path.string() + ": no saved state");
    return tl::unexpected(text.error());
  }
  if (auto ok = require_private(path, "state document"); !ok) return tl::unexpected(ok.error());
  return parse_state_document(*text, path.string(), expected_kind);
}

}  // namespace arkiosk
