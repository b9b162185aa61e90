#pragma once
/// @file divot_constraint.hpp
/// The probe's tip resting in a divot while a person turns the tool about it (the dVRK's
/// hand-guided pivot calibration), for the simulated PSM.

#include "endoscan/sim/geometry.hpp"

namespace endoscan::sim {

/// A divot holding the TRUE tip at the point where it was seated. A person pivoting a tool in a
/// divot moves the arm so that the real tip stays put, whatever the arm's kinematics believes;
/// the simulated arm does the same by choosing its nominal goals: `nominal_goal(R)` is the
/// nominal end-effector pose with rotation R whose nominal tip sits at the divot plus a
/// correction, and `push` integrates the true tip's displacement from the divot into that
/// correction (an integral controller at `gain_per_s`), so the true tip converges on the divot
/// through every error of the true arm (calibration, deflection, backlash) without knowing them.
class DivotConstraint {
 public:
  /// Seats the tip where it is: `T_base_ee_true` the true end effector, `T_base_ee_nominal` the
  /// nominal setpoint pose now (so the first goal equals it: no jump), `tip_in_ee_m` the tip in E.
  DivotConstraint(const Pose& T_base_ee_true, const Pose& T_base_ee_nominal, const Vec3& tip_in_ee_m,
                  double gain_per_s);

  /// The nominal end-effector goal with rotation `R_base_ee` that keeps the tip in the divot.
  Pose nominal_goal(const Eigen::Matrix3d& R_base_ee) const;
  /// One step of `dt_s`: the tip pushed back toward the divot.
  void push(const Pose& T_base_ee_true, double dt_s);
  /// How far the true tip is from the divot (m).
  double tip_error_m(const Pose& T_base_ee_true) const;

  const Vec3& point_base_m() const { return point_base_m_; }
  const Vec3& tip_in_ee_m() const { return tip_in_ee_m_; }

 private:
  Vec3 tip_base_m(const Pose& T_base_ee) const { return T_base_ee * tip_in_ee_m_; }

  Vec3 point_base_m_;  ///< the divot (the true tip when seated), base frame
  Vec3 tip_in_ee_m_;
  Vec3 correction_m_;  ///< nominal minus true tip position, as learnt so far
  double gain_per_s_;
};

}  // namespace endoscan::sim
