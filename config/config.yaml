# The paper's full run: every printed trajectory and the three sweeps of Figs 4, 10, 13
# (D/L = 0.1 to 4.0 in steps of 0.1). Keys: config/README.md; schema:
# workflow/schemas/config.schema.yaml. A case's parameters must be those of the problem
# `sto case` solves (the packaged printed table; sto.paper.cases.case_problem): a mismatch
# stops the run before any job, naming the key.

cases:
  fig03a:  # Eq. (35); erratum 3: posed by joint angles, not by the end points of Eq. (33)
    figure: "3a"
    fixed_endpoints: {theta_s0_deg: 0, theta_e0_deg: 0, theta_s_f_deg: 135, theta_e_f_deg: 0}
    mu: 1
    us_max: 1
    ue_max: 1
  fig03b:  # Eq. (36)
    figure: "3b"
    fixed_endpoints: {theta_s0_deg: 0, theta_e0_deg: 0, theta_s_f_deg: 135, theta_e_f_deg: -360}
    mu: 1
    us_max: 1
    ue_max: 1
  fig05: {figure: "5", distance: 1.4, mu: 1, us_max: 1, ue_max: 1}
  fig06: {figure: "6", distance: 1.5, mu: 1, us_max: 1, ue_max: 1}
  fig07: {figure: "7", distance: 2.6, mu: 1, us_max: 1, ue_max: 1}
  fig08: {figure: "8", distance: 2.7, mu: 1, us_max: 1, ue_max: 1}
  fig09: {figure: "9", distance: 3.9, mu: 1, us_max: 1, ue_max: 1}
  fig11: {figure: "11", distance: 3.8, mu: 2, us_max: 1, ue_max: 1}
  fig12: {figure: "12", distance: 3.8, mu: 2, us_max: 1, ue_max: 1}
  fig14: {figure: "14", distance: 3.8, mu: 1, us_max: 0.5, ue_max: 1}
  # Fig. 15: the paper does not state the case; sto.paper.fig15 identifies it (module docstring):
  # mu = 1, bounds 1, stretched start, shoulder to 45 deg; the optimum winds the elbow by
  # -360 deg, the "conventional" trajectory does not.
  fig15opt:
    figure: "15opt"
    fixed_endpoints: {theta_s0_deg: 0, theta_e0_deg: 0, theta_s_f_deg: 45, theta_e_f_deg: -360}
    mu: 1
    us_max: 1
    ue_max: 1
  fig15conv:
    figure: "15conv"
    fixed_endpoints: {theta_s0_deg: 0, theta_e0_deg: 0, theta_s_f_deg: 45, theta_e_f_deg: 0}
    mu: 1
    us_max: 1
    ue_max: 1

sweeps:
  mu1_us1: {mu: 1, us_max: 1, ue_max: 1, d_start: 0.1, d_stop: 4.0, d_step: 0.1}  # Figs 4, 10, 13
  mu2_us1: {mu: 2, us_max: 1, ue_max: 1, d_start: 0.1, d_stop: 4.0, d_step: 0.1}  # Fig. 10
  mu1_us05: {mu: 1, us_max: 0.5, ue_max: 1, d_start: 0.1, d_stop: 4.0, d_step: 0.1}  # Fig. 13

figures:
  dpi: 200

sweep_link:  # continuation across the sweep sets and the cases; collocation audit of every point
  audit_N: 40
  compiled: true  # the audit's IPOPT solver compiled once by CasADi's JIT (needs gcc)

crosscheck:  # every case and every 5th sweep point by direct collocation (sto crosscheck)
  N: 200
  sweep_every: 5
  compiled: true  # the collocation solvers compiled once per machine (CasADi JIT, needs gcc)

