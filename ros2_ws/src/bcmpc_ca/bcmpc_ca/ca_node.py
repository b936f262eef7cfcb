"""bcmpc_ca node: answers every lock-step request with a BC-MPC setpoint.

Subscribes to ``sim/traffic`` and ``mission/route``; for every
TrafficState with ``setpoint_requested`` (autosim_msgs 2.0: every one the
simulator sends, one per decision) it runs the planner (``bcmpc_ca.core``)
on what the message holds and publishes ``ca/setpoint`` with the request's
exact stamp. With a scenario's perception that is the measured own ship and
the tracks, never the truth (docs/interface.md), and the number of tracks
may change from one decision to the next; the planner takes each request's
obstacles as they come, with the request's stamp as the decision's time (the
variants that read a track against its previous fix need it and the track ids). A new ``run_id`` on the route resets the planner's memory; a request
that overtakes its run's route (they travel on different topics) waits for
it, so the answer never depends on delivery order. A planner
failure is logged and answered with the planner's safe fallback (hold
course, reduce speed), flagged ``fallback = true``: a silent node would be
a CA timeout.

Parameter ``variant`` (string, default ``""``: the real planner) selects a
flawed variant of ``bcmpc_ca.core.variants``; an unknown one stops the node
with exit status 2 and the list of known variants.
"""
from __future__ import annotations

import sys

import rclpy
from autosim_contract import ROUTE, SETPOINT, TOPIC_QOS, TRAFFIC, spin_until_shutdown
from autosim_msgs.msg import CourseSpeedSetpoint, Route, TrafficState
from autosim_time import seconds, stamp_nanoseconds
from rclpy.node import Node

from bcmpc_ca.core.variants import UNFLAWED, VARIANTS, UnknownVariantError, make_planner


class CANode(Node):
    def __init__(self) -> None:
        super().__init__("bcmpc_ca")
        variant = self.declare_parameter("variant", UNFLAWED).value
        self.planner = make_planner(variant)
        if variant != UNFLAWED:
            self.get_logger().info(f"flawed variant {variant!r}: {VARIANTS[variant].flaw}")
        self.route: Route | None = None
        self.waiting: TrafficState | None = None  # request that arrived before its route
        self.setpoint_pub = self.create_publisher(CourseSpeedSetpoint, SETPOINT,
                                                  TOPIC_QOS[SETPOINT])
        self.create_subscription(Route, ROUTE, self.on_route, TOPIC_QOS[ROUTE])
        self.create_subscription(TrafficState, TRAFFIC, self.on_traffic, TOPIC_QOS[TRAFFIC])

    def on_route(self, msg: Route) -> None:
        if self.route is None or msg.run_id != self.route.run_id:
            self.planner.reset()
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
        decision = self.planner.plan_or_fallback(
            msg.ownship, msg.obstacles, self.route.waypoints_north,
            self.route.waypoints_east, self.route.cruise_speed,
            t=seconds(stamp_nanoseconds(msg.header.stamp.sec, msg.header.stamp.nanosec)))
        if decision.fallback:
            self.get_logger().error(f"run {msg.run_id} t={msg.header.stamp.sec}: "
                                    f"{decision.detail}")
        reply = CourseSpeedSetpoint(run_id=msg.run_id, course=decision.course,
                                    speed=decision.speed, fallback=decision.fallback,
                                    detail=decision.detail if decision.fallback else "")
        reply.header = msg.header
        self.setpoint_pub.publish(reply)


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    try:
        node = CANode()
    except UnknownVariantError as error:
        print(f"bcmpc_ca: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        sys.exit(2)
    spin_until_shutdown(node)


if __name__ == "__main__":
    main()
