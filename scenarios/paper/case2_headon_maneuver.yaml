# Case 2 of Torben et al. (Fig. 14): a head-on start, and the obstacle turns.
#
# The own ship starts at the origin on course 000, the obstacle at
# (start_range, 0) on course 180, both on the same line. At the first
# integration step that starts with the centre-to-centre range below
# trigger_range the obstacle begins a course change of theta (negative = to
# port, breaking Rule 14), flown at obstacle_turn_rate, and then holds its
# new course. A range trigger makes the timing meaningful for every obstacle
# speed, including 0. With the defaults (2000 m start, 1000 m trigger, own
# 10 m/s) the turn starts 1000 m / (10 + U) s before the unmanoeuvred CPA.
name: case2_headon_maneuver
description: >-
  Case 2 (Fig. 14): head-on start; the obstacle changes course by theta when
  the range drops below trigger_range.

parameters:
  theta:
    unit: deg
    range: [-60, 60]
    default: 0
    description: obstacle's avoidance course change (negative = to port)
  obstacle_speed:
    unit: m/s
    range: [0, 20]
    default: 10
    description: obstacle's constant speed over ground
  own_speed:
    unit: m/s
    range: [1, 18]
    default: 10
    description: own ship's cruise speed along its route, also its initial speed
  start_range:
    unit: m
    range: [200, 20000]
    default: 2000
    description: initial separation, obstacle dead ahead
  trigger_range:
    unit: m
    range: [10, 20000]
    default: 1000
    description: >-
      range below which the obstacle starts its course change (>= start_range:
      it turns at once)
  obstacle_turn_rate:
    unit: deg/s
    range: [0.5, 20]
    default: 3
    description: obstacle's constant turn rate during its course change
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
      type: absolute
      north: start_range
      east: 0
      course: 180
      speed: obstacle_speed
    behaviour:
      type: scripted
      turn_rate: obstacle_turn_rate
      changes:
        - when: {range_below: trigger_range}
          course_change: theta
