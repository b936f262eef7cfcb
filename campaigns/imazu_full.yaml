# Whole encounters: four 3-target Imazu situations with all ten of their
# parameters swept on continuous ranges (t_cpa and each target's course
# offset, speed factor and signed CPA distance; scenarios/imazu/*.yaml).
# No grid holds ten dimensions, so each case is searched on candidates
# (search/falsifier.py, docs/verification.md "Searching without a grid"):
# uniform runs and a trust region around the lowest robustness. A covered
# verification would need far more simulations than the budget (the floor
# is printed before the campaign runs), so a case ends FALSIFIED with a
# counterexample or INCONCLUSIVE with a bound on the fraction of the
# space where a requirement is violated (exact binomial, δ = 0.01).
# GP length scales: one fifth of each range. A whole run is 240
# simulations, 1–2 s of CPU each on the direct backend.
#   python3 scripts/run_campaign.py --campaign campaigns/imazu_full.yaml --backend direct
campaign: imazu_full
mode: shared
seed: 1
budget: 60               # simulations per situation

gp:
  confidence: {delta: 0.01}   # the statistical claim's δ
  kappa: 2
  sigma: 0.5
  sigma_n: 0.02

search:
  method: falsify
  uniform_share: 0.25    # one run in four after the initial design is uniform

requirements: [safety, mission, colreg]

cases:
  - name: imazu_12
    scenario: imazu_12
    parameters:
      t_cpa: {low: 90, high: 240, length_scale: 30, unit: 's'}
      course_offset_1: {low: -15, high: 15, length_scale: 6, unit: 'deg'}
      speed_factor_1: {low: 0.5, high: 1.5, length_scale: 0.2, unit: '-'}
      cpa_1: {low: -200, high: 200, length_scale: 80, unit: 'm'}
      course_offset_2: {low: -15, high: 15, length_scale: 6, unit: 'deg'}
      speed_factor_2: {low: 0.5, high: 1.5, length_scale: 0.2, unit: '-'}
      cpa_2: {low: -200, high: 200, length_scale: 80, unit: 'm'}
      course_offset_3: {low: -5, high: 5, length_scale: 2, unit: 'deg'}
      speed_factor_3: {low: 0.5, high: 1.5, length_scale: 0.2, unit: '-'}
      cpa_3: {low: -200, high: 200, length_scale: 80, unit: 'm'}
  - name: imazu_13
    scenario: imazu_13
    parameters:
      t_cpa: {low: 90, high: 240, length_scale: 30, unit: 's'}
      course_offset_1: {low: -15, high: 15, length_scale: 6, unit: 'deg'}
      speed_factor_1: {low: 0.5, high: 1.5, length_scale: 0.2, unit: '-'}
      cpa_1: {low: -200, high: 200, length_scale: 80, unit: 'm'}
      course_offset_2: {low: -5, high: 5, length_scale: 2, unit: 'deg'}
      speed_factor_2: {low: 0.5, high: 1.5, length_scale: 0.2, unit: '-'}
      cpa_2: {low: -200, high: 200, length_scale: 80, unit: 'm'}
      course_offset_3: {low: -15, high: 15, length_scale: 6, unit: 'deg'}
      speed_factor_3: {low: 0.5, high: 1.5, length_scale: 0.2, unit: '-'}
      cpa_3: {low: -200, high: 200, length_scale: 80, unit: 'm'}
  - name: imazu_16
    scenario: imazu_16
    parameters:
      t_cpa: {low: 90, high: 240, length_scale: 30, unit: 's'}
      course_offset_1: {low: -15, high: 15, length_scale: 6, unit: 'deg'}
      speed_factor_1: {low: 0.5, high: 1.5, length_scale: 0.2, unit: '-'}
      cpa_1: {low: -200, high: 200, length_scale: 80, unit: 'm'}
      course_offset_2: {low: -15, high: 15, length_scale: 6, unit: 'deg'}
      speed_factor_2: {low: 0.5, high: 1.5, length_scale: 0.2, unit: '-'}
      cpa_2: {low: -200, high: 200, length_scale: 80, unit: 'm'}
      course_offset_3: {low: -15, high: 15, length_scale: 6, unit: 'deg'}
      speed_factor_3: {low: 0.5, high: 1.5, length_scale: 0.2, unit: '-'}
      cpa_3: {low: -200, high: 200, length_scale: 80, unit: 'm'}
  - name: imazu_18
    scenario: imazu_18
    parameters:
      t_cpa: {low: 90, high: 240, length_scale: 30, unit: 's'}
      course_offset_1: {low: -15, high: 15, length_scale: 6, unit: 'deg'}
      speed_factor_1: {low: 0.5, high: 1.5, length_scale: 0.2, unit: '-'}
      cpa_1: {low: -200, high: 200, length_scale: 80, unit: 'm'}
      course_offset_2: {low: -5, high: 5, length_scale: 2, unit: 'deg'}
      speed_factor_2: {low: 0.5, high: 1.5, length_scale: 0.2, unit: '-'}
      cpa_2: {low: -200, high: 200, length_scale: 80, unit: 'm'}
      course_offset_3: {low: -15, high: 15, length_scale: 6, unit: 'deg'}
      speed_factor_3: {low: 0.5, high: 1.5, length_scale: 0.2, unit: '-'}
      cpa_3: {low: -200, high: 200, length_scale: 80, unit: 'm'}
