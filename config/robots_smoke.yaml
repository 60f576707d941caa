# Tiny end-to-end run of the robots workflow for CI (tests/e2e/test_robots_workflow.py):
#
#   snakemake -j2 --configfile config/robots_smoke.yaml
#
# Two fast moves, one planar (the paper's two-link arm through the URDF path) and one UR5
# (three joints, wrist locked: ADAM dynamics with gravity and the 3-D drawing), on a coarse
# collocation mesh. Merged over config/config.yaml, as config/robots.yaml.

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
    ur5_b:  # as config/robots.yaml's
      robot: ur5
      joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint]
      locked_deg: {wrist_1_joint: -90, wrist_2_joint: 90, wrist_3_joint: 0}
      time_unit_s: 0.1
      q0_deg: [0, -90, 0]
      qf_deg: [45, -90, 45]
      rough_tf: 5.0

figures:
  dpi: 72
