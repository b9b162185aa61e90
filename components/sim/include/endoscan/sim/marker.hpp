#pragma once
/// @file marker.hpp
/// The simulator's name for the shared dot-marker model (components/marker/model): the
/// renderer draws exactly the geometry the tracker detects.

#include "endoscan/marker/marker.hpp"

namespace endoscan::sim {

using marker::kMaxMarkerDots;
using marker::kMinMarkerDots;
using marker::Marker;
using marker::MarkerConfig;
using marker::MarkerDot;
using marker::validate_marker_config;

}  // namespace endoscan::sim
