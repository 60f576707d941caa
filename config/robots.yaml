# Time-optimal rest-to-rest moves of robot arms (issue 31, item 4; sto.robots.moves):
#
#   snakemake -j2 --configfile config/robots.yaml
#
# Snakemake merges this file over config/config.yaml; with a robots section the default
# target is `robots` (workflow/rules/robots.smk): one job per move (STO without a guess,
# then the collocation on N intervals warm from STO's answer and its mesh error), the
# table results/robots.parquet, a figure and a GIF per move, paper_figures/ROBOTS.md.
# The paper's run (no robots section) is unchanged. Keys: config/README.md.
#
# The three-link regime map (robots.map) is its own target, not part of `robots`:
#
#   snakemake -j2 robots_map --configfile config/robots.yaml
#
# benchmarks/bench_robots_map.py's grid (benchmarks/RESULTS.md, "Three-link regime map"),
# one job per no-guess point (seven), then the merge: 501 s of `snakemake -j2` on the
# loaded 2-core machine, most of it the no-guess searches at D = 4.3, 5.3 and 5.5.
#
# The catalogue, chosen by measurement (benchmarks/RESULTS.md, "Robots workflow"): the
# three-link planar arm of bench_robots (unit rods, tip mass 1, |tau_i| <= 1) from rest at
# (0, 0, 0) to four end configurations (10-40 s of STO each), and two UR5 moves of the first
# three joints with the wrist locked (10-45 s each now that the Seed is compiled; the
# collocation and its 2N mesh error cost 1-2 min more). Together about 10 min of one core.

robots:
  N: 200
  moves:
    planar3_a:  # bench_robots' planar3
      robot: planar
      links: 3
      payload: 1.0
      gravity: 0.0
      q0_deg: [0, 0, 0]
      qf_deg: [90, -45, 45]
      rough_tf: 2.0
    planar3_b:
      robot: planar
      links: 3
      payload: 1.0
      gravity: 0.0
      q0_deg: [0, 0, 0]
      qf_deg: [45, 45, 45]
      rough_tf: 2.0
    planar3_c:
      robot: planar
      links: 3
      payload: 1.0
      gravity: 0.0
      q0_deg: [0, 0, 0]
      qf_deg: [120, -90, 0]
      rough_tf: 2.0
    planar3_d:
      robot: planar
      links: 3
      payload: 1.0
      gravity: 0.0
      q0_deg: [0, 0, 0]
      qf_deg: [60, 0, -60]
      rough_tf: 2.0
    ur5_a:  # bench_robots' ur5_three: gravity, URDF torque limits (150 N m), T = 0.1 s
      robot: ur5
      joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint]
      locked_deg: {wrist_1_joint: -90, wrist_2_joint: 90, wrist_3_joint: 0}
      time_unit_s: 0.1
      q0_deg: [0, -90, 0]
      qf_deg: [90, -45, 90]
      rough_tf: 5.0
    ur5_b:  # the upper arm level at both ends: pan and elbow turn 45 deg
      robot: ur5
      joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint]
      locked_deg: {wrist_1_joint: -90, wrist_2_joint: 90, wrist_3_joint: 0}
      time_unit_s: 0.1
      q0_deg: [0, -90, 0]
      qf_deg: [45, -90, 45]
      rough_tf: 5.0

  map:  # three unit rods, tip mass 1, D = 0.3, 0.5, ..., 5.5 (the reach is 6)
    links: 3
    payload: 1.0
    gravity: 0.0
    d_start: 0.3
    d_stop: 5.5
    d_step: 0.2
    anchor_every: 5  # no-guess searches at D = 0.3, 1.3, ..., 5.3 and 5.5
    parts: 7  # one job per no-guess point

figures:
  dpi: 150
