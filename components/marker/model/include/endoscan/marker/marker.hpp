#pragma once
/// @file marker.hpp
/// The asymmetric dot marker (KeyDot-like) printed on the probe adapter, frame M: the one
/// definition the simulator renders and the marker tracker detects.
///
/// Frame M: origin at the centre of the printed plate, x_M and y_M in its plane (the drawing's
/// right and up), +z_M out of the printed face toward the viewer; dots lie at z_M = 0.
/// The geometry lives in a YAML file shared with the marker tracker (config/marker/keydot.yaml):
///
///     name: keydot_probe_adapter
///     plate_width_mm: 10.0        # along x_M
///     plate_height_mm: 8.0        # along y_M
///     dots:
///       - {x_mm: -3.6, y_mm: 2.6, diameter_mm: 1.6}
///       ...

#include <Eigen/Core>

#include <string>
#include <vector>

namespace endoscan::marker {

struct MarkerDot {
  double x_m = 0.0;  ///< centre in the marker plane
  double y_m = 0.0;
  double diameter_m = 0.0;
};

/// The marker's geometry in metres (the file is in millimetres). Defaults: a 10 x 8 mm plate
/// and no dots; a marker without its dots is invalid, load the YAML.
struct MarkerConfig {
  std::string name = "keydot";
  double plate_width_m = 0.010;
  double plate_height_m = 0.008;
  std::vector<MarkerDot> dots;
};

/// Limits a valid marker meets (all checked by validate_marker_config): at least
/// kMinMarkerDots dots (any 6 identify the pattern, and EPnP needs 4 even when some are
/// hidden), dot diameters in [0.2 mm, half the shorter plate side], every dot entirely on the
/// plate, and at least 0.3 mm of white between neighbouring dots so blobs stay separate.
constexpr int kMinMarkerDots = 6;
constexpr int kMaxMarkerDots = 64;

/// Empty if the configuration is valid, otherwise "key: reason" with the key as the YAML
/// spells it (for example "dots[3].diameter_mm: must be in [0.2, 4] mm, got -1").
std::string validate_marker_config(const MarkerConfig& config);

/// A validated dot marker: dot centres and diameters in M, and the printed pattern itself
/// (ink()) for the renderer. load() and parse() read the shared YAML and reject, with the file
/// and the key named, a syntax error, a missing or unknown key, a value of the wrong type or
/// out of range; the constructor throws std::invalid_argument on an invalid config.
class Marker {
 public:
  explicit Marker(MarkerConfig config);
  static Marker load(const std::string& path);
  /// `source_name` (usually the path) prefixes every error message.
  static Marker parse(const std::string& yaml_text, const std::string& source_name);

  const std::string& name() const { return config_.name; }
  const std::vector<MarkerDot>& dots() const { return config_.dots; }
  /// Dot centres in frame M (z = 0), in the file's order.
  std::vector<Eigen::Vector3d> dot_centres() const;
  double plate_width_m() const { return config_.plate_width_m; }
  double plate_height_m() const { return config_.plate_height_m; }
  /// Ink coverage in [0, 1] (1 = inside a dot) at (x, y) in the marker plane, box-filtered
  /// over a pixel footprint of `footprint_m` so that rendered dot edges are anti-aliased
  /// and their centroids unbiased.
  double ink(double x_m, double y_m, double footprint_m) const;
  const MarkerConfig& config() const { return config_; }

 private:
  MarkerConfig config_;
};

}  // namespace endoscan::marker
