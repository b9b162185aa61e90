#pragma once
/// @file text_file.hpp
/// Writing a small text file (calibrations, reports) with errors that name the path.

#include "endoscan/core/status.hpp"

#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace endoscan::core {

/// Writes `text` to `path`, creating its parent folders first. Every failure (folder,
/// open, write) returns an error that starts with the path, so the caller can pass it on
/// as it is. Header-only, so DDS-free libraries need no more than endoscan_status.
inline Status write_text_file(const std::string& path, const std::string& text) {
  std::error_code error;
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, error);
  if (error) return Status::error(path + ": cannot create folder: " + error.message());
  std::ofstream file(path);
  if (!file) return Status::error(path + ": cannot open for writing");
  file << text;
  file.close();
  if (!file) return Status::error(path + ": write failed");
  return Status::ok();
}

}  // namespace endoscan::core
