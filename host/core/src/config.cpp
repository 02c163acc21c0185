#include "arkiosk/core/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <sstream>
#include <tuple>

#include <toml++/toml.h>

#include "arkiosk/core/file.hpp"

namespace arkiosk {

struct ConfigSchema::Entry {
  enum class Type { boolean, integer, real, string, named };
  std::string key;
  Type type;
  void* target;
  double min = 0, max = 0;
  std::vector<std::string> allowed;  // string: empty for any; named: the names offered
  std::string help;
  // named (a mode, add_enum): every spelling read, aliases included, and the target's setter and getter.
  std::vector<std::string> accepted = {};
  std::function<void(const std::string&)> set = {};
  std::function<std::string()> get = {};
};

namespace {

using Entry = ConfigSchema::Entry;
// A validated value waiting to be applied; only the member of the entry's type is set.
struct Value {
  bool boolean = false;
  std::int64_t integer = 0;
  double real = 0;
  std::string string;

  static Value of(bool b) { return {b, 0, 0, {}}; }
  static Value of(std::int64_t i) { return {false, i, 0, {}}; }
  static Value of(double r) { return {false, 0, r, {}}; }
  static Value of(std::string s) { return {false, 0, 0, std::move(s)}; }
};

std::string format_real(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  std::string s = buf;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

// A TOML string literal, escaped by toml++ itself so that it always parses back.
std::string quote(const std::string& s) {
  const toml::value<std::string> value(s);
  std::ostringstream out;  // always "basic" strings, with escapes, on one line
  out << toml::toml_formatter{value, toml::format_flags::allow_unicode_strings};
  return out.str();
}

std::string join(const std::vector<std::string>& items, const char* sep) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : sep) + item;
  return out;
}

std::string allowed_text(const Entry& e) {
  switch (e.type) {
    case Entry::Type::boolean: return "true or false";
    case Entry::Type::integer:
      return "an integer from " + std::to_string(static_cast<std::int64_t>(e.min)) + " to " +
             std::to_string(static_cast<std::int64_t>(e.max));
    case Entry::Type::real:
      return "a number from " + format_real(e.min) + " to " + format_real(e.max);
    case Entry::Type::string:
    case Entry::Type::named:
      if (e.allowed.empty()) return "any string";
      {
        std::vector<std::string> q;
        for (const auto& a : e.allowed) q.push_back(quote(a));
        return "one of " + join(q, ", ");
      }
  }
  return {};
}

std::string node_text(const toml::node& node) {
  if (auto s = node.as_string()) return quote(s->get());
  std::ostringstream out;
  if (node.is_table()) return "a table";
  if (node.is_array()) return "an array";
  node.visit([&](const auto& value) { out << value; });
  return out.str();
}

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a floating-point number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    default: return "a date or time";
  }
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

class Loader {
 public:
  Loader(const std::vector<Entry>& entries, std::string_view source)
      : entries_(entries), source_(source) {}

  void walk(const toml::table& table, const std::string& prefix) {
    for (const auto& [name, node] : table) {
      const std::string key = prefix.empty() ? std::string(name.str())
                                             : prefix + "." + std::string(name.str());
      if (const auto* entry = find(key)) {
        check(*entry, key, node);
      } else if (is_table_prefix(key)) {
        if (const auto* sub = node.as_table()) {
          walk(*sub, key);
        } else {
          error(node, "key '" + key + "' = " + node_text(node) + " is " + type_name(node) +
                          "; expected the table [" + key + "]");
        }
      } else {
        unknown(key, name, node);
      }
    }
  }

  // Errors in file order, each "file:line:column: message".
  std::vector<std::string> sorted_errors() const {
    auto copy = errors_;
    std::sort(copy.begin(), copy.end(), [](const auto& a, const auto& b) {
      return std::tie(a.line, a.column) < std::tie(b.line, b.column);
    });
    std::vector<std::string> out;
    for (const auto& e : copy)
      out.push_back(std::string(source_) + ":" + std::to_string(e.line) + ":" +
                    std::to_string(e.column) + ": " + e.message);
    return out;
  }

