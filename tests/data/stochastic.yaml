# The stochastic campaign test's campaign: Case 1 with the case's own "typical
# coastal" perception (every run seeded), the stochastic claim, two runs of a
# point when it is first asked, and a budget too small for a Verified (p, δ)
# of safety; every run violates wide_berth (the target comes within 1 km).
campaign: stochastic
mode: shared
seed: 3
budget: 8
gp:
  n_seed: 2
  confidence: {delta: 0.05, violation_probability: 0.01}
  repetitions: {initial: 2, maximum: 4}
requirements:
  - safety
  - name: wide_berth
    formula: "always (d >= 1000)"
    normalization: {d: 100}
cases:
  - name: case1
    scenario: case1_radial
    parameters:
      theta: {low: -160, high: 160, step: 80, length_scale: 80, unit: deg}
    fixed: {duration: 50, time_to_collision: 40}
    perception: {preset: typical_coastal}
