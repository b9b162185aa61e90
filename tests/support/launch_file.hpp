#pragma once
/// @file launch_file.hpp
/// Test support: a copy of one of the bringup launch files that runs from anywhere, with some
/// components' parameters changed for the test.

#include <map>
#include <string>

namespace endoscan::test {

/// Component name -> parameter -> value, set inline (`parameters:`) on every entry of that component.
using ParameterOverrides = std::map<std::string, std::map<std::string, std::string>>;

/// Writes the launch file `source_path` to `path` with its `params` files made absolute (ctest
/// runs the tests elsewhere than the source tree) and `overrides` applied; returns `path`.
std::string write_launch_file(const std::string& source_path, const std::string& path,
                              const ParameterOverrides& overrides);

}  // namespace endoscan::test
