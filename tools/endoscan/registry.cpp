#include "registry.hpp"

#include "demo/listener.hpp"
#include "demo/talker.hpp"
#include "fusion3d_component.hpp"
#include "marker_tracker_component.hpp"
#include "mosaicker_component.hpp"
#include "pcle_bridge_component.hpp"
#include "pose_filter_component.hpp"
#include "recorder_component.hpp"
#include "scan_executive_component.hpp"
#include "sim_component.hpp"
#include "stereo_camera_component.hpp"
#include "stereo_reconstruction.hpp"
#include "trajectory_planner_component.hpp"
#include "viewer_component.hpp"
#include "visual_servo_component.hpp"

namespace endoscan::cli {

const core::ComponentRegistry& component_registry() {
  static const core::ComponentRegistry registry = [] {
    core::ComponentRegistry components;
    components.add(core::make_component_info<demo::Talker>(
        "talker", "demo: publishes 'hello <n>' on /chatter"));
    components.add(core::make_component_info<demo::Listener>(
        "listener", "demo: logs what arrives on /chatter"));
    components.add(core::make_component_info<sim::SimComponent>(
        "sim", "simulated twin: tissue, dVRK PSM, stereo laparoscope, pCLE frame server"));
    components.add(core::make_component_info<stereo::StereoCameraComponent>(
        "stereo_camera", "stereo laparoscope driver: V4L2 devices, packed video or recordings"));
    components.add(core::make_component_info<stereo::StereoReconstruction>(
        "stereo_reconstruction", "tissue surface with normals from the stereo pair, on request"));
    components.add(core::make_component_info<marker::MarkerTrackerComponent>(
        "marker_tracker", "probe pose from the marker on the left image: blobs, Lucas-Kanade, EPnP"));
    components.add(core::make_component_info<pcle::PcleBridgeComponent>(
        "pcle_bridge", "endomicroscope frame server (TCP) -> /pcle/image, reconnecting with backoff"));
    components.add(core::make_component_info<pcle::MosaickerComponent>(
        "mosaicker", "pCLE mosaic: /pcle/image -> /mosaic/shift (80 Hz), /mosaic/image, /mosaic/info"));
    components.add(core::make_component_info<fusion::Fusion3dComponent>(
        "fusion3d", "mosaics laid onto the surface: /mosaic/image + /mosaic/info + /surface/points -> /fusion/cloud"));
    components.add(core::make_component_info<scan::PoseFilterComponent>(
        "pose_filter", "Kalman filter: /probe/camera_pose + /mosaic/shift -> /probe/pose (100 Hz, covariance)"));
    components.add(core::make_component_info<scan::TrajectoryPlannerComponent>(
        "trajectory_planner", "start pose, global and local (spiral, raster) trajectories from /surface/points"));
    components.add(core::make_component_info<scan::VisualServoComponent>(
        "visual_servo", "/servo/path + /probe/pose -> /PSM1/servo_cp through the safety supervisor"));
    components.add(core::make_component_info<scan::ScanExecutiveComponent>(
        "scan_executive", "the scan experiment: standby, global, local, return; /scan/status"));
    components.add(core::make_component_info<viewer::ViewerComponent>(
        "viewer", "web page: AR camera view, live mosaic, 3-D fusion, scan status; click to scan (default :8080)"));
    components.add(core::make_component_info<bag::RecorderComponent>(
        "recorder", "any topics -> MCAP (ROS 2 profile), for endoscan play, ros2 bag, Foxglove"));
    return components;
  }();
  return registry;
}

}  // namespace endoscan::cli
