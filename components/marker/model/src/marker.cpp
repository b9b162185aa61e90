#include "endoscan/marker/marker.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace endoscan::marker {
namespace {
constexpr double kMmPerM = 1000.0;
constexpr double kMinDotDiameter_m = 2e-4;
constexpr double kMinDotGap_m = 3e-4;
constexpr double kMinPlateSide_m = 1e-3;
constexpr double kMaxPlateSide_m = 0.1;

std::string mm(double metres) {
  std::ostringstream out;
  out << metres * kMmPerM;
  return out.str();
}

std::string dot_key(std::size_t index, const std::string& field) {
  return "dots[" + std::to_string(index) + "]." + field;
}

std::string validate_plate(const MarkerConfig& c) {
  if (c.name.empty()) return "name: must not be empty";
  for (const auto& [side, key] : {std::pair{c.plate_width_m, std::string("plate_width_mm")},
                                  std::pair{c.plate_height_m, std::string("plate_height_mm")}}) {
    if (!std::isfinite(side) || side < kMinPlateSide_m || side > kMaxPlateSide_m) {
      return key + ": must be in [1, 100] mm, got " + mm(side);
    }
  }
  const int count = static_cast<int>(c.dots.size());
  if (count < kMinMarkerDots || count > kMaxMarkerDots) {
    return "dots: need " + std::to_string(kMinMarkerDots) + " to " +
           std::to_string(kMaxMarkerDots) + " dots, got " + std::to_string(count);
  }
  return {};
}

std::string validate_dot(const MarkerConfig& c, std::size_t i) {
  const MarkerDot& dot = c.dots[i];
  if (!std::isfinite(dot.x_m)) return dot_key(i, "x_mm") + ": must be finite";
  if (!std::isfinite(dot.y_m)) return dot_key(i, "y_mm") + ": must be finite";
  const double max_diameter = 0.5 * std::min(c.plate_width_m, c.plate_height_m);
  if (!std::isfinite(dot.diameter_m) || dot.diameter_m < kMinDotDiameter_m ||
      dot.diameter_m > max_diameter) {
    return dot_key(i, "diameter_mm") + ": must be in [" + mm(kMinDotDiameter_m) + ", " +
           mm(max_diameter) + "] mm, got " + mm(dot.diameter_m);
  }
  const double r = 0.5 * dot.diameter_m;
  if (std::abs(dot.x_m) + r > 0.5 * c.plate_width_m) {
    return dot_key(i, "x_mm") + ": dot runs off the plate (|x| + d/2 > plate_width_mm/2)";
  }
  if (std::abs(dot.y_m) + r > 0.5 * c.plate_height_m) {
    return dot_key(i, "y_mm") + ": dot runs off the plate (|y| + d/2 > plate_height_mm/2)";
  }
  return {};
}

std::string validate_spacing(const MarkerConfig& c, std::size_t i) {
  for (std::size_t j = 0; j < i; ++j) {
    const MarkerDot& a = c.dots[i];
    const MarkerDot& b = c.dots[j];
    const double gap = std::hypot(a.x_m - b.x_m, a.y_m - b.y_m) -
                       0.5 * (a.diameter_m + b.diameter_m);
    if (gap < kMinDotGap_m) {
      return "dots[" + std::to_string(i) + "]: closer than 0.3 mm (edge to edge) to dots[" +
             std::to_string(j) + "]";
    }
  }
  return {};
}
}  // namespace

std::string validate_marker_config(const MarkerConfig& config) {
  if (std::string error = validate_plate(config); !error.empty()) return error;
  for (std::size_t i = 0; i < config.dots.size(); ++i) {
    if (std::string error = validate_dot(config, i); !error.empty()) return error;
    if (std::string error = validate_spacing(config, i); !error.empty()) return error;
  }
  return {};
}

Marker::Marker(MarkerConfig config) : config_(std::move(config)) {
  if (const std::string error = validate_marker_config(config_); !error.empty()) {
    throw std::invalid_argument("marker: " + error);
  }
}

