#include "servo_checks.hpp"

namespace endoscan::scan::servo_detail {

core::Status check_rigid(const char* owner, const char* name, const Eigen::Isometry3d& pose) {
  const std::string problem = detail::rigid_pose_problem(pose);
  if (problem.empty()) return core::Status::ok();
  return core::Status::error(std::string(owner) + ": " + name + " " + problem);
}

}  // namespace endoscan::scan::servo_detail
