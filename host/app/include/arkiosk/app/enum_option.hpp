#pragma once
// A command-line option that takes one of a mode's names (core/enum_names.hpp): the help
// and the error list the same names as the configuration; an alias is read too.
#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "arkiosk/core/enum_names.hpp"

namespace arkiosk::app {

template <NamedEnum E>
CLI::Option* add_enum_option(CLI::App& command, const std::string& name, std::function<void(E)> set,
                             const std::string& help) {
  auto* option = command.add_option_function<std::string>(
      name, [set](const std::string& given) { set(*enum_named<E>(given)); }, help + ": " + choices_text<E>());
  // CLI11 puts the option's name in front: "--output: 'x' is not one of ...".
  option->check(CLI::Validator(
      [](std::string& given) {
        return enum_named<E>(given) ? std::string() : "'" + given + "' is not one of " + choices_text<E>();
      },
      "MODE"));
  return option;
}

// `target` stays empty unless the option is given (then the configured mode applies).
template <NamedEnum E>
CLI::Option* add_enum_option(CLI::App& command, const std::string& name, std::optional<E>& target,
                             const std::string& help) {
  return add_enum_option<E>(command, name, [&target](E value) { target = value; }, help);
}

// `target` holds the default until the option is given.
template <NamedEnum E>
CLI::Option* add_enum_option(CLI::App& command, const std::string& name, E& target, const std::string& help) {
  return add_enum_option<E>(command, name, [&target](E value) { target = value; },
                            help + " (default: " + std::string(name_of(target)) + ")");
}

}  // namespace arkiosk::app