namespace {
/// Errors while reading a node carry the key path; parse() prefixes the source name.
struct KeyError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void reject_unknown_keys(const YAML::Node& map, const std::set<std::string>& known,
                         const std::string& prefix) {
  for (const auto& item : map) {
    const std::string key = item.first.as<std::string>();
    if (known.count(key) == 0) throw KeyError(prefix + key + ": unknown key");
  }
}

double number_mm(const YAML::Node& map, const std::string& key, const std::string& path) {
  const YAML::Node node = map[key];
  if (!node) throw KeyError(path + ": missing");
  if (!node.IsScalar()) throw KeyError(path + ": expected a number in mm");
  try {
    return node.as<double>() / kMmPerM;
  } catch (const YAML::BadConversion&) {
    throw KeyError(path + ": expected a number in mm, got '" + node.Scalar() + "'");
  }
}

MarkerDot read_dot(const YAML::Node& node, std::size_t index) {
  const std::string prefix = "dots[" + std::to_string(index) + "]";
  if (!node.IsMap()) throw KeyError(prefix + ": expected a map {x_mm, y_mm, diameter_mm}");
  reject_unknown_keys(node, {"x_mm", "y_mm", "diameter_mm"}, prefix + ".");
  return {number_mm(node, "x_mm", prefix + ".x_mm"), number_mm(node, "y_mm", prefix + ".y_mm"),
          number_mm(node, "diameter_mm", prefix + ".diameter_mm")};
}

MarkerConfig read_config(const YAML::Node& root) {
  if (!root.IsMap()) throw KeyError("(root): expected a map");
  reject_unknown_keys(root, {"name", "plate_width_mm", "plate_height_mm", "dots"}, "");
  MarkerConfig config;
  if (!root["name"] || !root["name"].IsScalar()) throw KeyError("name: missing");
  config.name = root["name"].Scalar();
  config.plate_width_m = number_mm(root, "plate_width_mm", "plate_width_mm");
  config.plate_height_m = number_mm(root, "plate_height_mm", "plate_height_mm");
  const YAML::Node dots = root["dots"];
  if (!dots) throw KeyError("dots: missing");
  if (!dots.IsSequence()) throw KeyError("dots: expected a list of dots");
  for (std::size_t i = 0; i < dots.size(); ++i) config.dots.push_back(read_dot(dots[i], i));
  return config;
}
}  // namespace

Marker Marker::parse(const std::string& yaml_text, const std::string& source_name) {
  MarkerConfig config;
  try {
    config = read_config(YAML::Load(yaml_text));
  } catch (const YAML::Exception& e) {
    const std::string where = e.mark.is_null() ? std::string()
                                               : "line " + std::to_string(e.mark.line + 1) +
                                                     ", column " +
                                                     std::to_string(e.mark.column + 1) + ": ";
    throw std::invalid_argument(source_name + ": " + where + e.msg);
  } catch (const KeyError& e) {
    throw std::invalid_argument(source_name + ": " + e.what());
  }
  if (const std::string error = validate_marker_config(config); !error.empty()) {
    throw std::invalid_argument(source_name + ": " + error);
  }
  return Marker(std::move(config));
}

Marker Marker::load(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw std::invalid_argument(path + ": cannot open the marker file");
  std::ostringstream text;
  text << file.rdbuf();
  return parse(text.str(), path);
}

std::vector<Eigen::Vector3d> Marker::dot_centres() const {
  std::vector<Eigen::Vector3d> centres;
  centres.reserve(config_.dots.size());
  for (const MarkerDot& dot : config_.dots) centres.emplace_back(dot.x_m, dot.y_m, 0.0);
  return centres;
}

double Marker::ink(double x_m, double y_m, double footprint_m) const {
  const double footprint = std::max(footprint_m, 1e-7);
  double coverage = 0.0;
  for (const MarkerDot& dot : config_.dots) {
    const double dx = x_m - dot.x_m;
    const double dy = y_m - dot.y_m;
    const double reach = 0.5 * (dot.diameter_m + footprint);  // beyond it: no ink
    if (dx * dx + dy * dy >= reach * reach) continue;
    // Signed distance to the dot's rim over the footprint: a linear ramp across one pixel.
    const double outside = std::sqrt(dx * dx + dy * dy) - 0.5 * dot.diameter_m;
    coverage = std::max(coverage, std::clamp(0.5 - outside / footprint, 0.0, 1.0));
  }
  return coverage;
}

}  // namespace endoscan::marker
