# The sign conventions of docs/scenarios.md, drawn by check_scenario.py.
name: conventions
description: Signed CPA distances, relative bearings and course changes.
duration: 200
ownship:
  course: 0
  speed: 10
  route: {waypoints: [[0, 0], [3000, 0]]}
targets:
  - id: cpa_plus_200              # head-on, passes on our starboard side
    initial: {type: collision, time: 100, course: 180, speed: 10, cpa: 200}
  - id: cpa_minus_150             # crossing from starboard, at the CPA on our port side
    initial: {type: collision, time: 100, course: 270, speed: 10, cpa: -150}
  - id: bearing_300_turns_port    # 1200 m on relative bearing 300, turns 60 deg to port
    initial: {type: relative, bearing: 300, range: 1200, course: 90, speed: 6}
    behaviour:
      type: scripted
      turn_rate: 3
      changes:
        - when: {at_time: 40}
          course_change: -60
