#pragma once
// Logging through spdlog, one named logger per module ("core", "tracker", "render"...),
// all writing to stderr (journald on the box). Never log inside the real-time loop.
#include <memory>
#include <string_view>

#include <spdlog/logger.h>

#include "arkiosk/core/error.hpp"

namespace arkiosk {

// The module's logger, created on first use at the current global level.
std::shared_ptr<spdlog::logger> logger(std::string_view module);

// One of trace, debug, info, warn, error, critical, off; applies to every logger.
Status set_log_level(std::string_view level);

inline constexpr const char* kLogLevels[] = {"trace", "debug", "info", "warn",
                                             "error", "critical", "off"};

}  // namespace arkiosk
