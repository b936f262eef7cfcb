# Worked example of docs/scenarios.md: a slow fishing boat crossing from
# starboard that slows further when it notices us, and a fast boat overtaking
# us on our port side.
name: my_crossing
description: >-
  A fishing boat crosses from starboard (own ship gives way) and slows down at
  TCPA 60 s; a fast boat overtakes the own ship on its port side.

parameters:
  crossing_angle:
    unit: deg
    range: [30, 150]
    default: 90
    description: fishing boat's course relative to ours, measured to port (90 = square crossing)
  fishing_speed:
    unit: m/s
    range: [2, 8]
    default: 5
    description: fishing boat's speed before it slows down
  overtaker_cpa:
    unit: m
    range: [-300, -40]
    default: -120
    description: where the fast boat passes us (negative = on our port side)

derived:
  t_meet: 120                     # s: the fishing boat would hit us then

duration: t_meet + 120
min_start_range: 100
early_stop: {opening_range: 1500}

ownship:
  course: 0
  speed: 10
  route:
    waypoints: [[0, 0], [3000, 0], [3000, 2000]]

targets:
  - id: fishing
    length: 15
    beam: 5
    initial:
      type: collision             # on a collision course with our keep-course track
      time: t_meet
      relative_course: -crossing_angle
      speed: fishing_speed
    behaviour:
      type: scripted
      acceleration: 0.2
      changes:
        - when: {tcpa_below: 60}
          speed: fishing_speed / 2
  - id: overtaker
    initial:
      type: collision
      time: 90
      relative_course: 10         # nearly our course, a little to starboard
      speed: 18
      cpa: overtaker_cpa
