#include "arkiosk/core/log.hpp"

#include <mutex>
#include <string>

#include <spdlog/sinks/dist_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace arkiosk {
namespace {
std::mutex& registry_mutex() {
  static std::mutex m;
  return m;
}

// Every logger writes to this one sink: stderr, and whatever add_log_sink() adds. One
// shared sink, so lines never interleave mid-line.
const std::shared_ptr<spdlog::sinks::dist_sink_mt>& shared_sink() {
  static const auto sink = [] {
    auto dist = std::make_shared<spdlog::sinks::dist_sink_mt>();
    dist->add_sink(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
    return dist;
  }();
  return sink;
}
}  // namespace

std::shared_ptr<spdlog::logger> logger(std::string_view module) {
  const std::lock_guard lock(registry_mutex());
  const std::string name(module);
  if (auto existing = spdlog::get(name)) return existing;
  auto created = std::make_shared<spdlog::logger>(name, shared_sink());
  created->set_level(spdlog::get_level());
  created->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  spdlog::register_logger(created);
  return created;
}

void add_log_sink(std::shared_ptr<spdlog::sinks::sink> sink) { shared_sink()->add_sink(std::move(sink)); }

void remove_log_sink(const std::shared_ptr<spdlog::sinks::sink>& sink) { shared_sink()->remove_sink(sink); }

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
