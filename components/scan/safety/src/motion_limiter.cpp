#include "endoscan/scan/motion_limiter.hpp"

#include "safety_checks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace endoscan::scan {

using core::Status;
using safety_detail::fixed;
using safety_detail::kDegToRad;
using safety_detail::kMmToM;

/// The straight line p(s) = p_ref + s (p_goal - p_ref), s in [lo, hi], and what bounds hi.
struct MotionLimiter::Segment {
  enum class Bound { kNone, kStep, kBox, kDepth };
  double lo = 0.0;
  double hi = 1.0;
  Bound bound = Bound::kNone;

  /// Keeps the s with c0 + s c1 <= slack.
  void restrict(double c0, double c1, Bound which) {
    // Rounding allowance beyond a limit, m: a reference exactly on a wall must not be refused.
    constexpr double kSlackM = 1e-12;
    if (std::abs(c1) < 1e-15) {
      if (c0 > kSlackM) lo = std::numeric_limits<double>::infinity();
      return;
    }
    const double s = (kSlackM - c0) / c1;
    if (c1 < 0.0) {
      lo = std::max(lo, s);
    } else if (s < hi) {
      hi = s;
      bound = which;
    }
  }
};

namespace {

constexpr double kSlackM = 1e-12;

void append(std::string* detail, const std::string& what) {
  if (!detail->empty()) *detail += "; ";
  *detail += what;
}

Eigen::Vector3d clamp_box(const Eigen::Vector3d& q, const Eigen::Vector3d& half) {
  return q.cwiseMax(-half).cwiseMin(half);
}

/// The relative rotation cut to max_rad about its own axis.
Eigen::Matrix3d limit_rotation(const Eigen::Matrix3d& R_ref, const Eigen::Matrix3d& R_target,
                               double max_rad, LimitedMotion* out) {
  const Eigen::AngleAxisd relative(R_ref.transpose() * R_target);
  if (relative.angle() <= max_rad) return R_target;
  out->step_rotation = true;
  append(&out->detail, "rotation step " + fixed(relative.angle() / kDegToRad, 3) +
                           " deg cut to " + fixed(max_rad / kDegToRad, 3) + " deg");
  return R_ref * Eigen::AngleAxisd(max_rad, relative.axis()).toRotationMatrix();
}

}  // namespace

Status MotionLimiter::configure(const SafetyOptions& options) {
  if (Status s = validate(options); !s) return s;
  std::optional<BoxRegion> region;
  if (region_) {
    // Re-derive the depth bound b from the stored region under the new limit.
    BoxRegion r = *region_;
    r.b += (options.max_penetration_mm - options_.max_penetration_mm) * kMmToM;
    if (-r.a.cwiseAbs().dot(r.half_m) > r.b) {
      return Status::error("safety: max_penetration_mm = " + fixed(options.max_penetration_mm) +
                           " puts the whole box of region '" + r.id + "' below the limit");
    }
    region = r;
  }
  options_ = options;
  region_ = region;
  return Status::ok();
}

Status MotionLimiter::make_region(const SafetyRegion& region, double max_penetration_m,
                                  BoxRegion* out) {
  if (Status s = validate(region); !s) return s;
  const Eigen::Vector3d n = region.inward_normal.normalized();
  BoxRegion r;
  r.T_box_base = region.T_base_box.inverse(Eigen::Isometry);
  r.half_m = region.half_extents_mm * kMmToM;
  r.a = region.T_base_box.linear().transpose() * n;
  r.b = max_penetration_m + n.dot(region.surface_point_m - region.T_base_box.translation());
  r.id = region.id;
  // The smallest depth anywhere in the box must be allowed, or nothing would be.
  if (-r.a.cwiseAbs().dot(r.half_m) > r.b) {
    return Status::error("safety: region '" + region.id +
                         "': the whole box lies deeper than max_penetration_mm below the surface");
  }
  *out = r;
  return Status::ok();
}

Status MotionLimiter::set_region(const SafetyRegion& region) {
  BoxRegion r;
  if (Status s = make_region(region, options_.max_penetration_mm * kMmToM, &r); !s) return s;
  region_ = r;
  return Status::ok();
}

Eigen::Vector3d MotionLimiter::tip_of(const Eigen::Isometry3d& T_base_ee) const {
  return T_base_ee * options_.T_ee_tip.translation();
}

Eigen::Vector3d MotionLimiter::project_tip(const Eigen::Vector3d& q, LimitedMotion* out) const {
  const BoxRegion& r = *region_;
  const double outside_m = (q.cwiseAbs() - r.half_m).maxCoeff();
  const double too_deep_m = r.a.dot(q) - r.b;
  if (outside_m > kSlackM) {
    out->workspace = true;
    append(&out->detail, "tip " + fixed(outside_m / kMmToM, 3) + " mm outside the box of '" +
                             r.id + "'");
  }
  if (too_deep_m > kSlackM) {
    out->penetration = true;
    append(&out->detail, "tip " + fixed(too_deep_m / kMmToM, 3) +
                             " mm deeper than max_penetration_mm");
  }
  // The projection onto box and half-space is clamp(q - lambda a) for the least lambda >= 0
  // that satisfies the depth limit (KKT; a.clamp(q - lambda a) falls with lambda): bisect.
  if (r.a.dot(clamp_box(q, r.half_m)) <= r.b) return clamp_box(q, r.half_m);
  double lo = 0.0;
  double hi = 0.0;
  for (int i = 0; i < 3; ++i) {
    // Beyond this lambda every coordinate sits on the box's shallowest corner, allowed.
    if (std::abs(r.a[i]) > 1e-12) {
      hi = std::max(hi, (std::abs(q[i]) + r.half_m[i]) / std::abs(r.a[i]));
    }
  }
  for (int iteration = 0; iteration < 200 && hi - lo > 1e-15 * std::max(1.0, hi); ++iteration) {
    const double mid = 0.5 * (lo + hi);
    if (r.a.dot(clamp_box(q - mid * r.a, r.half_m)) <= r.b) {
      hi = mid;  // hi always satisfies the limit, so it is the one returned
    } else {
      lo = mid;
    }
  }
  return clamp_box(q - hi * r.a, r.half_m);
}

