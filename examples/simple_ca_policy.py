"""The policy of the example CA nodes: line of sight to the route, evade to starboard.

Pure Python, no DDS: ``simple_ca_node.py`` (rclpy) and
``cyclonedds_ca_node.py`` (Cyclone DDS, no ROS 2) both answer with
:func:`setpoint_course`, and :func:`policy` is it as a policy in Python for
the bench itself (``--ca python:examples/simple_ca_policy.py:policy``,
docs/interface.md). Deliberately simple, so that a campaign finds its limits:
steer towards the route by line of sight, and while any obstacle is on a
near collision course (closest point of approach within ``DCPA_LIMIT``
metres and ``TCPA_LIMIT`` seconds ahead) turn ``EVASION`` radians to
starboard of the route course. Frames as in docs/interface.md: NED, course
clockwise from north in radians, SI units. Vessels are anything with
``north``, ``east``, ``course`` and ``speed``.
"""
import math

LOOKAHEAD = 500.0            # LOS lookahead distance [m]
DCPA_LIMIT = 150.0           # act when the closest approach is nearer than this [m]
TCPA_LIMIT = 90.0            # ... and less than this many seconds ahead [s]
EVASION = math.radians(60)   # course offset to starboard while evading [rad]


def cpa(own, obs):
    """Distance [m] and time [s] to the closest point of approach (constant velocity)."""
    dn, de = obs.north - own.north, obs.east - own.east
    vn = obs.speed * math.cos(obs.course) - own.speed * math.cos(own.course)
    ve = obs.speed * math.sin(obs.course) - own.speed * math.sin(own.course)
    v2 = vn * vn + ve * ve
    if v2 < 1e-9:
        return math.hypot(dn, de), math.inf
    t = -(dn * vn + de * ve) / v2
    return math.hypot(dn + vn * t, de + ve * t), t


def setpoint_course(own, obstacles, waypoints_north, waypoints_east):
    """The course [rad] to command: along the route's first-to-last leg, or evading."""
    n0, e0 = waypoints_north[0], waypoints_east[0]
    n1, e1 = waypoints_north[-1], waypoints_east[-1]
    path = math.atan2(e1 - e0, n1 - n0)
    cross = -(own.north - n0) * math.sin(path) + (own.east - e0) * math.cos(path)
    if any(d < DCPA_LIMIT and 0.0 <= t < TCPA_LIMIT for d, t in (cpa(own, o) for o in obstacles)):
        return path + EVASION
    return path - math.atan2(cross, LOOKAHEAD)


def policy(decision):
    """The policy in Python (docs/interface.md): (course [rad], speed [m/s]) at a decision."""
    route = decision.route
    course = setpoint_course(decision.ownship, decision.obstacles, route.waypoints_north,
                             route.waypoints_east)
    return course, route.cruise_speed