  std::vector<std::pair<const Entry*, Value>> values;

 private:
  const Entry* find(const std::string& key) const {
    for (const auto& e : entries_)
      if (e.key == key) return &e;
    return nullptr;
  }

  bool is_table_prefix(const std::string& key) const {
    return std::any_of(entries_.begin(), entries_.end(),
                       [&](const Entry& e) { return e.key.rfind(key + ".", 0) == 0; });
  }

  struct Located {
    unsigned line, column;
    std::string message;
  };

  void error(const toml::source_region& at, std::string message) {
    errors_.push_back({at.begin.line, at.begin.column, std::move(message)});
  }
  void error(const toml::node& node, std::string message) {
    error(node.source(), std::move(message));
  }

  void unknown(const std::string& key, const toml::key& name, const toml::node& node) {
    std::string hint;
    std::size_t best = 3;
    for (const auto& e : entries_) {
      const std::size_t d = edit_distance(key, e.key);
      if (d < best) {
        best = d;
        hint = "; did you mean '" + e.key + "'?";
      }
    }
    if (hint.empty()) {
      std::vector<std::string> known;
      for (const auto& e : entries_) known.push_back(e.key);
      hint = "; known keys: " + join(known, ", ");
    }
    const std::string what = node.is_table()
                                 ? "unknown table [" + key + "]"
                                 : "unknown key '" + key + "' = " + node_text(node);
    error(name.source(), what + hint);
  }

  void check(const Entry& e, const std::string& key, const toml::node& node) {
    const std::string head = "key '" + key + "' = " + node_text(node);
    const std::string want = "; allowed: " + allowed_text(e);
    switch (e.type) {
      case Entry::Type::boolean:
        if (auto v = node.value_exact<bool>()) return accept(e, Value::of(*v));
        return error(node, head + " is " + type_name(node) + want);
      case Entry::Type::integer:
        if (auto v = node.value_exact<std::int64_t>()) {
          if (static_cast<double>(*v) < e.min || static_cast<double>(*v) > e.max)
            return error(node, head + " is out of range" + want);
          return accept(e, Value::of(*v));
        }
        return error(node, head + " is " + type_name(node) + want);
      case Entry::Type::real:
        if (node.is_number()) {
          const double v = node.is_integer() ? static_cast<double>(*node.value<std::int64_t>())
                                             : *node.value<double>();
          if (!std::isfinite(v) || v < e.min || v > e.max)
            return error(node, head + " is out of range" + want);
          return accept(e, Value::of(v));
        }
        return error(node, head + " is " + type_name(node) + want);
      case Entry::Type::string:
        if (auto v = node.value_exact<std::string>()) {
          if (!e.allowed.empty() &&
              std::find(e.allowed.begin(), e.allowed.end(), *v) == e.allowed.end())
            return error(node, head + " is not allowed" + want);
          return accept(e, Value::of(*v));
        }
        return error(node, head + " is " + type_name(node) + want);
      case Entry::Type::named:
        if (auto v = node.value_exact<std::string>()) {
          if (std::find(e.accepted.begin(), e.accepted.end(), *v) == e.accepted.end())
            return error(node, head + " is not allowed" + want);
          return accept(e, Value::of(*v));
        }
        return error(node, head + " is " + type_name(node) + want);
    }
  }

  void accept(const Entry& e, Value v) { values.emplace_back(&e, std::move(v)); }

  const std::vector<Entry>& entries_;
  std::string_view source_;
  std::vector<Located> errors_;
};

void apply(const Entry& e, const Value& v) {
  switch (e.type) {
    case Entry::Type::boolean: *static_cast<bool*>(e.target) = v.boolean; break;
    case Entry::Type::integer: *static_cast<int*>(e.target) = static_cast<int>(v.integer); break;
    case Entry::Type::real: *static_cast<double*>(e.target) = v.real; break;
    case Entry::Type::string: *static_cast<std::string*>(e.target) = v.string; break;
    case Entry::Type::named: e.set(v.string); break;
  }
}

