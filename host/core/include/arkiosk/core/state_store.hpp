#pragma once
// The versioned, atomic store for calibration state (JSON under /var/lib/arkiosk).
//
// save() writes a temporary file in the same directory, fsyncs it, renames it over
// the old document and fsyncs the directory. A crash or power cut at any point leaves
// either the old document or the new one, never a torn file.
//
// save() also keeps the document it replaces, when that one was readable, as
// <name>.prev.json: the last good version. A document found unusable at start (torn by a
// filesystem that lost its data, edited by hand, ...) is set aside, never deleted, and
// the last good version is put back in its place (set_aside()).
//
// Files another user could have written are refused (require_private): the directory
// at open(), each document at load().
//
// On disk: {"arkiosk_state": 1, "kind": "...", "schema": N, "saved_unix_ns": ...,
//           "data": {...}}. "arkiosk_state" is the envelope's version, "schema" the
// version of the payload that its module defines.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "arkiosk/core/error.hpp"

namespace arkiosk {

struct StateDocument {
  std::string kind;    // what the payload is, e.g. "camera_calibration"
  int schema = 1;      // payload version, owned by the module that writes it
  std::int64_t saved_unix_ns = 0;
  nlohmann::json data;
};

// The pure parser behind StateStore::load(): bytes to a document, never throwing.
// `source` names the input in messages. Errors as for StateStore::load().
Result<StateDocument> parse_state_document(std::string_view text, std::string_view source,
                                           std::string_view expected_kind);

class StateStore {
 public:
  static constexpr int kEnvelopeVersion = 1;

  // Creates the directory if needed and removes temporary files a crash left behind.
  // Fails with permission when the directory is writable by every user or owned by
  // another user.
  static Result<StateStore> open(const std::filesystem::path& directory);

  // Names are [a-z0-9_-]{1,64}; the file is <directory>/<name>.json. A readable
  // document it replaces becomes <name>.prev.json first; if that cannot be written (a
  // full disk), nothing changes and the error says so.
  Status save(std::string_view name, const StateDocument& document) const;

  // Fails with not_found when absent, parse when the file is not a valid envelope,
  // version when it is newer than this build understands, invalid_argument when its
  // kind is not expected_kind, and permission when another user could have written it.
  Result<StateDocument> load(std::string_view name, std::string_view expected_kind) const;

  // For a document that is there but cannot be used: renames it to
  // <name>.json.corrupt-<unix seconds>[-n], so nothing is lost, and puts its previous
  // version back in its place when that one is a readable document of expected_kind.
  // Returns what it did, in words for the log and the screen.
  Result<std::string> set_aside(std::string_view name, std::string_view expected_kind) const;

  bool exists(std::string_view name) const;
  std::filesystem::path path_of(std::string_view name) const;
  std::filesystem::path previous_path_of(std::string_view name) const;  // <name>.prev.json
  const std::filesystem::path& directory() const { return dir_; }

 private:
  explicit StateStore(std::filesystem::path dir) : dir_(std::move(dir)) {}
  std::filesystem::path dir_;
};

}  // namespace arkiosk
