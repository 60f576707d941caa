# Tiny end-to-end run of the robots workflow for CI (tests/e2e/test_robots_workflow.py):
#
#   snakemake -j2 --configfile config/robots_smoke.yaml
#
# Two fast moves, one planar (the paper's two-link arm through the URDF path) and one UR5
# (two joints, the rest locked: ADAM dynamics with gravity and the 3-D drawing), on a coarse
# collocation mesh. Two UR5 joints, not three: a fresh $STO_CACHE compiles the model's
# kernels, ~60 s for two joints against ~400 s for three on a loaded machine
# (benchmarks/RESULTS.md, "Robots workflow"). Merged over config/config.yaml.
# Four points of the three-link regime map (target robots_map), across its first
# boundary (one switch per joint -> a second shoulder switch at D ~ 0.8), in two parts.

robots:
  N: 40
  moves:
    planar2_a:  # two unit rods, tip mass 1: (0, 0) -> (90, -45) deg
      robot: planar
      links: 2
      payload: 1.0
      gravity: 0.0
      q0_deg: [0, 0]
      qf_deg: [90, -45]
      rough_tf: 2.0
    ur5_two:  # pan and shoulder lift (gravity), elbow and wrist locked: (0, -90) -> (60, -60) deg
      robot: ur5
      joints: [shoulder_pan_joint, shoulder_lift_joint]
      locked_deg: {elbow_joint: 90, wrist_1_joint: -90, wrist_2_joint: 90, wrist_3_joint: 0}
      time_unit_s: 0.1
      q0_deg: [0, -90]
      qf_deg: [60, -60]
      rough_tf: 3.0

  map:
    links: 3
    payload: 1.0
    gravity: 0.0
    d_start: 0.5
    d_stop: 1.1
    d_step: 0.2
    anchor_every: 3  # no-guess searches at D = 0.5 and 1.1
    parts: 2

figures:
  dpi: 72
