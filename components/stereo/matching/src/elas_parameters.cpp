#include "endoscan/stereo/elas_parameters.hpp"

#include <string>

namespace endoscan::stereo {
namespace {

core::Status out_of_range(const std::string& field, const std::string& rule) {
  return core::Status::error("ElasParameters." + field + " must be " + rule);
}

}  // namespace

ElasParameters ElasParameters::robotics() { return ElasParameters{}; }

ElasParameters ElasParameters::middlebury() {
  ElasParameters p;
  p.support_threshold = 0.95F;
  p.add_corners = true;
  p.gamma = 5.0F;
  p.sradius = 3.0F;
  p.match_texture = 0;
  p.ipol_gap_width = 5000;
  p.filter_median = true;
  p.filter_adaptive_mean = false;
  p.postprocess_only_left = false;
  return p;
}

core::Status ElasParameters::validate() const {
  if (disp_min < 0) return out_of_range("disp_min", ">= 0");
  if (disp_max < disp_min) return out_of_range("disp_max", ">= disp_min");
  if (disp_max > 32000) return out_of_range("disp_max", "<= 32000");
  if (!(support_threshold > 0.0F && support_threshold <= 1.0F)) {
    return out_of_range("support_threshold", "in (0, 1]");
  }
  if (support_texture < 0) return out_of_range("support_texture", ">= 0");
  if (candidate_stepsize < 1) return out_of_range("candidate_stepsize", ">= 1");
  if (incon_window_size < 0) return out_of_range("incon_window_size", ">= 0");
  if (incon_threshold < 0) return out_of_range("incon_threshold", ">= 0");
  if (incon_min_support < 0) return out_of_range("incon_min_support", ">= 0");
  if (grid_size < 1) return out_of_range("grid_size", ">= 1");
  if (!(beta > 0.0F)) return out_of_range("beta", "> 0");
  if (!(gamma > 0.0F)) return out_of_range("gamma", "> 0");
  if (!(sigma > 0.0F)) return out_of_range("sigma", "> 0");
  if (!(sradius >= 0.0F && sigma * sradius <= 64.0F)) {
    return out_of_range("sradius", ">= 0 with sigma * sradius <= 64");
  }
  if (match_texture < 0) return out_of_range("match_texture", ">= 0");
  if (lr_threshold < 0) return out_of_range("lr_threshold", ">= 0");
  if (!(speckle_sim_threshold >= 0.0F)) return out_of_range("speckle_sim_threshold", ">= 0");
  if (speckle_size < 0) return out_of_range("speckle_size", ">= 0");
  if (ipol_gap_width < 0) return out_of_range("ipol_gap_width", ">= 0");
  return core::Status::ok();
}

}  // namespace endoscan::stereo
