# Imazu (1987) situation 6, 2 target ships:
#   ts1: crossing from starboard at a fine angle, starting close (gives way)
#   ts2: crossing from starboard, own ship gives way
#
# Where the numbers come from (docs/scenarios.md, "The Imazu library", compares
# the sources in full):
#   A  KangHyoeun/DRL-otter-navigation, generate_imazu_scenarios.py (the table in
#      SCENARIOS.md); bearing/range from the own ship -> course:
#      085/1.0 NM -> 350; 068/4.6 NM -> 315
#   B  MarWaltz/TUD_RL, tud_rl/envs/_envs/MMG_Imazu.py (after Sawada et al. 2021),
#      courses 350 / 315; every ship back-traced to meet the own ship after 25 min
#   C  NTNU colav-simulator, scenarios/imazu_cases (metres; targets 10 m/s, the
#      overtaken ship 5 m/s; courses approximate A; not pure collision courses)
#   Chosen courses: ts1 350; ts2 315 (the own ship sails 000).
#
# Reading and scaling (the same in all 22 files): every target is on a collision
# course and all reach the own ship's keep-course position at the same time t_cpa
# (A's and B's robust reading). Own ship 10 m/s north from the origin; targets
# 10 m/s, the overtaken ship 7 m/s (A: 4.2 NM to the meeting point against the own
# ship's 6 NM). t_cpa = 150 s puts the meeting point 1500 m north: A's geometry
# shrunk by 1500 m / 6 NM, so bearings from the own ship stay as in A.
# At the defaults: ts1 085.0 deg / 261 m; ts2 067.5 deg / 1148 m.
name: imazu_06
description: >-
  Imazu situation 6 (2 target ships): crossing from starboard at a fine angle, starting
  close (gives way); crossing from starboard, own ship gives way.

parameters:
  t_cpa:
    unit: s
    range: [90, 240]
    default: 150
    description: when every target reaches its CPA with the keep-course own ship
  course_offset_1:
    unit: deg
    range: [-5, 5]
    default: 0
    description: ts1's course minus Imazu's 350 deg (positive = turned to starboard)
  speed_factor_1:
    unit: '-'
    range: [0.5, 1.5]
    default: 1
    description: ts1's speed as a multiple of its nominal 10 m/s
  cpa_1:
    unit: m
    range: [-200, 200]
    default: 0
    description: ts1's signed CPA distance (positive = on the own ship's starboard side)
  course_offset_2:
    unit: deg
    range: [-15, 15]
    default: 0
    description: ts2's course minus Imazu's 315 deg (positive = turned to starboard)
  speed_factor_2:
    unit: '-'
    range: [0.5, 1.5]
    default: 1
    description: ts2's speed as a multiple of its nominal 10 m/s
  cpa_2:
    unit: m
    range: [-200, 200]
    default: 0
    description: ts2's signed CPA distance (positive = on the own ship's starboard side)

duration: t_cpa + 150      # s: the encounter, then time to pass and return to the route
min_start_range: 50        # m
early_stop:
  opening_range: 1000       # m: stop once every target is past and this far away

ownship:
  north: 0
  east: 0
  course: 0
  speed: 10
  route:
    waypoints: [[0, 0], [20 * (t_cpa + 150), 0]]   # beyond reach: the route never ends

targets:
  - id: ts1                    # crossing from starboard at a fine angle, starting close (gives way)
    initial:
      type: collision
      time: t_cpa
      course: 350 + course_offset_1
      speed: 10 * speed_factor_1
      cpa: cpa_1
  - id: ts2                    # crossing from starboard, own ship gives way
    initial:
      type: collision
      time: t_cpa
      course: 315 + course_offset_2
      speed: 10 * speed_factor_2
      cpa: cpa_2
