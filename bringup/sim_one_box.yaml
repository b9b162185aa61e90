# Everything on one machine: the simulated twin, perception, mosaicking and the autonomous
# scan (pose filter, planner, visual servo with its safety supervisor, scan executive). The
# scanning components run on the simulator's clock (/clock). Start a scan with
#   build/bin/endoscan scan --target-px 640,360 --pattern spiral
# and watch it with
#   build/bin/endoscan topic hz /stereo/left/image_raw
#   build/bin/endoscan topic echo /PSM1/operating_state
#   build/bin/endoscan topic echo /probe/marker_status
#   build/bin/endoscan topic hz /pcle/image             (80 Hz, from the sim's frame server)
#   build/bin/endoscan topic echo /mosaic/info          (the mosaic of /pcle/image, 5 Hz)
#   build/bin/endoscan topic hz /fusion/cloud           (the mosaics on the surface, 1 Hz while they grow)
# and in a browser at http://127.0.0.1:8080/ (the viewer: click the camera view to scan there).
#   build/bin/endoscan topic hz /surface/points   (latched: built once at start, and again
#                                                  on each /surface/trigger or ScanRequest
#                                                  with COMMAND_RECONSTRUCT)
environment:
  ROS_LOCALHOST_ONLY: "1"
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
        params: ../config/pcle/pcle_bridge.yaml
  - name: mosaicker
    components:
      - component: mosaicker
        params: [../config/pcle/mosaicker.yaml, ../config/calib/probe_rotation.yaml]
        parameters: {save_dir: out/mosaics}  # relative to where the launch runs (tools/run.sh: the repository)
  - name: fusion3d
    components:
      - component: fusion3d
        params: ../config/fusion/fusion3d.yaml
        parameters: {export_dir: out/fusion}  # fusion.ply and fusion.pcd on stop
  - name: viewer
    components:
      - component: viewer
        params: ../config/viewer/viewer.yaml  # http://127.0.0.1:8080/ (address 0.0.0.0: the LAN)
  - name: scan
    components:
      - component: pose_filter
        params: ../config/scan/pose_filter.yaml
        # A responsive filter for servoing: the defaults suit a steady 1 mm/s scan but lag a
        # 5 mm/s approach by up to 1.4 mm (measured by endoscan evaluate servo).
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
