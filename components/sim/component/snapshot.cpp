#include "snapshot.hpp"

#include "scenario.hpp"
#include "sim_calibration.hpp"

#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>

namespace endoscan::sim {
namespace {

constexpr double kStepS = 0.01;
constexpr int kMaxSteps = 2000;   // 20 s of simulated time for homing and the move
constexpr int kSettleSteps = 50;  // 0.5 s: servo lag settles
constexpr int kCorrections = 8;
constexpr double kToleranceM = 5e-6;
constexpr double kMeshSpacingM = 2.5e-4;

bool run_until(World& world, const std::function<bool()>& done, int max_steps = kMaxSteps) {
  for (int i = 0; i < max_steps; ++i) {
    world.step(kStepS);
    if (done()) return true;
  }
  return false;
}

// The surface as a triangle mesh in the camera frame (metres), for MeshLab or CloudCompare.
void write_surface_ply(const Surface& surface, const std::string& path) {
  const Surface::Mesh mesh = surface.mesh(kMeshSpacingM);
  const int faces = 2 * (mesh.nx - 1) * (mesh.ny - 1);
  std::ofstream out(path);
  out << "ply\nformat ascii 1.0\ncomment endoscan simulated tissue, camera frame, metres\n"
      << "element vertex " << mesh.vertices_camera.size() << "\nproperty float x\n"
      << "property float y\nproperty float z\nelement face " << faces
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Vec3& v : mesh.vertices_camera) out << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (int j = 0; j + 1 < mesh.ny; ++j) {
    for (int i = 0; i + 1 < mesh.nx; ++i) {
      const int a = j * mesh.nx + i;
      out << "3 " << a << " " << a + 1 << " " << a + mesh.nx << "\n";
      out << "3 " << a + 1 << " " << a + mesh.nx + 1 << " " << a + mesh.nx << "\n";
    }
  }
}

void write_pose(std::ofstream& out, const char* name, const Pose& pose) {
  const Eigen::Quaterniond q(pose.linear());
  const Vec3 t = pose.translation();
  out << name << ": {position_m: [" << t.x() << ", " << t.y() << ", " << t.z()
      << "], quaternion_xyzw: [" << q.x() << ", " << q.y() << ", " << q.z() << ", " << q.w()
      << "]}\n";
}

}  // namespace

core::Status move_tip_to(World& world, const Pose& T_camera_tip) {
  PsmSim& psm = world.psm();
  psm.state_command("enable");
  psm.state_command("home");
  if (!run_until(world, [&] { return psm.is_homed() && !psm.is_busy(); })) {
    return core::Status::error("the simulated arm did not home");
  }
  const Pose T_base_camera = world.config().T_camera_base.inverse();
  Pose goal = T_base_camera * T_camera_tip * world.T_ee_tip().inverse();
  // The arm errs by ~0.6 mm on kinematics alone: correct the command with the true pose, as
  // a perfect visual servo would, until the tip is where it was asked to be.
  for (int attempt = 0; attempt < kCorrections; ++attempt) {
    const PsmCommandResult result = psm.move_cp(goal);
    if (!result.applied()) return core::Status::error("move_cp refused: " + result.reason);
    if (!run_until(world, [&] { return !psm.is_busy(); })) {
      return core::Status::error("the simulated arm did not finish its move");
    }
    run_until(world, [] { return false; }, kSettleSteps);
    const Pose error = world.T_camera_tip().inverse() * T_camera_tip;
    if (error.translation().norm() < kToleranceM) return core::Status::ok();
    goal = goal * world.T_ee_tip() * error * world.T_ee_tip().inverse();
  }
  return core::Status::error("could not place the tip within 5 um of the requested pose");
}

core::Status write_snapshot(const SnapshotOptions& options) {
  core::Params params;
  try {
    params = core::ParameterFiles::load({options.scenario_file}).for_node("sim");
  } catch (const core::ParameterError& error) {
    return core::Status::error(error.what());
  }
  SimRates rates;
  const WorldConfig config = declare_scenario(params, &rates);
  params.check_all_declared();
  World world(config);
  const Pose target = probe_on_surface(world.surface(), options.tip_x_mm * 1e-3,
                                       options.tip_y_mm * 1e-3, options.standoff_um * 1e-6);
  if (core::Status moved = move_tip_to(world, target); !moved) return moved;
  std::filesystem::create_directories(options.out_dir);
  const StereoFrame stereo = world.render_stereo(world.T_camera_tip());
  const std::string dir = options.out_dir + "/";
  cv::imwrite(dir + "left.png", stereo.left_bgr);
  cv::imwrite(dir + "right.png", stereo.right_bgr);
  cv::imwrite(dir + "depth.tiff", world.render_tissue_depth());
  cv::imwrite(dir + "pcle.png", world.render_pcle(Vec3::Zero(), 0));
  write_surface_ply(world.surface(), dir + "surface.ply");
  if (core::Status s = stereo::write_stereo_calibration(dir + "calibration.yaml", exact_calibration(world.camera())); !s) {
    return s;
  }
  std::ofstream truth(dir + "truth.yaml");
  write_pose(truth, "T_camera_tip_target", target);
  write_pose(truth, "T_camera_tip", world.T_camera_tip());
  write_pose(truth, "T_camera_marker", world.T_camera_marker());
  write_pose(truth, "T_base_ee_measured", world.psm().measured_cp());
  truth << "contact_distance_um: " << world.contact().distance_um << "\n";
  return core::Status::ok();
}

}  // namespace endoscan::sim
