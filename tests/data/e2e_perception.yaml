# The perception end-to-end test's campaign: Case 1 with the case's own
# "typical coastal" perception (AIS class A, radar, navigation noise, Kalman
# tracker: a stochastic scenario, each run seeded), two short runs: one point
# twice (repetitions 0 and 1, two seeds), under the stochastic claim.
campaign: e2e_perception
mode: shared
seed: 11
budget: 2
gp: {n_seed: 1, confidence: {delta: 0.05, violation_probability: 0.001},
     repetitions: {initial: 2}}
requirements: [safety, mission]
sim: {ca_timeout: 10.0}
cases:
  - name: case1
    scenario: case1_radial
    parameters:
      theta: {low: -160, high: 160, step: 80, length_scale: 80, unit: deg}
    fixed: {duration: 60, time_to_collision: 40}
    perception: {preset: typical_coastal}
