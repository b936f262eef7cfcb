"""A BC-MPC CA node that misbehaves on chosen runs, for reliability tests.

    python faulty_ca.py FAULTS_JSON [--plain-localhost]

It is the built-in ``bcmpc_ca`` node (same planner, so every answer it
does not spoil is bit-identical to the built-in node's), run under the name
``faulty_ca``, with some replies spoiled. FAULTS_JSON maps the ordinal of a
run (1 = the first run_id this node sees, in order of arrival; the
simulator's start-up probe is answered and not counted) to a fault
``{"kind": KIND, "request": K}`` that spoils the K-th setpoint request of
that run (1-based) and, for ``mute``, every later one of the run:

- ``nan_course``   course = NaN
- ``inf_speed``    speed = +inf
- ``absurd_speed`` speed = 1e6 m/s
- ``wrong_stamp``  the stamp is 1 ns off (the simulator waits for the right one)
- ``mute``         no reply at all (the process stays alive)
- ``fallback``     the planner "fails": the reply is the planner's own safe
                   fallback (hold course, reduce speed), flagged ``fallback = true``
                   as the built-in node flags a real planner failure
- ``late_probe``   the reply is proper, but the node first publishes a Route
                   and a TrafficState of run ``autosim/probe``, then the run's
                   Route again, as a start-up probe and the run's route that
                   follows it appear to a reader that gets them late

A retried run has a new run_id, hence a new ordinal, and is answered
properly unless FAULTS_JSON names it too. Prints one JSON line per spoiled
reply: ``{"fault": KIND, "run_id", "ordinal", "request"}``.

``--plain-localhost`` runs the node as the interface doc tells a user to:
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and Fast DDS's default
transports (no AutoSim XML profile), to prove such a node meets the bench.
"""
from __future__ import annotations

import argparse
import json
import math
import os


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("faults")
    parser.add_argument("--plain-localhost", action="store_true")
    args = parser.parse_args()
    if args.plain_localhost:
        # Read by rcl and Fast DDS when the context is created, below.
        os.environ.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    faults = {int(ordinal): fault for ordinal, fault in json.loads(args.faults).items()}

    import rclpy
    from autosim_contract import PROBE_RUN_ID, ROUTE, TOPIC_QOS, TRAFFIC, spin_until_shutdown
    
    from autosim_msgs.msg import Route, TrafficState
    from bcmpc_ca.ca_node import CANode
    from bcmpc_ca.core.planner import safe_fallback

    class FaultyCANode(CANode):
        def __init__(self) -> None:
            super().__init__()
            self.ordinals: dict[str, int] = {}
            self.requests: dict[str, int] = {}
            self.replies = self.setpoint_pub
            self.setpoint_pub = self  # CANode.answer publishes through us
            self.request = None
            self.probe_route = self.create_publisher(Route, ROUTE, TOPIC_QOS[ROUTE])
            self.probe_traffic = self.create_publisher(TrafficState, TRAFFIC, TOPIC_QOS[TRAFFIC])

        def answer(self, msg) -> None:
            self.request = msg  # the TrafficState the reply being published answers
            super().answer(msg)

        def publish(self, reply) -> None:
            run_id = reply.run_id
            if run_id == PROBE_RUN_ID:  # the simulator's start-up probe is no run
                self.replies.publish(reply)
                return
            ordinal = self.ordinals.setdefault(run_id, len(self.ordinals) + 1)
            self.requests[run_id] = request = self.requests.get(run_id, 0) + 1
            fault = faults.get(ordinal)
            kind = fault["kind"] if fault and request >= fault["request"] else None
            if kind not in (None, "mute") and request > fault["request"]:
                kind = None  # a value fault spoils one reply; the run ends there anyway
            if kind is not None:
                print(json.dumps({"fault": kind, "run_id": run_id, "ordinal": ordinal,
                                  "request": request}), flush=True)
            if kind == "mute":
                return
            if kind == "nan_course":
                reply.course = math.nan
            elif kind == "inf_speed":
                reply.speed = math.inf
            elif kind == "absurd_speed":
                reply.speed = 1e6
            elif kind == "fallback":
                decision = safe_fallback(self.request.ownship, "scripted planner failure")
                reply.course, reply.speed = decision.course, decision.speed
                reply.fallback, reply.detail = True, decision.detail
            elif kind == "late_probe":
                self.probe_route.publish(Route(run_id=PROBE_RUN_ID, cruise_speed=5.0))
                self.probe_traffic.publish(TrafficState(header=reply.header, run_id=PROBE_RUN_ID))
                self.probe_route.publish(self.route)  # our own planner follows the run again
            elif kind == "wrong_stamp":
                reply.header.stamp.nanosec = (reply.header.stamp.nanosec + 1) % 1_000_000_000
            self.replies.publish(reply)

    rclpy.init(args=["--ros-args", "-r", "__node:=faulty_ca"])
    node = FaultyCANode()
    print("READY", flush=True)
    spin_until_shutdown(node)


if __name__ == "__main__":
    main()
