# Imazu (1987) situation 5, 2 target ships:
#   ts1: head-on
#   ts2: crossing from starboard, own ship gives way
#
# Where the numbers come from (docs/scenarios.md, "The Imazu library", compares
# the sources in full):
#   A  KangHyoeun/DRL-otter-navigation, generate_imazu_scenarios.py (the table in
#      SCENARIOS.md); bearing/range from the own ship -> course:
#      000/12.0 NM -> 180; 045/8.5 NM -> 270
#   B  MarWaltz/TUD_RL, tud_rl/envs/_envs/MMG_Imazu.py (after Sawada et al. 2021),
#      courses 180 / 270; every ship back-traced to meet the own ship after 25 min
#   C  NTNU colav-simulator, scenarios/imazu_cases (metres; targets 10 m/s, the
#      overtaken ship 5 m/s; courses approximate A; not pure collision courses)
#   Chosen courses: ts1 180; ts2 270 (the own ship sails 000).
#
# Reading and scaling (the same in all 22 files): every target is on a collision
# course and all reach the own ship's keep-course position at the same time t_cpa
# (A's and B's robust reading). Own ship 10 m/s north from the origin; targets
# 10 m/s, the overtaken ship 7 m/s (A: 4.2 NM to the meeting point against the own
# ship's 6 NM). t_cpa = 150 s puts the meeting point 1500 m north: A's geometry
# shrunk by 1500 m / 6 NM, so bearings from the own ship stay as in A.
# At the defaults: ts1 000.0 deg / 3000 m; ts2 045.0 deg / 2121 m.
name: imazu_05
description: >-
  Imazu situation 5 (2 target ships): head-on; crossing from starboard, own ship gives
  way.

parameters:
  t_cpa:
    unit: s
    range: [90, 240]
    default: 150
    description: when every target reaches its CPA with the keep-course own ship
  course_offset_1:
    unit: deg
    range: [-15, 15]
    default: 0
    description: ts1's course minus Imazu's 180 deg (positive = turned to starboard)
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
    description: ts2's course minus Imazu's 270 deg (positive = turned to starboard)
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
  - id: ts1                    # head-on
    initial:
      type: collision
      time: t_cpa
      course: 180 + course_offset_1
      speed: 10 * speed_factor_1
      cpa: cpa_1
  - id: ts2                    # crossing from starboard, own ship gives way
    initial:
      type: collision
      time: t_cpa
      course: 270 + course_offset_2
      speed: 10 * speed_factor_2
      cpa: cpa_2