bool MotionLimiter::clip(const Eigen::Vector3d& p_ref, const Eigen::Vector3d& p_goal,
                         const Eigen::Matrix3d& rotation, Eigen::Vector3d* p_out,
                         LimitedMotion* out) const {
  const Eigen::Vector3d d = p_goal - p_ref;
  const double max_step_m = options_.max_step_mm * kMmToM;
  Segment seg;
  if (d.norm() > max_step_m) {
    seg.hi = max_step_m / d.norm();
    seg.bound = Segment::Bound::kStep;
  }
  if (region_) {
    const BoxRegion& r = *region_;
    const Eigen::Vector3d q0 = r.T_box_base * (p_ref + rotation * options_.T_ee_tip.translation());
    const Eigen::Vector3d dq = r.T_box_base.linear() * d;
    for (int i = 0; i < 3; ++i) {
      seg.restrict(q0[i] - r.half_m[i], dq[i], Segment::Bound::kBox);
      seg.restrict(-q0[i] - r.half_m[i], -dq[i], Segment::Bound::kBox);
    }
    seg.restrict(r.a.dot(q0) - r.b, r.a.dot(dq), Segment::Bound::kDepth);
  }
  if (seg.lo > seg.hi) return false;
  *p_out = seg.hi >= 1.0 ? p_goal : Eigen::Vector3d(p_ref + seg.hi * d);
  if (seg.bound == Segment::Bound::kStep) {
    out->step_translation = true;
    append(&out->detail, "translation step " + fixed(d.norm() / kMmToM, 3) + " mm cut to " +
                             fixed(options_.max_step_mm, 3) + " mm");
  } else if (seg.bound == Segment::Bound::kBox) {
    out->workspace = true;
    append(&out->detail, "stopped at the box wall on the way from the reference");
  } else if (seg.bound == Segment::Bound::kDepth) {
    out->penetration = true;
    append(&out->detail, "stopped at the depth limit on the way from the reference");
  }
  return true;
}

bool MotionLimiter::translate(const Eigen::Isometry3d& reference, const Eigen::Vector3d& p_target,
                              const Eigen::Matrix3d& rotation, LimitedMotion* out) const {
  Eigen::Vector3d p_goal = p_target;
  if (region_) {
    const Eigen::Vector3d offset = rotation * options_.T_ee_tip.translation();
    const Eigen::Vector3d q = region_->T_box_base * (p_goal + offset);
    const Eigen::Vector3d q_allowed = project_tip(q, out);
    if (out->workspace && options_.outside_box == BoxPolicy::kHold) {
      append(&out->detail, "held (outside_box = hold)");
      return false;
    }
    // Only a moved tip replaces the goal: a passing command must go out bit for bit.
    if (out->workspace || out->penetration) {
      p_goal = region_->T_box_base.inverse(Eigen::Isometry) * q_allowed - offset;
    }
  }
  Eigen::Vector3d p;
  if (!clip(reference.translation(), p_goal, rotation, &p, out)) return false;
  out->feasible = true;
  out->pose.linear() = rotation;
  out->pose.translation() = p;
  return true;
}

LimitedMotion MotionLimiter::limit(const Eigen::Isometry3d& reference,
                                   const Eigen::Isometry3d& target) const {
  LimitedMotion out;
  const Eigen::Matrix3d R = limit_rotation(reference.linear(), target.linear(),
                                           options_.max_step_deg * kDegToRad, &out);
  if (translate(reference, target.translation(), R, &out)) return out;
  const Eigen::AngleAxisd relative(reference.linear().transpose() * R);
  if (out.workspace && options_.outside_box == BoxPolicy::kHold) return out;
  if (std::optional<LimitedMotion> cut = cut_turn(reference, target.translation(), relative)) {
    return *cut;
  }
  append(&out.detail, "no pose on the line from the reference lies within the box and depth");
  return out;
}

std::optional<LimitedMotion> MotionLimiter::cut_turn(const Eigen::Isometry3d& reference,
                                                     const Eigen::Vector3d& p_target,
                                                     const Eigen::AngleAxisd& turn) const {
  // Turning swings the tip; near a wall or the depth limit even a bounded turn can leave no
  // allowed step. Turn less (the largest fraction, by bisection, that leaves one; none always
  // does when the reference is allowed) rather than stall the scan.
  std::optional<LimitedMotion> best;
  double lo = 0.0;
  double hi = 1.0;
  for (int iteration = 0; iteration < 30; ++iteration) {
    const double f = iteration == 0 ? 0.0 : 0.5 * (lo + hi);
    const Eigen::Matrix3d R = reference.linear() * Eigen::AngleAxisd(f * turn.angle(), turn.axis())
                                                       .toRotationMatrix();
    LimitedMotion trial;
    if (translate(reference, p_target, R, &trial)) {
      best = trial;
      lo = f;
    } else if (iteration == 0) {
      return std::nullopt;  // not even without turning: the reference is out of reach
    } else {
      hi = f;
    }
  }
  best->step_rotation = true;
  append(&best->detail, "rotation cut to " + fixed(lo * turn.angle() / kDegToRad, 3) +
                            " deg to keep the tip within the box and depth");
  return best;
}

}  // namespace endoscan::scan
