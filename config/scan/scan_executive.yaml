# The scan executive (the experiment's sequence on /scan/status). Every key is declared with
# its range in components/scan/component/scan_executive_component.cpp; these are the defaults.
scan_executive:
  ros__parameters:
    enable_robot: true          # enable and home the PSM at start if it is not
    standby_pose: []            # x y z qx qy qz qw (camera frame); [] = where the probe is at start
    global_speed_mm_s: 5.0      # standby <-> scan start
    local_speed_mm_s: 1.0       # along the local pattern (a request may override)
    angular_speed_deg_s: 20.0
    approach_standoff_mm: 0.3   # the global trajectory ends this far above the surface
    retract_mm: 3.0             # lift along the probe axis before returning
    arrive_tolerance_mm: 0.5    # at a trajectory's end the tip must be this close ...
    arrive_timeout_s: 10.0      # ... this long after the planned end, else unreachable
    plan_timeout_s: 5.0         # wait this long for the trajectory_planner
    contact_timeout_s: 20.0     # no pCLE contact this long after arriving stops the scan
    contact_frames: 5           # valid mosaic shifts within contact_window_s = in contact
    contact_window_s: 0.25
    hold_timeout_s: 1.0         # a safety hold of the servo this long stops the scan
    default_width_mm: 1.5       # scan width when a request gives 0
    fov_um: 240.0               # pCLE field of view, for coverage
    status_rate_hz: 10.0
    coverage_period_s: 1.0
    gap_fill_passes: 2          # after the pattern, back to the gaps where contact was lost (0: never)
    gap_fill_max_views: 40      # most views of one revisit
    gap_view_radius_um: 80.0    # of each revisit view's 120 um radius, this much counts as covered
    gap_view_dwell_s: 0.3       # the probe stays this long at each revisit view
    gap_margin_um: 40.0         # gaps planned as if each frame covered this much less on every side (placement error)
