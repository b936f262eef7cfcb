# The stochastic campaign: Case 1 and two Imazu situations seen through the
# typical coastal perception (scenarios/coastal/), so every run of a point
# differs and each run has its own seed.
campaign: coastal
mode: shared
seed: 1
budget: 3000             # runs per case: repetitions of points included
gp:
  confidence: {delta: 0.01, violation_probability: 0.001}
                         # Verified (p, δ): at every grid point a run violates with
                         # probability <= 0.001, except with probability <= 0.01
  noise: heteroscedastic # the runs' spread varies over the grid (log-variance GP)
  noise_check: true      # no Verified if the runs show heavier tails than Gaussian
  repetitions: {initial: 1, maximum: 3000}
  kappa: 2
  sigma: 0.5
  sigma_n: 0.02          # the floor of every noise std
requirements: [safety, mission, colreg]
cases:
  - name: case1
    scenario: ../scenarios/coastal/case1_radial_coastal.yaml
    parameters:
      theta: {low: -160, high: 160, step: 4, length_scale: 10, unit: deg}   # 81 points
  - name: imazu_01
    scenario: ../scenarios/coastal/imazu_01_coastal.yaml
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_02
    scenario: ../scenarios/coastal/imazu_02_coastal.yaml
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
