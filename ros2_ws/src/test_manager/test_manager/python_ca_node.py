"""python_ca node: the generic CA node that answers every lock-step request with a policy in Python.

What ``--ca python:MODULE:FUNCTION`` starts over DDS in each worker graph
(parameter ``policy``, the CA choice). For every ``sim/traffic`` request it
calls the policy on the request and its run's route, turned into the same
``PolicyInput`` the direct backend gives it (``orchestration/python_ca.py``),
and publishes ``ca/setpoint`` with the request's exact stamp. A request
that overtakes its run's route waits for it, as in the BC-MPC node. A
policy that raises or returns no (course, speed) is answered with a NaN
setpoint whose ``detail`` says why: the run ends invalid
(``REASON_INVALID_SETPOINT``), as on the direct backend. A policy that
cannot be loaded stops the node with exit status 2 and the one-line reason.
"""
from __future__ import annotations

import sys

import rclpy
from autosim_contract import ROUTE, SETPOINT, TOPIC_QOS, TRAFFIC, spin_until_shutdown
from autosim_msgs.msg import CourseSpeedSetpoint, Route, TrafficState
from autosim_time import stamp_nanoseconds
from rclpy.node import Node

from test_manager.orchestration.ca import CAChoiceError, policy
from test_manager.orchestration.python_ca import policy_input


class PythonCANode(Node):
    def __init__(self) -> None:
        super().__init__("python_ca")
        self.policy = policy(self.declare_parameter("policy", "").value)
        self.route: Route | None = None
        self.waiting: TrafficState | None = None  # request that arrived before its route
        self.setpoint_pub = self.create_publisher(CourseSpeedSetpoint, SETPOINT,
                                                  TOPIC_QOS[SETPOINT])
        self.create_subscription(Route, ROUTE, self.on_route, TOPIC_QOS[ROUTE])
        self.create_subscription(TrafficState, TRAFFIC, self.on_traffic, TOPIC_QOS[TRAFFIC])

    def on_route(self, msg: Route) -> None:
        self.route = msg
        if self.waiting is not None and self.waiting.run_id == msg.run_id:
            self.answer(self.waiting)
        self.waiting = None

    def on_traffic(self, msg: TrafficState) -> None:
        if not msg.setpoint_requested:
            return
        if self.route is None or self.route.run_id != msg.run_id:
            self.waiting = msg
            return
        self.answer(msg)

    def answer(self, msg: TrafficState) -> None:
        stamp = msg.header.stamp
        answer = self.policy.answer(policy_input(
            msg.run_id, stamp_nanoseconds(stamp.sec, stamp.nanosec), msg.sample_index, msg.ownship,
            msg.obstacles, self.route))
        if answer.detail:
            self.get_logger().error(f"run {msg.run_id} sample {msg.sample_index}: "
                                    f"{answer.detail}")
        reply = CourseSpeedSetpoint(run_id=msg.run_id, course=answer.course,
                                    speed=answer.speed, detail=answer.detail)
        reply.header = msg.header  # the lock-step key: the request's exact stamp
        self.setpoint_pub.publish(reply)


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    try:
        node = PythonCANode()
    except CAChoiceError as error:
        print(f"python_ca: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        sys.exit(2)
    spin_until_shutdown(node)


if __name__ == "__main__":
    main()
