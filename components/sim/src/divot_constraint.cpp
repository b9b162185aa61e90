#include "endoscan/sim/divot_constraint.hpp"

namespace endoscan::sim {

DivotConstraint::DivotConstraint(const Pose& T_base_ee_true, const Pose& T_base_ee_nominal,
                                 const Vec3& tip_in_ee_m, double gain_per_s)
    : point_base_m_(T_base_ee_true * tip_in_ee_m),
      tip_in_ee_m_(tip_in_ee_m),
      correction_m_(T_base_ee_nominal * tip_in_ee_m - point_base_m_),
      gain_per_s_(gain_per_s) {}

Pose DivotConstraint::nominal_goal(const Eigen::Matrix3d& R_base_ee) const {
  Pose goal = Pose::Identity();
  goal.linear() = R_base_ee;
  goal.translation() = point_base_m_ + correction_m_ - R_base_ee * tip_in_ee_m_;
  return goal;
}

void DivotConstraint::push(const Pose& T_base_ee_true, double dt_s) {
  // Where the true tip strays, the nominal goal moves the other way until it is back.
  correction_m_ += gain_per_s_ * dt_s * (point_base_m_ - tip_base_m(T_base_ee_true));
}

double DivotConstraint::tip_error_m(const Pose& T_base_ee_true) const {
  return (tip_base_m(T_base_ee_true) - point_base_m_).norm();
}

}  // namespace endoscan::sim
