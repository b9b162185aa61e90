#include "endoscan/scan/waypoint.hpp"

namespace endoscan::scan {

const char* to_string(Pattern pattern) {
  switch (pattern) {
    case Pattern::kTransfer:
      return "transfer";
    case Pattern::kApproach:
      return "approach";
    case Pattern::kSpiral:
      return "spiral";
    case Pattern::kRaster:
      return "raster";
  }
  return "unknown";
}

std::optional<Pattern> parse_scan_pattern(const std::string& name) {
  if (name == "spiral") return Pattern::kSpiral;
  if (name == "raster") return Pattern::kRaster;
  return std::nullopt;
}

std::vector<Eigen::Vector2d> plane_positions(const std::vector<Waypoint>& waypoints) {
  std::vector<Eigen::Vector2d> positions;
  positions.reserve(waypoints.size());
  for (const Waypoint& w : waypoints) positions.push_back(w.plane_xy_m);
  return positions;
}

}  // namespace endoscan::scan
