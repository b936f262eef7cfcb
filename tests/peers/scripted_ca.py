"""Scripted collision-avoidance node for node tests: answers lock-step requests.

    python scripted_ca.py MODE [N]

MODE: ``hold``  answer every request with course 0.3 rad, speed 9 m/s;
      ``nan``   answer with a NaN course from the N-th request on;
      ``mute``  stop answering after N requests (the process stays alive);
      ``late_writer``  like ``hold``, but the first reply, and every later
                one, goes out through a writer of a new DDS participant,
                created for that first reply: it has discovered no reader
                yet, so that reply is lost (as the first reply of a node
                that has only just started can be).
Prints one JSON line per request answered: stamp, run_id. The simulator's
start-up probe is answered in every mode and neither counted nor printed.
"""
from __future__ import annotations

import json
import sys

import rclpy
from autosim_contract import PROBE_RUN_ID, SETPOINT, TOPIC_QOS, TRAFFIC
from autosim_msgs.msg import CourseSpeedSetpoint, TrafficState


def main() -> None:
    mode = sys.argv[1]
    limit = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    rclpy.init()
    node = rclpy.create_node("scripted_ca")
    pub = node.create_publisher(CourseSpeedSetpoint, SETPOINT, TOPIC_QOS[SETPOINT])
    answered = [0]
    late_writer = [mode == "late_writer"]

    def on_traffic(msg: TrafficState) -> None:
        nonlocal pub
        if not msg.setpoint_requested:
            return
        probe = msg.run_id == PROBE_RUN_ID  # the simulator's start-up probe: not counted
        if not probe and mode == "mute" and answered[0] >= limit:
            return
        course = float("nan") if not probe and mode == "nan" and answered[0] >= limit else 0.3
        reply = CourseSpeedSetpoint(run_id=msg.run_id, course=course, speed=9.0)
        reply.header = msg.header
        if late_writer[0]:
            late_writer[0] = False
            node.destroy_publisher(pub)
            context = rclpy.Context()
            rclpy.init(context=context)
            late = rclpy.create_node("scripted_ca_writer", context=context)
            pub = late.create_publisher(CourseSpeedSetpoint, SETPOINT, TOPIC_QOS[SETPOINT])
        pub.publish(reply)
        if probe:
            return
        answered[0] += 1
        print(json.dumps({"stamp": [msg.header.stamp.sec, msg.header.stamp.nanosec],
                          "run_id": msg.run_id}), flush=True)

    node.create_subscription(TrafficState, TRAFFIC, on_traffic, TOPIC_QOS[TRAFFIC])
    print("READY", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


if __name__ == "__main__":
    main()
