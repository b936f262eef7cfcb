# A small campaign for the tests of N workers (tests/test_workers.py): a coarse
# Case 1 grid, two requirements, short runs; enough runs for asks to overlap.
campaign: workers
mode: shared
seed: 2
budget: 6
gp: {n_seed: 2}
requirements: [safety, mission]
cases:
  - name: case1
    scenario: case1_radial
    parameters:
      theta: {low: -160, high: 160, step: 20, length_scale: 40, unit: deg}
    fixed: {duration: 60, time_to_collision: 40}
