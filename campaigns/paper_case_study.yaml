# The paper's case study as its reference scripts run it: both cases, each
# requirement searched on its own (separate mode), up to 3000 simulations
# per case and requirement. Hyperparameters from Table 4.
# Format: docs/campaigns.md.
campaign: paper_case_study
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
  - name: case1
    scenario: case1_radial               # obstacle on a direct collision course
    parameters:
      theta: {low: -160, high: 160, step: 1, length_scale: 10, unit: deg}    # 321 points
    fixed: {}                            # other scenario parameters: the scenario's defaults
  - name: case2
    scenario: case2_headon_maneuver      # head-on; the obstacle turns by theta
    parameters:
      theta: {low: -60, high: 60, step: 2, length_scale: 6, unit: deg}            # 61 values
      obstacle_speed: {low: 0, high: 20, step: 0.5, length_scale: 2, unit: m/s}   # 41 values
    fixed: {}                            # other scenario parameters: the scenario's defaults
