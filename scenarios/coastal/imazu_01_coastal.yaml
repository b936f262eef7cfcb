# Imazu situation 1 (imazu/imazu_01.yaml) with the typical coastal perception: the same geometry,
# parameters and route, seen through the ship's sensors.
#
# Imazu (1987) situation 1, 1 target ship:
#   ts1: head-on
#
# Where the numbers come from (docs/scenarios.md, "The Imazu library", compares
# the sources in full):
#   A  KangHyoeun/DRL-otter-navigation, generate_imazu_scenarios.py (the table in
#      SCENARIOS.md); bearing/range from the own ship -> course:
#      000/12.0 NM -> 180
#   B  MarWaltz/TUD_RL, tud_rl/envs/_envs/MMG_Imazu.py (after Sawada et al. 2021),
#      courses 180; every ship back-traced to meet the own ship after 25 min
#   C  NTNU colav-simulator, scenarios/imazu_cases (metres; targets 10 m/s, the
#      overtaken ship 5 m/s; courses approximate A; not pure collision courses)
#   Chosen courses: ts1 180 (the own ship sails 000).
#
# Reading and scaling (the same in all 22 files): every target is on a collision
# course and all reach the own ship's keep-course position at the same time t_cpa
# (A's and B's robust reading). Own ship 10 m/s north from the origin; targets
# 10 m/s, the overtaken ship 7 m/s (A: 4.2 NM to the meeting point against the own
# ship's 6 NM). t_cpa = 150 s puts the meeting point 1500 m north: A's geometry
# shrunk by 1500 m / 6 NM, so bearings from the own ship stay as in A.
# At the defaults: ts1 000.0 deg / 3000 m.
name: imazu_01_coastal
description: >-
  Imazu situation 1 (1 target ship): head-on.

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

# The CA system perceives the world through the typical coastal sensors (AIS
# class A on the target, ARPA radar with clutter, GNSS/gyro/log noise, a Kalman
# tracker; docs/scenarios.md, "perception"), so every run of a point differs:
# the scenario is stochastic and each run needs its seed.
perception: {preset: typical_coastal}