std::string default_text(const Entry& e) {
  switch (e.type) {
    case Entry::Type::boolean: return *static_cast<bool*>(e.target) ? "true" : "false";
    case Entry::Type::integer: return std::to_string(*static_cast<int*>(e.target));
    case Entry::Type::real: return format_real(*static_cast<double*>(e.target));
    case Entry::Type::string: return quote(*static_cast<std::string*>(e.target));
    case Entry::Type::named: return quote(e.get());
  }
  return {};
}

}  // namespace

ConfigSchema::ConfigSchema() = default;
ConfigSchema::~ConfigSchema() = default;

ConfigSchema& ConfigSchema::add(Entry entry) {
  entries_.push_back(std::move(entry));
  return *this;
}

ConfigSchema& ConfigSchema::add_bool(std::string key, bool* target, std::string help) {
  return add({std::move(key), Entry::Type::boolean, target, 0, 0, {}, std::move(help)});
}

ConfigSchema& ConfigSchema::add_integer(std::string key, int* target, int min, int max,
                                        std::string help) {
  return add({std::move(key), Entry::Type::integer, target, static_cast<double>(min),
              static_cast<double>(max), {}, std::move(help)});
}

ConfigSchema& ConfigSchema::add_real(std::string key, double* target, double min, double max,
                                     std::string help) {
  return add({std::move(key), Entry::Type::real, target, min, max, {}, std::move(help)});
}

ConfigSchema& ConfigSchema::add_string(std::string key, std::string* target,
                                       std::vector<std::string> allowed, std::string help) {
  return add({std::move(key), Entry::Type::string, target, 0, 0, std::move(allowed),
              std::move(help)});
}

ConfigSchema& ConfigSchema::add_named(std::string key, std::vector<std::string> offered,
                                      std::vector<std::string> accepted, std::function<void(const std::string&)> set,
                                      std::function<std::string()> get, std::string help) {
  return add({std::move(key), Entry::Type::named, nullptr, 0, 0, std::move(offered), std::move(help),
              std::move(accepted), std::move(set), std::move(get)});
}

Status ConfigSchema::load_string(std::string_view text, std::string_view source) const {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& begin = e.source().begin;
    return fail(Errc::parse, std::string(source) + ":" + std::to_string(begin.line) + ":" +
                                 std::to_string(begin.column) + ": not valid TOML: " +
                                 std::string(e.description()));
  }
  Loader loader(entries_, source);
  loader.walk(root, "");
  if (auto errors = loader.sorted_errors(); !errors.empty())
    return fail(Errc::invalid_argument, join(errors, "\n"));
  for (const auto& [entry, value] : loader.values) apply(*entry, value);
  return {};
}

Status ConfigSchema::load_file(const std::filesystem::path& path) const {
  auto text = read_file(path);
  if (!text) {
    return fail(text.error().code, text.error().message + " (configuration file)");
  }
  if (auto ok = require_private(path, "configuration file"); !ok) return ok;
  return load_string(*text, path.string());
}

std::string ConfigSchema::describe() const {
  std::map<std::string, std::vector<const Entry*>> by_table;
  std::vector<std::string> order;
  for (const auto& e : entries_) {
    const auto dot = e.key.rfind('.');
    const std::string table = dot == std::string::npos ? "" : e.key.substr(0, dot);
    if (!by_table.count(table)) {
      // Keys outside any table must come before the first [table] header.
      order.insert(table.empty() ? order.begin() : order.end(), table);
    }
    by_table[table].push_back(&e);
  }
  std::string out;
  for (const auto& table : order) {
    if (!table.empty()) out += (out.empty() ? "" : "\n") + std::string("[") + table + "]\n";
    for (const Entry* e : by_table[table]) {
      const auto dot = e->key.rfind('.');
      out += "# " + e->help + " (" + allowed_text(*e) + ")\n";
      out += e->key.substr(dot == std::string::npos ? 0 : dot + 1) + " = " + default_text(*e) +
             "\n";
    }
  }
  return out;
}

}  // namespace arkiosk
