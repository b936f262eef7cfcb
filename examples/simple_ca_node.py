#!/usr/bin/env python3
"""A minimal third-party collision-avoidance node for AutoSim, in plain rclpy.

It needs nothing from AutoSim but the ``autosim_msgs`` interface package
and honours the lock-step contract of ``docs/interface.md``: for every
``sim/traffic`` sample with ``setpoint_requested`` it publishes one
``ca/setpoint`` carrying the same stamp.

Its policy is deliberately simple, so that a campaign finds its limits:
steer towards the route by line of sight, and while any obstacle is on a
near collision course (closest point of approach within ``DCPA_LIMIT``
metres and ``TCPA_LIMIT`` seconds ahead) turn ``EVASION`` radians to
starboard of the route course. Frames as in the contract: NED, course
clockwise from north in radians, SI units.

Run it in the domain the bench prints for ``--ca external``::

    export ROS_DOMAIN_ID=<id> ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
    python3 examples/simple_ca_node.py

and with ``--workers N`` once per worker namespace (its names are relative,
so the ``__ns`` remap moves them all)::

    python3 examples/simple_ca_node.py --ros-args -r __ns:=/w0
    python3 examples/simple_ca_node.py --ros-args -r __ns:=/w1
"""
import math

import rclpy
from autosim_msgs.msg import CourseSpeedSetpoint, Route, TrafficState
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy

STREAM = QoSProfile(history=QoSHistoryPolicy.KEEP_ALL, reliability=QoSReliabilityPolicy.RELIABLE,
                    durability=QoSDurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=1,
                     reliability=QoSReliabilityPolicy.RELIABLE,
                     durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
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


class SimpleCA(Node):
    def __init__(self):
        super().__init__("simple_ca")
        self.route = None
        self.waiting = None
        self.pub = self.create_publisher(CourseSpeedSetpoint, "ca/setpoint", STREAM)
        self.create_subscription(Route, "mission/route", self.on_route, LATCHED)
        self.create_subscription(TrafficState, "sim/traffic", self.on_traffic, STREAM)

    def on_route(self, msg):
        self.route = msg
        if self.waiting is not None and self.waiting.run_id == msg.run_id:
            self.answer(self.waiting)
        self.waiting = None

    def on_traffic(self, msg):
        if not msg.setpoint_requested:
            return
        if self.route is None or self.route.run_id != msg.run_id:
            self.waiting = msg  # the route of a new run is on its way
            return
        self.answer(msg)

    def answer(self, msg):
        own = msg.ownship
        n0, e0 = self.route.waypoints_north[0], self.route.waypoints_east[0]
        n1, e1 = self.route.waypoints_north[-1], self.route.waypoints_east[-1]
        path = math.atan2(e1 - e0, n1 - n0)
        cross = -(own.north - n0) * math.sin(path) + (own.east - e0) * math.cos(path)
        course = path - math.atan2(cross, LOOKAHEAD)
        threats = [cpa(own, obs) for obs in msg.obstacles]
        if any(d < DCPA_LIMIT and 0.0 <= t < TCPA_LIMIT for d, t in threats):
            course = path + EVASION
        reply = CourseSpeedSetpoint(run_id=msg.run_id, course=course,
                                    speed=self.route.cruise_speed)
        reply.header = msg.header  # the lock-step key: the request's exact stamp
        self.pub.publish(reply)


def main():
    rclpy.init()  # reads --ros-args (e.g. -r __ns:=/w0) from the command line
    node = SimpleCA()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
