#pragma once
// Logging through spdlog, one named logger per module ("core", "tracker", "render"...),
// all writing to stderr (journald on the box). Never log inside the real-time loop.
#include <memory>
#include <string_view>

#include <spdlog/logger.h>
#include <spdlog/sinks/sink.h>

#include "arkiosk/core/error.hpp"

namespace arkiosk {

// The module's logger, created on first use at the current global level.
std::shared_ptr<spdlog::logger> logger(std::string_view module);

// One of trace, debug, info, warn, error, critical, off; applies to every logger.
Status set_log_level(std::string_view level);

// Adds a sink beside stderr to every logger, made or still to make, until removed (the
// event stream mirrors the log's errors this way). A sink must not log.
void add_log_sink(std::shared_ptr<spdlog::sinks::sink> sink);
void remove_log_sink(const std::shared_ptr<spdlog::sinks::sink>& sink);

inline constexpr const char* kLogLevels[] = {"trace", "debug", "info", "warn",
                                             "error", "critical", "off"};

}  // namespace arkiosk
