# The live-view test's campaign: two short Case 1 runs (50 s of simulated time)
# with the case's own "typical coastal" perception (tracks and AIS reports to
# show beside the truth), a budget of two and two built-in requirements, so
# every topic the live view serves is seen, twice, within a few seconds.
campaign: live
mode: shared
seed: 7
budget: 2
gp: {n_seed: 2, confidence: {delta: 0.05, violation_probability: 0.001}}
requirements: [safety, mission]
sim: {ca_timeout: 10.0}
cases:
  - name: case1
    scenario: case1_radial
    parameters:
      theta: {low: -160, high: 160, step: 80, length_scale: 80, unit: deg}
    fixed: {duration: 50, time_to_collision: 40}
    perception: {preset: typical_coastal}
