# The property suite's cheapest campaign: tiny.yaml on a two-point grid, one requirement,
# one simulation.
campaign: tiny
budget: 1
requirements: [safety]
cases:
  - name: tiny
    scenario: tiny.yaml
    parameters:
      course: {low: 170, high: 190, step: 20, length_scale: 10, unit: deg}
