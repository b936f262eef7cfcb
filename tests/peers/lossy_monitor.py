"""The STL monitor node, losing one truth batch of one run (reliability tests).

    python -m lossy_monitor ORDINAL SAMPLE --ros-args -p requirements:=...

It is ``stl_monitor.monitor_node`` (same parameters), except that the
``sim/truth`` batch holding the sample with index SAMPLE of the ORDINAL-th
run it sees (1 = the first run_id, in order of arrival; the simulator's
start-up probe is no run) never reaches it, as if DDS had lost it. Prints
``{"dropped": run_id, "sample": SAMPLE}`` when it drops it.
"""
from __future__ import annotations

import json
import sys

import rclpy
from autosim_contract import PROBE_RUN_ID, spin_until_shutdown

from stl_monitor.monitor_node import MonitorNode


class LossyMonitorNode(MonitorNode):
    def __init__(self, ordinal: int, sample: int) -> None:
        super().__init__()
        self.lose = (ordinal, sample)
        self.ordinals: dict[str, int] = {}

    def on_truth(self, msg) -> None:
        if msg.run_id == PROBE_RUN_ID:  # the simulator's start-up probe is no run
            return
        ordinal = self.ordinals.setdefault(msg.run_id, len(self.ordinals) + 1)
        held = range(msg.first_sample_index, msg.first_sample_index + len(msg.stamps))
        if ordinal == self.lose[0] and self.lose[1] in held:
            print(json.dumps({"dropped": msg.run_id, "sample": self.lose[1]}), flush=True)
            return
        super().on_truth(msg)


def main() -> None:
    ordinal, sample = int(sys.argv[1]), int(sys.argv[2])
    rclpy.init(args=sys.argv[3:])
    node = LossyMonitorNode(ordinal, sample)
    spin_until_shutdown(node)


if __name__ == "__main__":
    main()
