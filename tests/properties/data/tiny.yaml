# The property suite's cheapest scenario: a head-on meeting simulated for 20 s, so a
# command line that the suite's argv generator gets accepted runs in a fraction of a second.
name: tiny
description: >-
  A head-on target 400 m ahead; 20 s of simulation.

parameters:
  course:
    unit: deg
    range: [170, 190]
    default: 180
    description: the target's course
  speed:
    unit: m/s
    range: [5, 10]
    default: 8
    description: the target's speed

duration: 20             # s
min_start_range: 50      # m

ownship:
  north: 0
  east: 0
  course: 0
  speed: 10
  route:
    waypoints: [[0, 0], [2000, 0]]

targets:
  - id: ts1
    initial:
      type: absolute
      north: 400
      east: 0
      course: course
      speed: speed
