#pragma once
/// @file status.hpp
/// Error values for hot paths and I/O, where exceptions would be the wrong tool.

#include <string>
#include <utility>

namespace endoscan::core {

/// Outcome of an operation that can fail for reasons the caller must handle (bad input,
/// a dead peer, a corrupt file). Carries a human-readable message that says what went wrong
/// and, where possible, what to do next. Cheap to return when ok (no allocation).
class [[nodiscard]] Status {
 public:
  Status() = default;
  static Status ok() { return {}; }
  static Status error(std::string message) { return Status(std::move(message)); }

  bool is_ok() const { return !failed_; }
  explicit operator bool() const { return !failed_; }
  const std::string& message() const { return message_; }

 private:
  explicit Status(std::string message) : failed_(true), message_(std::move(message)) {}
  bool failed_ = false;
  std::string message_;
};

}  // namespace endoscan::core
