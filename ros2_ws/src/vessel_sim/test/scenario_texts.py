"""A small valid scenario file shared by the scenario-file tests: two targets, a
collision-geometry one and a relative one, over two parameters (theta, speed)."""
import textwrap

TEMPLATE = textwrap.dedent("""\
    name: {name}
    parameters:
      theta: {unit: deg, range: [-90, 90], default: 0, description: course offset}
      speed: {unit: m/s, range: [1, 15], default: 8, description: target speed}
    duration: 200
    ownship:
      course: 0
      speed: 10
      route:
        waypoints: [[0, 0], [4000, 0]]
    targets:
      - id: a
        initial: {type: collision, time: 100, course: 180 + theta, speed: speed}
      - id: b
        initial:
          type: relative
          bearing: 45 + theta
          range: 1500
          course: 270
          speed: speed
    """)


def base_scenario(name: str) -> str:
    """The file text, named ``name``."""
    return TEMPLATE.replace("{name}", name)
