#include "arkiosk/core/log.hpp"

#include <mutex>
#include <string>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace arkiosk {
namespace {
std::mutex& registry_mutex() {
  static std::mutex m;
  return m;
}
}  // namespace

std::shared_ptr<spdlog::logger> logger(std::string_view module) {
  const std::lock_guard lock(registry_mutex());
  const std::string name(module);
  if (auto existing = spdlog::get(name)) return existing;
  // One stderr sink shared by all modules, so lines never interleave mid-line.
  static const auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto created = std::make_shared<spdlog::logger>(name, sink);
  created->set_level(spdlog::get_level());
  created->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  spdlog::register_logger(created);
  return created;
}

Status set_log_level(std::string_view level) {
  for (const char* allowed : kLogLevels) {
    if (level == allowed) {
      spdlog::set_level(spdlog::level::from_str(std::string(level)));
      return {};
    }
  }
  return fail(Errc::invalid_argument,
              "log level '" + std::string(level) +
                  "' is not one of trace, debug, info, warn, error, critical, off");
}

}  // namespace arkiosk
