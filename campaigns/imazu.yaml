# The Imazu library campaign: all 22 standard encounters (docs/scenarios.md, "The
# Imazu library"), each verified in the neighbourhood of its nominal geometry:
# target ship 1's course offset x its speed factor (every point stays on a
# collision course: all targets still meet the own ship at t_cpa), the other
# targets and t_cpa at their nominal values. Shared mode, the three requirements,
# the paper's Table-4 GP settings. Grids: course offsets in steps of 2.5 deg
# (1 deg where the file allows only +-5 deg), speed factors in steps of 0.1;
# GP length scales one fifth of each swept range. Results: docs/RESULTS.md.
#   python3 scripts/run_campaign.py --campaign campaigns/imazu.yaml
campaign: imazu
mode: shared
seed: 1
budget: 50               # simulations per situation at most
requirements: [safety, mission, colreg]
cases:
  - name: imazu_01
    scenario: imazu_01
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_02
    scenario: imazu_02
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_03
    scenario: imazu_03
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.3, step: 0.1, length_scale: 0.16, unit: '-'}
  - name: imazu_04
    scenario: imazu_04
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_05
    scenario: imazu_05
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_06
    scenario: imazu_06
    parameters:
      course_offset_1: {low: -5, high: 5, step: 1, length_scale: 2, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_07
    scenario: imazu_07
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.3, step: 0.1, length_scale: 0.16, unit: '-'}
  - name: imazu_08
    scenario: imazu_08
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_09
    scenario: imazu_09
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_10
    scenario: imazu_10
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_11
    scenario: imazu_11
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_12
    scenario: imazu_12
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_13
    scenario: imazu_13
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_14
    scenario: imazu_14
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_15
    scenario: imazu_15
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.3, step: 0.1, length_scale: 0.16, unit: '-'}
  - name: imazu_16
    scenario: imazu_16
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_17
    scenario: imazu_17
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.3, step: 0.1, length_scale: 0.16, unit: '-'}
  - name: imazu_18
    scenario: imazu_18
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_19
    scenario: imazu_19
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_20
    scenario: imazu_20
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.3, step: 0.1, length_scale: 0.16, unit: '-'}
  - name: imazu_21
    scenario: imazu_21
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.5, step: 0.1, length_scale: 0.2, unit: '-'}
  - name: imazu_22
    scenario: imazu_22
    parameters:
      course_offset_1: {low: -15, high: 15, step: 2.5, length_scale: 6, unit: deg}
      speed_factor_1: {low: 0.5, high: 1.3, step: 0.1, length_scale: 0.16, unit: '-'}
