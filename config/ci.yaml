# CI-sized run for the regression tests (tests/regression): every case, and sweeps coarse
# enough to be quick (D/L = 0.2 to 4.0 in steps of 0.2) but fine enough to check the
# paper's claims on Figs 4, 10 and 13 (each regime has points in it).
#
#   snakemake -j2 --configfile config/ci.yaml                       # every rule
#   snakemake -j2 --configfile config/ci.yaml results/cases.parquet results/sweeps.parquet
#
# The regression tests build the second: the two tables they read (tests/regression/
# conftest.py), in a copy of the smoke run's directory, whose cases are the same jobs.
# Merged over config/config.yaml: the cases of the full run are kept.

sweeps:
  mu1_us1: {mu: 1, us_max: 1, ue_max: 1, d_start: 0.2, d_stop: 4.0, d_step: 0.2}
  mu2_us1: {mu: 2, us_max: 1, ue_max: 1, d_start: 0.2, d_stop: 4.0, d_step: 0.2}
  mu1_us05: {mu: 1, us_max: 0.5, ue_max: 1, d_start: 0.2, d_stop: 4.0, d_step: 0.2}

figures:
  dpi: 72

crosscheck:
  N: 100
  sweep_every: 5
  mesh_study_N: 50  # the regression tests do not read the mesh study
  compiled: false  # a fresh machine each run: six solver compiles (~50 s) would cost more than they save

sweep_link:  # the every-point collocation audit only in the full run (config/config.yaml)
  audit_N: 0
