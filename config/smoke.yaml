# Tiny end-to-end run for CI (tests/e2e/test_pipeline.py): every rule and every figure, three
# distances per sweep set (one per regime: one switch, singular, symmetric).
#
#   snakemake -j2 --configfile config/smoke.yaml
#
# Snakemake merges this file over config/config.yaml key by key, so the cases of the full
# run are kept and the sweep sets below (same names) replace only their ranges.

sweeps:
  mu1_us1: {mu: 1, us_max: 1, ue_max: 1, d_start: 1.4, d_stop: 3.8, d_step: 1.2}
  mu2_us1: {mu: 2, us_max: 1, ue_max: 1, d_start: 1.4, d_stop: 3.8, d_step: 1.2}
  mu1_us05: {mu: 1, us_max: 0.5, ue_max: 1, d_start: 1.4, d_stop: 3.8, d_step: 1.2}

figures:
  dpi: 72

crosscheck:  # coarse mesh; the first distance of each sweep set; the cases warm only
  N: 40
  sweep_every: 3
  mesh_study_N: 40
  case_multistart: false  # the multistart of the cases: tests/unit/test_crosscheck.py
  compiled: false  # a fresh machine each run: six solver compiles (~50 s) would cost more than they save

sweep_link:  # the every-point collocation audit only in the full run (config/config.yaml)
  audit_N: 0
