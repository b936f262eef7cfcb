# Default AutoSim campaign: the paper's Case 1 against its three requirements,
# searched in shared mode (one simulation scores all three requirements and
# feeds all three GPs). Format: docs/campaigns.md.
campaign: default
mode: shared
seed: 1
budget: 300              # simulations of the case; the paper needed <= 27 per requirement

gp:                      # paper, Table 4 (Case 1), except the verification bound:
  n_seed: 1              # as in the published scripts
  confidence: {delta: 0.01}  # instead of Table 4's n_conf: 3; a Verified is wrong with
                         # probability <= 0.01 under the model: δ/2 for the grid
                         # (c = 4.16 on 321 points), δ/2 for the bound on σ
  calibrate_sigma: true  # every std times the upper confidence bound of the runs' scale
  cover_resolution: true # no Verified until every 15-deg box holds a run: the
                         # resolution is guaranteed, not measured
  validation_gate: false # the report still gives the check at each Verified
                         # (all chosen by the study: docs/RESULTS.md, "Certificate defaults")
  kappa: 2
  sigma: 0.5
  sigma_n: 0.02
  variance: latent       # the paper's eq. 19-20; "observation" matches the MATLAB code
  fit_hyperparameters: false

requirements: [safety, mission, colreg]

sim:
  sample_period: 0.5     # s
  ca_period: 1.0         # s
  ca_timeout: 10.0       # s, wall clock

cases:
  - name: case1
    scenario: case1_radial       # obstacle on a direct collision course
    parameters:
      theta: {low: -160, high: 160, step: 1, length_scale: 10, unit: deg}   # 321 points
    fixed: {}                    # other scenario parameters: the scenario's defaults
