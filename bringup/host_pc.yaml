# The host PC of a two-machine deployment (ARCHITECTURE.md section 3): the simulated twin in place
# of the robot, the stereo camera and the endomicroscope's frame server, then perception and the
# autonomous scan. Its partner is bringup/mosaic_pc.yaml on the mosaic PC; the two meet over UDP on
# one ROS_DOMAIN_ID. Start it with bringup/host_pc.sh (docs/deployment.md: domain, interface, ports,
# peers), which sets the transport environment and runs `endoscan launch` on this file. The same
# components as bringup/sim_one_box.yaml, with the same parameters, less the mosaic PC's.
# Scan from either machine (same domain): build/bin/endoscan scan --target-px 640,360
processes:
  - name: sim
    components:
      - component: sim
        params: ../config/sim/kidney_phantom.yaml
  - name: stereo_reconstruction
    components:
      - component: stereo_reconstruction
        params: ../config/stereo/stereo_reconstruction.yaml
  - name: marker_tracker
    components:
      - component: marker_tracker
        params: ../config/marker/marker_tracker.yaml
  - name: pcle_bridge
    components:
      - component: pcle_bridge
        params: ../config/pcle/pcle_bridge.yaml  # the sim's frame server on this machine
  - name: scan
    components:
      - component: pose_filter
        params: ../config/scan/pose_filter.yaml
        # As in sim_one_box.yaml: responsive enough for a 5 mm/s approach.
        parameters: {use_sim_time: true, accel_psd_translation: 1.0e-5, accel_psd_rotation: 1.0e-2}
      - component: trajectory_planner
        params: ../config/scan/trajectory_planner.yaml
        parameters: {use_sim_time: true}
      - component: visual_servo
        params: ../config/scan/visual_servo.yaml
        parameters: {use_sim_time: true}
      - component: scan_executive
        params: ../config/scan/scan_executive.yaml
        parameters: {use_sim_time: true}
