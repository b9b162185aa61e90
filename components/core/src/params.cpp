#include "endoscan/core/params.hpp"

#include <algorithm>
#include <cerrno>
#include <limits>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace endoscan::core {
namespace {

constexpr const char* kRosParameters = "ros__parameters";

bool is_plain(const YAML::Node& node) { return node.Tag() == "?"; }

std::optional<std::int64_t> as_integer(const YAML::Node& node) {
  if (!node.IsScalar() || !is_plain(node)) return std::nullopt;
  const std::string& text = node.Scalar();
  if (text.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const long long value = std::strtoll(text.c_str(), &end, 10);
  if (errno != 0 || end != text.c_str() + text.size()) return std::nullopt;
  return static_cast<std::int64_t>(value);
}

std::optional<double> as_double(const YAML::Node& node) {
  if (!node.IsScalar() || !is_plain(node)) return std::nullopt;
  const std::string& text = node.Scalar();
  if (text == ".nan" || text == ".NaN" || text == ".NAN") return std::nullopt;
  if (text == ".inf" || text == "+.inf") return HUGE_VAL;
  if (text == "-.inf") return -HUGE_VAL;
  if (text.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (errno != 0 || end != text.c_str() + text.size() || std::isnan(value)) return std::nullopt;
  return value;
}

std::optional<bool> as_bool(const YAML::Node& node) {
  if (!node.IsScalar() || !is_plain(node)) return std::nullopt;
  const std::string& text = node.Scalar();
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;
  return std::nullopt;
}

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(15);
  out << value;
  return out.str();
}

std::string range_text(const Range& range) {
  if (range.min && range.max) {
    return "[" + format_number(*range.min) + ", " + format_number(*range.max) + "]";
  }
  if (range.min) return ">= " + format_number(*range.min);
  if (range.max) return "<= " + format_number(*range.max);
  return {};
}

// Empty if `value` is inside `range`, otherwise why not.
std::string range_error(double value, const Range& range) {
  if (range.min && value < *range.min) {
    return format_number(value) + " is below the minimum " + format_number(*range.min);
  }
  if (range.max && value > *range.max) {
    return format_number(value) + " is above the maximum " + format_number(*range.max);
  }
  return {};
}

std::string join(const std::vector<std::string>& items, const char* separator) {
  std::string text;
  for (const auto& item : items) text += (text.empty() ? "" : separator) + item;
  return text;
}

std::string describe_value(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

void flatten(const YAML::Node& node, const std::string& prefix, const std::string& file,
             std::map<std::string, YAML::Node>* out) {
  for (const auto& item : node) {
    const std::string key = prefix + item.first.as<std::string>();
    const YAML::Node& value = item.second;
    if (value.IsMap()) {
      flatten(value, key + ".", file, out);
    } else if (value.IsNull()) {
      throw ParameterError(file + ": " + key + ": has no value");
    } else {
      (*out)[key] = value;
    }
  }
}

bool node_key_matches(const std::string& node_key, const std::string& node_name) {
  return node_key == "/**" || node_key == node_name || node_key == "/" + node_name;
}

}  // namespace

Params::Params(std::string node_name, std::map<std::string, GivenValue> given)
    : node_name_(std::move(node_name)), given_(std::move(given)) {}

const GivenValue* Params::find_given(const std::string& key) const {
  const auto it = given_.find(key);
  return it == given_.end() ? nullptr : &it->second;
}

void Params::record(ParamDescription description) const {
  const GivenValue* given = find_given(description.key);
  description.source = given ? given->source : "default";
  for (auto& existing : declarations_) {
    if (existing.key == description.key) {
      existing = std::move(description);
      return;
    }
  }
  declarations_.push_back(std::move(description));
}

void Params::fail(const std::string& key, const std::string& reason) const {
  const GivenValue* given = find_given(key);
  const std::string source = given ? given->source : "parameters of " + node_name_;
  throw ParameterError(source + ": " + key + ": " + reason);
}

bool Params::declare(const std::string& key, bool default_value,
                     const std::string& description) const {
  bool value = default_value;
  if (const GivenValue* given = find_given(key)) {
    const auto parsed = as_bool(given->value);
    if (!parsed) fail(key, "expected true or false, got '" + describe_value(given->value) + "'");
    value = *parsed;
  }
  record({key, "bool", default_value ? "true" : "false", value ? "true" : "false", description,
          "", ""});
  return value;
}

std::int64_t Params::declare(const std::string& key, std::int64_t default_value,
                             const std::string& description, const Range& range) const {
  std::int64_t value = default_value;
  if (const GivenValue* given = find_given(key)) {
    const auto parsed = as_integer(given->value);
    if (!parsed) fail(key, "expected an integer, got '" + describe_value(given->value) + "'");
    value = *parsed;
  }
  const std::string error = range_error(static_cast<double>(value), range);
  if (!error.empty()) fail(key, error);
  record({key, "integer", std::to_string(default_value), std::to_string(value), description,
          range_text(range), ""});
  return value;
}

int Params::declare(const std::string& key, int default_value, const std::string& description,
                    const Range& range) const {
  Range bounded = range;
  if (!bounded.min) bounded.min = static_cast<double>(std::numeric_limits<int>::min());
  if (!bounded.max) bounded.max = static_cast<double>(std::numeric_limits<int>::max());
  return static_cast<int>(declare(key, static_cast<std::int64_t>(default_value), description,
                                  bounded));
}

double Params::declare(const std::string& key, double default_value,
                       const std::string& description, const Range& range) const {
  double value = default_value;
  if (const GivenValue* given = find_given(key)) {
    // Integers are accepted for doubles (ROS is stricter): "rate_hz: 100" is what users write.
    const auto parsed = as_double(given->value);
    if (!parsed) fail(key, "expected a number, got '" + describe_value(given->value) + "'");
    value = *parsed;
  }
  const std::string error = range_error(value, range);
  if (!error.empty()) fail(key, error);
  record({key, "double", format_number(default_value), format_number(value), description,
          range_text(range), ""});
  return value;
}

std::string Params::declare(const std::string& key, const std::string& default_value,
                            const std::string& description,
                            const std::vector<std::string>& choices) const {
  std::string value = default_value;
  if (const GivenValue* given = find_given(key)) {
    if (!given->value.IsScalar()) {
      fail(key, "expected a string, got '" + describe_value(given->value) + "'");
    }
    value = given->value.Scalar();
  }
  if (!choices.empty() && std::find(choices.begin(), choices.end(), value) == choices.end()) {
    fail(key, "'" + value + "' is not one of: " + join(choices, ", "));
  }
  record({key, "string", default_value, value, description,
          choices.empty() ? "" : "one of: " + join(choices, ", "), ""});
  return value;
}

std::string Params::declare(const std::string& key, const char* default_value,
                            const std::string& description,
                            const std::vector<std::string>& choices) const {
  return declare(key, std::string(default_value), description, choices);
}

std::vector<double> Params::declare(const std::string& key,
                                    const std::vector<double>& default_value,
                                    const std::string& description, const Range& range) const {
  std::vector<double> value = default_value;
  if (const GivenValue* given = find_given(key)) {
    if (!given->value.IsSequence()) fail(key, "expected a list of numbers");
    value.clear();
    for (const auto& element : given->value) {
      const auto parsed = as_double(element);
      if (!parsed) fail(key, "expected a list of numbers, got '" + describe_value(element) + "'");
      value.push_back(*parsed);
    }
  }
  for (const double element : value) {
    const std::string error = range_error(element, range);
    if (!error.empty()) fail(key, error);
  }
  YAML::Node shown(value);
  YAML::Node shown_default(default_value);
  record({key, "double[]", describe_value(shown_default), describe_value(shown), description,
          range_text(range), ""});
  return value;
}

std::vector<std::string> Params::declare(const std::string& key,
                                         const std::vector<std::string>& default_value,
                                         const std::string& description) const {
  std::vector<std::string> value = default_value;
  if (const GivenValue* given = find_given(key)) {
    if (!given->value.IsSequence()) fail(key, "expected a list of strings");
    value.clear();
    for (const auto& element : given->value) {
      if (!element.IsScalar()) fail(key, "expected a list of strings");
      value.push_back(element.Scalar());
    }
  }
  record({key, "string[]", describe_value(YAML::Node(default_value)),
          describe_value(YAML::Node(value)), description, "", ""});
  return value;
}

void Params::set(const std::string& key, const std::string& yaml_value,
                 const std::string& source) {
  try {
    given_[key] = GivenValue{YAML::Load(yaml_value), source};
  } catch (const YAML::Exception& error) {
    throw ParameterError(source + ": " + key + ": not a YAML value: " + error.msg);
  }
}

void Params::check_all_declared() const {
  for (const auto& [key, given] : given_) {
    bool declared = false;
    for (const auto& description : declarations_) declared |= description.key == key;
    if (declared) continue;
    std::vector<std::string> known;
    for (const auto& description : declarations_) {
      if (description.key.rfind("qos_overrides.", 0) != 0) known.push_back(description.key);
    }
    throw ParameterError(given.source + ": " + key + ": unknown parameter of node '" +
                         node_name_ + "' (it has: " + join(known, ", ") + ")");
  }
}

ParameterFiles ParameterFiles::load(const std::vector<std::string>& paths) {
  ParameterFiles files;
  files.paths_ = paths;
  for (const auto& path : paths) {
    YAML::Node root;
    try {
      root = YAML::LoadFile(path);
    } catch (const YAML::BadFile&) {
      throw ParameterError(path + ": cannot read the file (check the path)");
    } catch (const YAML::Exception& error) {
      throw ParameterError(path + ":" + std::to_string(error.mark.line + 1) + ":" +
                           std::to_string(error.mark.column + 1) + ": malformed YAML: " +
                           error.msg);
    }
    if (!root.IsMap()) throw ParameterError(path + ": expected 'node_name: ros__parameters: ...'");
    for (const auto& node_entry : root) {
      const std::string node_key = node_entry.first.as<std::string>();
      // Check the section is a map before indexing it: yaml-cpp throws on a scalar.
      const YAML::Node params =
          node_entry.second.IsMap() ? node_entry.second[kRosParameters] : YAML::Node();
      if (!params || !params.IsMap()) {
        throw ParameterError(path + ": " + node_key + ": expected a 'ros__parameters' map");
      }
      Section section{node_key, path, {}};
      flatten(params, "", path, &section.values);
      files.sections_.push_back(std::move(section));
    }
  }
  return files;
}

Params ParameterFiles::for_node(const std::string& node_name) const {
  std::map<std::string, GivenValue> given;
  bool found = false;
  for (const auto& section : sections_) {
    if (!node_key_matches(section.node_key, node_name)) continue;
    found = true;
    for (const auto& [key, value] : section.values) given[key] = GivenValue{value, section.file};
  }
  if (!found && !paths_.empty()) {
    std::vector<std::string> keys;
    for (const auto& section : sections_) keys.push_back(section.node_key);
    throw ParameterError(join(paths_, ", ") + ": " + node_name + ": no section for node '" +
                         node_name + "' (the files have: " + join(keys, ", ") + ")");
  }
  return Params(node_name, std::move(given));
}

}  // namespace endoscan::core
