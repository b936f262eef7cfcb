# Case 1 (paper/case1_radial.yaml) with the typical coastal perception: the same geometry,
# parameters and route, seen through the ship's sensors.
#
# Case 1 of Torben et al. (Fig. 9): an obstacle on a direct collision course.
#
# The own ship sails north from the origin; the collision point is
# C = (own_speed * T, 0) with T = time_to_collision, reached by both vessels
# at t = T if neither manoeuvres. The obstacle approaches C from the
# direction theta relative to own course: it sails on course 180 + theta and
# starts at C + obstacle_speed * T * (cos theta, sin theta). So theta = 0 is
# head-on, +90 a crossing from starboard (own ship gives way), and theta ->
# +-180 the same course as the own ship, where with equal speeds the start
# separation 2 U T cos(theta / 2) goes to zero: 417 m at +-160 deg with the
# defaults. That is the paper's reason for excluding |theta| > 160 deg, and it
# puts the Tam & Bucknall head-on/give-way boundary (relative heading
# 202.5 deg) at theta = 22.5 deg, where the paper reports its COLREG step.
#
# The route runs straight north to 2 * own_speed * duration, so the own ship
# never reaches its end and the mission requirement |e| <= 400 m measures
# only the deviation the CA system causes. The obstacle is a sister vessel
# by default (8.45 m x 2.71 m).
name: case1_radial_coastal
description: >-
  Case 1 (Fig. 9): obstacle on a direct collision course, approaching the
  collision point from direction theta relative to own course.

parameters:
  theta:
    unit: deg
    range: [-160, 160]
    default: 0
    description: >-
      direction the obstacle comes from, relative to own course (0 = head-on,
      positive = from starboard); obstacle course = 180 + theta
  own_speed:
    unit: m/s
    range: [1, 18]
    default: 10
    description: own ship's cruise speed along its route, also its initial speed
  obstacle_speed:
    unit: m/s
    range: [0, 20]
    default: 10
    description: obstacle's constant speed over ground
  time_to_collision:
    unit: s
    range: [30, 250]
    default: 120
    description: time at which both vessels reach the collision point if neither manoeuvres
  duration:
    unit: s
    range: [10, 3600]
    default: 300
    description: simulated time of the run
  obstacle_length:
    unit: m
    range: [1, 400]
    default: 8.45
    description: obstacle hull length, for contact detection
  obstacle_beam:
    unit: m
    range: [0.5, 70]
    default: 2.71
    description: obstacle hull beam, for contact detection

duration: duration

ownship:
  north: 0
  east: 0
  course: 0
  speed: own_speed
  route:
    waypoints: [[0, 0], [2 * own_speed * duration, 0]]
    cruise_speed: own_speed

targets:
  - id: obstacle_0
    length: obstacle_length
    beam: obstacle_beam
    initial:
      type: collision          # at the own ship's keep-course position at t = time
      time: time_to_collision
      approach_bearing: theta  # comes from theta relative to own course
      speed: obstacle_speed
    behaviour:
      type: constant_velocity

# The CA system perceives the world through the typical coastal sensors (AIS
# class A on the target, ARPA radar with clutter, GNSS/gyro/log noise, a Kalman
# tracker; docs/scenarios.md, "perception"), so every run of a point differs:
# the scenario is stochastic and each run needs its seed.
perception: {preset: typical_coastal}
