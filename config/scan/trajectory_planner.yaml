# The trajectory planner (the trajectory_planner component): /scan/request COMMAND_START ->
# /scan/global_trajectory, /scan/trajectory (nav_msgs/Path, camera frame), /scan/plan_result.
# Every key, its range and its default: build/bin/endoscan run trajectory_planner --list-params
trajectory_planner:
  ros__parameters:
    # Start pose: the surface fitted around the target
    fit_radius_mm: 3.0              # surface points this close to the target are fitted (local quadric)
    min_points: 20                  # fewer points within fit_radius_mm (after outliers): error
    outlier_threshold_sigma: 3.0    # fit residuals beyond this many robust sigmas are dropped
    curvature_correction: true      # quadric height field, so curvature does not bias the start point
    on_surface_tolerance_mm: 1.0    # a 3D target farther than this from every surface point is off the surface
    ray_tolerance_mm: 0.5           # surface points this close to a pixel's ray are its candidate hits
    ray_depth_window_mm: 3.0        # candidates this far behind the nearest belong to the hit (not a fold behind)
    max_view_angle_deg: 80.0        # the normal must be within this angle of the direction to the camera
    face_marker: true               # roll the start pose about the normal so the marker faces the camera
    # probe_tip_file: default config/calib/probe_tip.yaml of the source tree (T_M^D, for face_marker)
    reference_x: [1.0, 0.0, 0.0]    # without face_marker: camera-frame direction projected on the tangent plane as x_D (raster rows)
    pixel_on_raw_image: true        # target pixels are on the raw left image (undistorted + rectified via camera_info)
    # Global trajectory: probe pose -> hover above the start -> down the normal
    global_step_mm: 0.5             # largest translation between global waypoints
    global_step_deg: 1.0            # largest rotation between global waypoints
    hover_mm: 5.0                   # descend the last hover_mm along the normal (0: straight to the start)
    # Local scan defaults, for a ScanRequest's 0 fields
    fov_um: 240.0                   # pCLE field of view; the default line spacing is half of it
    width_mm: 1.5                   # w: raster side, spiral diameter (0.5-5 mm)
    line_spacing_um: 0.0            # delta_f between rows / rings; 0: fov_um / 2 = 120 um
    point_spacing_um: 20.0          # delta_l between consecutive waypoints along the path
    overshoot_mm: 0.2               # raster rows run this far beyond the region on both ends
    # Limits and outputs
    max_travel_mm: 60.0             # a start pose farther than this from the probe is unreachable
    standby_pose: []                # [x, y, z, qx, qy, qz, qw] (m, camera frame) used until a /probe/pose comes
    frame_id: "camera"              # frame of the published paths
    stats_period_s: 10.0            # one-line summary (requests planned, failed) this often
