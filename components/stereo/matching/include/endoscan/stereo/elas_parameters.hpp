#pragma once
/// @file elas_parameters.hpp
/// The parameters of ELAS (Geiger, Roser, Urtasun, "Efficient Large-Scale Stereo Matching",
/// ACCV 2010) and the paper's two parameter sets.

#include "endoscan/core/status.hpp"

namespace endoscan::stereo {

/// Every knob of ELAS. The defaults are the "robotics" set; middlebury() is the set tuned for
/// the Middlebury benchmark (denser: image corners added, all gaps interpolated, median filter).
struct ElasParameters {
  int disp_min = 0;    ///< smallest disparity, px
  int disp_max = 255;  ///< largest disparity, px
  /// A support point's best cost must be below this fraction of its second-best local minimum.
  float support_threshold = 0.85F;
  int support_texture = 10;     ///< minimum descriptor texture of a support point candidate
  int candidate_stepsize = 5;   ///< support point candidate grid spacing, px
  int incon_window_size = 5;    ///< neighbourhood radius for the consistency filter, grid cells
  int incon_threshold = 5;      ///< a neighbour agrees if its disparity is within this, px
  int incon_min_support = 5;    ///< agreeing neighbours a support point needs to survive
  bool add_corners = false;     ///< add the image corners with the nearest point's disparity
  int grid_size = 20;           ///< disparity candidate grid cell size, px
  float beta = 0.02F;           ///< image likelihood scale (1/beta weighs the plane prior)
  float gamma = 3.0F;           ///< prior's uniform component (larger: weaker plane bonus)
  float sigma = 1.0F;           ///< prior's standard deviation around the plane, px
  float sradius = 2.0F;         ///< plane search radius in sigmas (at least 2 px)
  int match_texture = 1;        ///< pixels with less descriptor texture stay invalid
  int lr_threshold = 2;         ///< left-right consistency tolerance, px
  /// Neighbours within this belong to one segment, px (disparities are integers at this stage,
  /// so it acts as floor(speckle_sim_threshold)).
  float speckle_sim_threshold = 1.0F;
  int speckle_size = 200;       ///< segments smaller than this are removed, px
  int ipol_gap_width = 3;       ///< gaps up to this wide are interpolated, px
  bool filter_median = false;   ///< 3x3 median over valid pixels after interpolation
  bool filter_adaptive_mean = true;  ///< edge-preserving mean (weights max(0, 4 - |dd|))
  bool postprocess_only_left = true;  ///< the right map is only LR-checked

  static ElasParameters robotics();
  static ElasParameters middlebury();

  /// Ranges and consistency of every field; the message names the field.
  core::Status validate() const;
};

}  // namespace endoscan::stereo
