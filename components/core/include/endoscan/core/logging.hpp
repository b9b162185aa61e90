#pragma once
/// @file logging.hpp
/// The one logger family of the process: spdlog loggers named after components.

#include <spdlog/spdlog.h>

#include <memory>
#include <string>

namespace endoscan::core {

/// The logger for `component_name`, created on first use and sharing the process's sinks
/// (stderr, coloured on a terminal). Its level follows ENDOSCAN_LOG_LEVEL
/// (trace, debug, info, warn, error; default info) or set_log_level().
std::shared_ptr<spdlog::logger> logger(const std::string& component_name);

/// Sets the level of every logger, now and later; false for an unknown level name.
bool set_log_level(const std::string& level_name);

}  // namespace endoscan::core
