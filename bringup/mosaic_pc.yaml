# The mosaic PC of a two-machine deployment (ARCHITECTURE.md section 3): the pCLE mosaic, the 3-D
# fusion and the viewer. /pcle/image, the camera images, poses and the surface come from the host
# PC (bringup/host_pc.yaml); /mosaic/shift goes back to its pose filter at 80 Hz. Start it with
# bringup/mosaic_pc.sh (docs/deployment.md), from the repository root: save_dir and export_dir
# below are relative to where the launch runs.
processes:
  - name: mosaicker
    components:
      - component: mosaicker
        params: [../config/pcle/mosaicker.yaml, ../config/calib/probe_rotation.yaml]
        parameters: {save_dir: out/mosaics}
  - name: fusion3d
    components:
      - component: fusion3d
        params: ../config/fusion/fusion3d.yaml
        parameters: {export_dir: out/fusion}  # fusion.ply and fusion.pcd on stop
  - name: viewer
    components:
      - component: viewer
        # http://127.0.0.1:8080/ on this machine; address 0.0.0.0 serves it to the LAN.
        params: ../config/viewer/viewer.yaml
# To record the session here as well (endoscan bag info / play / fuse --recording read it), add:
#  - name: recorder
#    components:
#      - component: recorder
#        parameters: {topics: [/pcle/image, /probe/camera_pose, /scan/request, /scan/status,
#                              /mosaic/info, /mosaic/image, /surface/points], output: out/session.mcap}
# or run `build/bin/endoscan record ... -o out/session.mcap` beside it (all: true records the
# camera images too, about 62 MB/s).
