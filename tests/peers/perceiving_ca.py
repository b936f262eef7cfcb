"""The built-in BC-MPC CA node, printing every input it receives (perception e2e tests).

    python perceiving_ca.py

It is ``bcmpc_ca.ca_node`` (same planner: its setpoints are the built-in
node's), under the name ``perceiving_ca``, that also subscribes to
``sim/perception`` and prints one JSON line per message it receives:
``{"kind": "traffic", ...}`` for every ``sim/traffic`` (run_id,
sample_index, setpoint_requested, ownship, obstacles: the VesselState
fields) and ``{"kind": "perception", ...}`` for every ``sim/perception``
(run_id, sample_index, ownship, heading, tracks with source and
covariance, the number of AIS reports and radar scans). The simulator's
start-up probe is answered and not printed.
"""
from __future__ import annotations

import json

import rclpy
from autosim_contract import PERCEPTION, PROBE_RUN_ID, TOPIC_QOS, spin_until_shutdown
from autosim_msgs.msg import PerceivedTraffic
from bcmpc_ca.ca_node import CANode

FIELDS = ("id", "north", "east", "course", "speed", "yaw_rate", "length", "beam")


def vessel(msg) -> dict:
    return {f: getattr(msg, f) for f in FIELDS}


class PerceivingCANode(CANode):
    def __init__(self) -> None:
        super().__init__()
        self.create_subscription(PerceivedTraffic, PERCEPTION, self.on_perception,
                                 TOPIC_QOS[PERCEPTION])

    def on_traffic(self, msg) -> None:
        if msg.run_id != PROBE_RUN_ID:
            print(json.dumps({"kind": "traffic", "run_id": msg.run_id,
                              "sample_index": msg.sample_index,
                              "requested": msg.setpoint_requested, "ownship": vessel(msg.ownship),
                              "obstacles": [vessel(o) for o in msg.obstacles]}), flush=True)
        super().on_traffic(msg)

    def on_perception(self, msg) -> None:
        print(json.dumps({"kind": "perception", "run_id": msg.run_id,
                          "sample_index": msg.sample_index, "ownship": vessel(msg.ownship),
                          "heading": msg.ownship_heading,
                          "tracks": [{"id": t.id, "source": t.source, "north": t.north,
                                      "east": t.east, "course": t.course, "speed": t.speed,
                                      "covariance": list(t.covariance)} for t in msg.tracks],
                          "ais_reports": len(msg.ais_reports),
                          "radar_scans": len(msg.radar_scans)}), flush=True)


def main() -> None:
    rclpy.init(args=["--ros-args", "-r", "__node:=perceiving_ca"])
    node = PerceivingCANode()
    print("READY", flush=True)
    spin_until_shutdown(node)


if __name__ == "__main__":
    main()
