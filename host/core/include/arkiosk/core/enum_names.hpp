#pragma once
// A mode's names, declared once beside its enum. The configuration schema
// (ConfigSchema::add_enum), the command line, the menu and the generated docs all take
// them from that one table, so a name cannot be accepted in one place and ignored in
// another.
//
//   enum class Occlusion { none, model, depth };
//   inline constexpr EnumName<Occlusion> kOcclusionNames[] = {
//       {Occlusion::model, "model", "Model"}, {Occlusion::depth, "depth", "Depth"},
//       {Occlusion::none, "none", "Off"}, {Occlusion::none, "off", "Off", true}};
//   constexpr std::span<const EnumName<Occlusion>> enum_names(Occlusion) { return kOcclusionNames; }
//
// `enum_names` is found by argument-dependent lookup, so it lives in the enum's own
// namespace. The table's order is the order choices are offered in (the menu's too).
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "arkiosk/core/error.hpp"

namespace arkiosk {

// One name of an enumerator. `label` is what a screen shows ("Luma key"; empty: the
// name). An alias is a second or older spelling: read, never written or offered.
template <class E>
struct EnumName {
  E value;
  std::string_view name;
  std::string_view label = {};
  bool alias = false;
};

template <class E>
concept NamedEnum = std::is_enum_v<E> && requires(E e) {
  { enum_names(e) } -> std::convertible_to<std::span<const EnumName<E>>>;
};

template <NamedEnum E>
std::span<const EnumName<E>> enum_table() {
  return enum_names(E{});
}

// The enumerator's name: its first entry that is not an alias.
template <NamedEnum E>
std::string_view name_of(E value) {
  for (const auto& n : enum_table<E>())
    if (n.value == value && !n.alias) return n.name;
  return "?";  // a table missing an enumerator: runtime_modes_test checks every table
}

template <NamedEnum E>
std::string_view label_of(E value) {
  for (const auto& n : enum_table<E>())
    if (n.value == value && !n.alias) return n.label.empty() ? n.name : n.label;
  return "?";
}

// The values one may choose, in the table's order.
template <NamedEnum E>
std::vector<E> enum_values() {
  std::vector<E> out;
  for (const auto& n : enum_table<E>())
    if (!n.alias) out.push_back(n.value);
  return out;
}

// Their names, in the same order.
template <NamedEnum E>
std::vector<std::string> enum_choices() {
  std::vector<std::string> out;
  for (const auto& n : enum_table<E>())
    if (!n.alias) out.emplace_back(n.name);
  return out;
}

// "model, depth or none".
template <NamedEnum E>
std::string choices_text() {
  const auto names = enum_choices<E>();
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i)
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return out;
}

// Where the value is among enum_values(): a menu's Down presses from its first item; -1
// for a value the table lacks.
template <NamedEnum E>
int place_of(E value) {
  int place = 0;
  for (const auto& n : enum_table<E>()) {
    if (n.alias) continue;
    if (n.value == value) return place;
    ++place;
  }
  return -1;
}

// By name or alias, exactly as written.
template <NamedEnum E>
std::optional<E> enum_named(std::string_view name) {
  for (const auto& n : enum_table<E>())
    if (n.name == name) return n.value;
  return std::nullopt;
}

// `what` names where the name came from ("render.output", "--output").
template <NamedEnum E>
Result<E> parse_enum(std::string_view name, std::string_view what) {
  if (auto v = enum_named<E>(name)) return *v;
  return fail(Errc::invalid_argument,
              std::string(what) + ": '" + std::string(name) + "' is not one of " + choices_text<E>());
}

}  // namespace arkiosk
