# The regime atlas (sto.arm.atlas): tf and the optimal switching structure over
# D x mu (unit bounds) and D x us_max/ue_max (mu = 1), 40 distances x 16 rows each.
#
#   snakemake -j2 atlas --configfile config/atlas.yaml
#
# Snakemake merges this file over config/config.yaml; the target `atlas` runs only the
# atlas rules (one job per row, then one merge job per atlas: continuation across rows and
# the boundary bisection) and the three sweeps it is compared with. Keys: config/README.md.

atlas:
  d_start: 0.1  # D = 0.1, 0.2, ..., 3.9 (the sweeps' points) and 3.95
  d_stop: 3.95
  d_step: 0.1
  # global searches at D = 0.1, 1, 2, 3 and 3.95 in every row (the sweeps: every 0.5);
  # continuation along the row, the bump searches and the merge's continuation across rows
  # do the rest. Rows mu = 1, 2, 3 and ratios 0.25, 1.52 with anchors every 0.5 gave the
  # same 200 tf to 1e-6 (2026-12-17) in 17-36% less time.
  anchor_step: 1.0
  bisect_tol: 1.0e-3
  compare_sweeps: true
  maps:
    mu:  # payload; the paper's rows mu = 1 (Fig. 4) and mu = 2 (Fig. 10)
      axis: mu
      values: [0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4, 2.6, 2.8, 3.0]
      ue_max: 1
    bounds:  # us_max / ue_max, log-spaced 0.25 * 2**(k/5); the paper's rows 1 and 0.5 (Fig. 13)
      axis: torque_ratio
      values: [0.25, 0.287175, 0.329877, 0.378929, 0.435275, 0.5, 0.574349, 0.659754,
               0.757858, 0.870551, 1.0, 1.148698, 1.319508, 1.515717, 1.741101, 2.0]
      mu: 1
      ue_max: 1
