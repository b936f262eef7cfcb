# The DDS/direct identity at a sample period of 0.1 s, which is no power-of-two
# fraction of a second: 3 * 0.1 != 0.3 in floating point, so the two backends
# agree only because both take every time stamp from the same integer
# nanoseconds. Windows whose edges fall on samples (2.3 s and 0.3 s after the
# window start) decide on exactly that last bit. Two short runs.
campaign: e2e-fine
mode: shared
seed: 7
budget: 2
gp: {n_seed: 2}
requirements:
  - safety
  - name: window_edge
    formula: "always[0, 2.3] (d >= 0)"
    normalization: {d: 10000}
  - name: nested_windows
    formula: "always[0, 2.3] (eventually[0, 0.3] (d <= 3000))"
    normalization: {d: 10000}
sim: {sample_period: 0.1, ca_period: 1.0, ca_timeout: 10.0}
cases:
  - name: case1
    scenario: case1_radial
    parameters:
      theta: {low: -160, high: 160, step: 40, length_scale: 40, unit: deg}
    fixed: {duration: 40, time_to_collision: 30}
