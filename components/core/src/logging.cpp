#include "endoscan/core/logging.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <cstdlib>
#include <mutex>

namespace endoscan::core {
namespace {

std::mutex& registry_mutex() {
  static std::mutex mutex;
  return mutex;
}

spdlog::sink_ptr shared_sink() {
  static const spdlog::sink_ptr sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  return sink;
}

spdlog::level::level_enum& current_level() {
  static spdlog::level::level_enum level = [] {
    const char* env = std::getenv("ENDOSCAN_LOG_LEVEL");
    return env ? spdlog::level::from_str(env) : spdlog::level::info;
  }();
  return level;
}

}  // namespace

std::shared_ptr<spdlog::logger> logger(const std::string& component_name) {
  std::lock_guard<std::mutex> lock(registry_mutex());
  if (auto existing = spdlog::get(component_name)) return existing;
  auto created = std::make_shared<spdlog::logger>(component_name, shared_sink());
  created->set_pattern("[%H:%M:%S.%e] [%^%l%$] [%n] %v");
  created->set_level(current_level());
  spdlog::register_logger(created);
  return created;
}

bool set_log_level(const std::string& level_name) {
  const auto level = spdlog::level::from_str(level_name);
  if (level == spdlog::level::off && level_name != "off") return false;
  std::lock_guard<std::mutex> lock(registry_mutex());
  current_level() = level;
  spdlog::set_level(level);
  return true;
}

}  // namespace endoscan::core
