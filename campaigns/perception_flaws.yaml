# The flaw benchmark's perception cases: the flawed BC-MPC variants that only
# perception exposes (track_jump_gate, speed_change_stop; docs/flaws.md) on
# Case 1 with the typical coastal perception (AIS class A,
# ARPA radar with clutter, GNSS/gyro/log noise, a Kalman tracker; no current,
# so what fails is the CA system's reading of its tracks). A coarse grid: Case 1
# every 10 deg with the collision 50 s out and 90 s runs (33 points), as
# tests/test_flaws_caught.py runs it. The perception makes the case stochastic,
# so the campaign states the stochastic claim (docs/verification.md, "Stochastic
# cases"). Shared mode: one run scores every requirement, and the run of a
# point's repetition r has the seed run_seed(seed, case, point, r), the one the
# repeated ground truths use (scripts/ground_truth.py --repetitions). Format:
# docs/campaigns.md.
campaign: perception_flaws
mode: shared
seed: 1
budget: 300

gp:
  n_seed: 1
  confidence: {delta: 0.01, violation_probability: 0.001}
  repetitions: {initial: 1}
  kappa: 2
  sigma: 0.5
  sigma_n: 0.02

requirements: [safety, mission, colreg]

sim:
  sample_period: 0.5
  ca_period: 1.0
  ca_timeout: 10.0

cases:
  - name: coastal_case1
    scenario: case1_radial
    parameters:
      theta: {low: -160, high: 160, step: 10, length_scale: 20, unit: deg}      # 33 points
    fixed: {time_to_collision: 50, duration: 90}
    perception: {preset: typical_coastal}
