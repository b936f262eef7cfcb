#!/usr/bin/env python3
"""A minimal third-party collision-avoidance node for AutoSim, in plain rclpy.

It needs nothing from AutoSim but the ``autosim_msgs`` interface package
and honours the lock-step contract of ``docs/interface.md``: for every
``sim/traffic`` sample with ``setpoint_requested`` it publishes one
``ca/setpoint`` carrying the same stamp, and it ignores the others. Written
against the 1.x contract (which sent every sample), it works unchanged
with 2.0 (which sends the requested ones only), and under a scenario's
perception, where the obstacles are tracks whose number may change.

Its policy (``simple_ca_policy.py``) is deliberately simple, so that a
campaign finds its limits.

Run it in the domain the bench prints for ``--ca external``::

    export ROS_DOMAIN_ID=<id> ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
    python3 examples/simple_ca_node.py

and with ``--workers N`` once per worker namespace (its names are relative,
so the ``__ns`` remap moves them all)::

    python3 examples/simple_ca_node.py --ros-args -r __ns:=/w0
    python3 examples/simple_ca_node.py --ros-args -r __ns:=/w1
"""
import rclpy
from autosim_msgs.msg import CourseSpeedSetpoint, Route, TrafficState
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy
from simple_ca_policy import setpoint_course

STREAM = QoSProfile(history=QoSHistoryPolicy.KEEP_ALL, reliability=QoSReliabilityPolicy.RELIABLE,
                    durability=QoSDurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=1,
                     reliability=QoSReliabilityPolicy.RELIABLE,
                     durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)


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
        course = setpoint_course(msg.ownship, msg.obstacles, self.route.waypoints_north,
                                 self.route.waypoints_east)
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
