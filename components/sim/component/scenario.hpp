#pragma once
/// @file scenario.hpp
/// Scenario files (config/sim/*.yaml): the simulator's parameters, declared and checked.

#include "endoscan/core/params.hpp"
#include "endoscan/sim/world.hpp"

namespace endoscan::sim {

/// How often each simulated device produces output, and how fast simulated time runs.
struct SimRates {
  double camera_hz = 25.0;
  double pcle_hz = 80.0;
  double psm_hz = 100.0;
  double tf_hz = 50.0;
  double clock_hz = 200.0;
  double real_time_factor = 1.0;  ///< simulated seconds per wall second
  int pcle_port = 7100;           ///< the endomicroscope frame server's TCP port on 127.0.0.1
};

/// Declares every scenario parameter (description, default, range) on `params` and returns
/// the world they describe; unknown keys and bad values are ParameterErrors naming the file
/// and key. The same function serves the running simulator and `endoscan sim snapshot`.
WorldConfig declare_scenario(const core::Params& params, SimRates* rates);

/// The probe tip placed on the surface point under tissue (x, y), looking along the inward
/// normal, `standoff_m` above it (negative = pressed in), rolled so the marker faces the camera.
Pose probe_on_surface(const Surface& surface, double x_m, double y_m, double standoff_m);

}  // namespace endoscan::sim
