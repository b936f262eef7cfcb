# The stochastic campaign: Case 1 and two Imazu situations seen through the
# typical coastal perception (scenarios/coastal/), so every run of a point
# differs and each run has its own seed.
campaign: coastal
mode: shared
seed: 1
budget: 300
requirements: [safety, mission, colreg]
cases:
  - name: case1
    scenario: ../scenarios/coastal/case1_radial_coastal.yaml
    parameters:
      theta: {low: -160, high: 160, step: 2, length_scale: 10, unit: deg}   # 161 points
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
