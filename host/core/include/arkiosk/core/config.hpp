#pragma once
// TOML configuration with validation. A module declares its keys by binding them to
// the fields of its settings struct; the struct's initial values are the defaults.
//
//   Settings s;
//   ConfigSchema schema;
//   schema.add_integer("camera.width", &s.width, 16, 8192, "frame width in pixels");
//   if (auto ok = schema.load_file("/etc/arkiosk/arkiosk.toml"); !ok) { ... }
//
// Loading is all or nothing: on any error no field changes. Every error names the
// file, the line, the key, the value and what is allowed; all errors are reported
// at once, one per line. Unknown keys are errors (a typo must not pass silently).
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "arkiosk/core/enum_names.hpp"
#include "arkiosk/core/error.hpp"

namespace arkiosk {

class ConfigSchema {
 public:
  ConfigSchema();
  ConfigSchema(const ConfigSchema&) = delete;
  ConfigSchema& operator=(const ConfigSchema&) = delete;
  ~ConfigSchema();

  // Keys are dotted paths: "table.key". Targets must outlive the schema.
  ConfigSchema& add_bool(std::string key, bool* target, std::string help);
  ConfigSchema& add_integer(std::string key, int* target, int min, int max, std::string help);
  ConfigSchema& add_real(std::string key, double* target, double min, double max,
                         std::string help);
  // An empty `allowed` accepts any string.
  ConfigSchema& add_string(std::string key, std::string* target,
                           std::vector<std::string> allowed, std::string help);
  // A mode: one of the enum's names (core/enum_names.hpp), its aliases read too.
  template <NamedEnum E>
  ConfigSchema& add_enum(std::string key, E* target, std::string help) {
    std::vector<std::string> accepted;
    for (const auto& n : enum_table<E>()) accepted.emplace_back(n.name);
    return add_named(std::move(key), enum_choices<E>(), std::move(accepted),
                     [target](const std::string& name) { *target = *enum_named<E>(name); },
                     [target] { return std::string(name_of(*target)); }, std::move(help));
  }

  Status load_file(const std::filesystem::path& path) const;
  // source_name stands in for the file name in messages.
  Status load_string(std::string_view toml_text, std::string_view source_name) const;

  // Every key with its type, range, default and help, as a commented TOML file.
  std::string describe() const;

  struct Entry;  // defined in config.cpp

 private:
  ConfigSchema& add(Entry entry);
  ConfigSchema& add_named(std::string key, std::vector<std::string> offered, std::vector<std::string> accepted,
                          std::function<void(const std::string&)> set, std::function<std::string()> get,
                          std::string help);
  std::vector<Entry> entries_;
};

}  // namespace arkiosk
