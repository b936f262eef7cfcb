# Two Imazu situations as cases, for the ground truths of the flawed BC-MPC
# variants (docs/flaws.md, the falsification study in docs/RESULTS.md):
# the head-on (situation 1) and the crossing from starboard where the own
# ship gives way (situation 2), each swept over the target's signed CPA
# distance and its course offset from Imazu's course (scenarios/imazu/*.yaml;
# t_cpa and the speed stay at their defaults). A coarse grid: 11 x 7 = 77
# points per case (the machine was busy). Settings as campaigns/paper_case_study.yaml (separate
# mode, Table 4 hyperparameters), except the length scales: one grid step,
# so that the stated resolution (1.5 length scales) is a single grid point.
# At two steps it was three (120 m x 15 deg, most of this small grid), and
# a COLREG failure at three isolated points was verified in 18 of 20 seeds
# (docs/RESULTS.md, "Flawed CA systems").
# Format: docs/campaigns.md.
campaign: imazu_flaws
mode: separate
seed: 1
budget: 3000

gp:
  n_seed: 1
  n_conf: 3
  kappa: 2
  sigma: 0.5
  sigma_n: 0.02
  variance: latent
  fit_hyperparameters: false

requirements: [safety, mission, colreg]

sim:
  sample_period: 0.5
  ca_period: 1.0
  ca_timeout: 10.0

cases:
  - name: imazu_01
    scenario: imazu_01                   # head-on
    parameters:
      cpa_1: {low: -200, high: 200, step: 40, length_scale: 40, unit: m}                 # 11 values
      course_offset_1: {low: -15, high: 15, step: 5, length_scale: 5, unit: deg}         # 7 values
    fixed: {}
  - name: imazu_02
    scenario: imazu_02                   # crossing from starboard, own ship gives way
    parameters:
      cpa_1: {low: -200, high: 200, step: 40, length_scale: 40, unit: m}                 # 11 values
      course_offset_1: {low: -15, high: 15, step: 5, length_scale: 5, unit: deg}         # 7 values
    fixed: {}
