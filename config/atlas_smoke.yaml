# A few points of each atlas for CI (tests/e2e/test_atlas.py):
#
#   snakemake -j2 atlas --configfile config/smoke.yaml config/atlas_smoke.yaml
#
# Two rows per atlas (each includes a paper row, shared with the smoke sweeps at D = 1.4
# and 2.6), three distances, so that regime boundaries are crossed and bisected.

atlas:
  d_start: 1.4
  d_stop: 2.6
  d_step: 0.6
  anchor_step: 0.6
  bisect_tol: 1.0e-3
  compare_sweeps: true
  maps:
    mu:
      axis: mu
      values: [1.0, 1.5]
      ue_max: 1
    bounds:
      axis: torque_ratio
      values: [0.5, 1.0]
      mu: 1
      ue_max: 1
