#pragma once
/// @file params.hpp
/// ROS 2 parameter YAML, declared parameters with description, default and range.

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace endoscan::core {

/// A parameter problem that must stop start-up. what() is one line:
/// "<file>: <key>: <reason>", naming where the value came from.
class ParameterError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Inclusive numeric bounds; unset ends are unbounded. Applies element-wise to arrays.
struct Range {
  std::optional<double> min;
  std::optional<double> max;
};

/// One declared parameter, as `endoscan params` and error messages describe it.
struct ParamDescription {
  std::string key;
  std::string type;
  std::string default_value;
  std::string value;
  std::string description;
  std::string constraint;
  std::string source;  ///< file the value came from, or "default"
};

/// A value given for a key, and where it came from (a file path or "command line").
struct GivenValue {
  YAML::Node value;
  std::string source;
};

/// The parameters of one node: the values given to it (from ROS 2 parameter YAML files and
/// command-line overrides) and the declarations its component makes in its constructor.
/// `declare()` returns the given value if there is one, else the default, after checking
/// its type and range; `check_all_declared()` then rejects keys nobody declared, so a typo
/// never silently falls back to a default. Declaring is bookkeeping, not a change of the
/// values, which is why the declare functions are const.
class Params {
 public:
  Params() = default;
  Params(std::string node_name, std::map<std::string, GivenValue> given);

  bool declare(const std::string& key, bool default_value, const std::string& description) const;
  std::int64_t declare(const std::string& key, std::int64_t default_value,
                       const std::string& description, const Range& range = {}) const;
  int declare(const std::string& key, int default_value, const std::string& description,
              const Range& range = {}) const;
  double declare(const std::string& key, double default_value, const std::string& description,
                 const Range& range = {}) const;
  std::string declare(const std::string& key, const std::string& default_value,
                      const std::string& description,
                      const std::vector<std::string>& choices = {}) const;
  std::string declare(const std::string& key, const char* default_value,
                      const std::string& description,
                      const std::vector<std::string>& choices = {}) const;
  std::vector<double> declare(const std::string& key, const std::vector<double>& default_value,
                              const std::string& description, const Range& range = {}) const;
  std::vector<std::string> declare(const std::string& key,
                                   const std::vector<std::string>& default_value,
                                   const std::string& description) const;

  /// Sets or replaces a value (`-p key:=value` on the command line).
  void set(const std::string& key, const std::string& yaml_value, const std::string& source);
  /// Throws ParameterError naming the first given key that no declare() call asked for.
  void check_all_declared() const;

  const std::string& node_name() const { return node_name_; }
  const std::vector<ParamDescription>& declarations() const { return declarations_; }
  bool has_value(const std::string& key) const { return given_.count(key) != 0; }

 private:
  const GivenValue* find_given(const std::string& key) const;
  void record(ParamDescription description) const;
  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;

  std::string node_name_;
  std::map<std::string, GivenValue> given_;
  mutable std::vector<ParamDescription> declarations_;
};

/// ROS 2 parameter YAML files (`node_name: ros__parameters: {...}`, nested keys flattened
/// to "a.b"), loaded once per process and split per node. Node keys may be `name`,
/// `/name` or the wildcard `/**`; later files override earlier ones.
class ParameterFiles {
 public:
  /// Throws ParameterError ("<file>: <reason>") on unreadable or malformed YAML.
  static ParameterFiles load(const std::vector<std::string>& paths);

  /// The values for one node. Throws ParameterError when files were given but none of
  /// them has a section for this node (almost always a misspelt node name).
  Params for_node(const std::string& node_name) const;

 private:
  struct Section {
    std::string node_key;
    std::string file;
    std::map<std::string, YAML::Node> values;
  };
  std::vector<Section> sections_;
  std::vector<std::string> paths_;
};

}  // namespace endoscan::core
