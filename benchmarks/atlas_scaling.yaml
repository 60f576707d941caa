# The -j1 against -j2 scaling of the atlas (benchmarks/bench_atlas.py --jobs 1 2): the
# full D grid of config/atlas.yaml, three rows per atlas (six row jobs), no sweeps.
atlas:
  d_start: 0.1
  d_stop: 3.95
  d_step: 0.1
  anchor_step: 1.0
  bisect_tol: 1.0e-3
  compare_sweeps: false
  maps:
    mu:
      axis: mu
      values: [0.4, 1.0, 1.6]
      ue_max: 1
    bounds:
      axis: torque_ratio
      values: [0.5, 1.0, 1.741101]
      mu: 1
      ue_max: 1
