# R_D^I, the pCLE image's rotation about the probe axis z_D, for the mosaicker (its
# image_rotation_deg). The simulator's probe is mounted with its image along the tip frame
# (scenario pcle.image_rotation_deg 0), so this default is 0. On a real probe, or a scenario
# with another pcle.image_rotation_deg, measure it with the system running:
#   build/bin/endoscan calibrate probe-rotation --target-px U,V
# which overwrites this file.
mosaicker:
  ros__parameters:
    image_rotation_deg: 0.0
