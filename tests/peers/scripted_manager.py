"""Scripted stand-in for the test manager and the monitor, for node tests.

    python scripted_manager.py RUNS_JSON

Serves ``test_manager/next_run`` with the runs in RUNS_JSON (a list of
{"run_id", "scenario", "parameters": {name: value}}, optionally "source":
the scenario text, and "seed": the run seed), then DONE. Subscribes to
``sim/traffic``, ``sim/truth`` and ``sim/run_event`` and prints one JSON
line per traffic message, per sample of a truth batch and per event
("traffic" lines carry run_id, sample_index, stamp, the own ship's north,
east, course and speed, and the setpoint_requested flag; the simulator's
start-up probe prints "probe" lines of the same fields; "truth" lines the
same per sample, with the batch's first_sample_index; "event" lines the
RunEvent fields). Exits after the last END, or after 120 s with "TIMEOUT".
"""
from __future__ import annotations

import json
import sys
import time

import rclpy
from autosim_contract import NEXT_RUN, PROBE_RUN_ID, RUN_EVENT, TOPIC_QOS, TRAFFIC, TRUTH
from autosim_msgs.msg import RunEvent, TrafficState, TruthBatch
from autosim_msgs.srv import NextRun
from rclpy.executors import SingleThreadedExecutor


def main() -> None:
    runs = json.loads(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node("scripted_manager")
    queue = list(runs)
    ended: list[str] = []

    def next_run(_request, response):
        if queue:
            run = queue.pop(0)
            response.action = NextRun.Response.RUN
            response.run_id = run["run_id"]
            response.case_name = "test"
            response.scenario = run["scenario"]
            response.parameter_names = list(run["parameters"])
            response.parameter_values = [float(v) for v in run["parameters"].values()]
            response.scenario_source = run.get("source", "")
            if "seed" in run:
                response.seeded, response.seed = True, run["seed"]
        else:
            response.action = NextRun.Response.DONE
        return response

    def on_traffic(msg: TrafficState) -> None:
        kind = "probe" if msg.run_id == PROBE_RUN_ID else "traffic"
        print(json.dumps({"kind": kind, "run_id": msg.run_id,
                          "sample_index": msg.sample_index,
                          "stamp": [msg.header.stamp.sec, msg.header.stamp.nanosec],
                          "north": msg.ownship.north, "east": msg.ownship.east,
                          "course": msg.ownship.course, "speed": msg.ownship.speed,
                          "requested": msg.setpoint_requested}), flush=True)

    def on_truth(msg: TruthBatch) -> None:
        vessels = len(msg.vessel_ids)
        for row, stamp in enumerate(msg.stamps):
            own = msg.states[row * vessels * 5:row * vessels * 5 + 4]
            print(json.dumps({"kind": "truth", "run_id": msg.run_id,
                              "sample_index": msg.first_sample_index + row,
                              "first_sample_index": msg.first_sample_index,
                              "stamp": [stamp.sec, stamp.nanosec], "north": own[0],
                              "east": own[1], "course": own[2], "speed": own[3]}), flush=True)

    def on_event(msg: RunEvent) -> None:
        print(json.dumps({"kind": "event", "event": msg.event, "run_id": msg.run_id,
                          "end_reason": msg.end_reason, "detail": msg.detail,
                          "sample_count": msg.sample_count}), flush=True)
        if msg.event == RunEvent.END:
            ended.append(msg.run_id)

    node.create_service(NextRun, NEXT_RUN, next_run)
    node.create_subscription(TrafficState, TRAFFIC, on_traffic, TOPIC_QOS[TRAFFIC])
    node.create_subscription(TruthBatch, TRUTH, on_truth, TOPIC_QOS[TRUTH])
    node.create_subscription(RunEvent, RUN_EVENT, on_event, TOPIC_QOS[RUN_EVENT])
    print("READY", flush=True)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    deadline = time.monotonic() + 120
    while len(ended) < len(runs):
        if time.monotonic() > deadline:
            print("TIMEOUT", flush=True)
            sys.exit(3)
        executor.spin_once(timeout_sec=0.05)
    # Answer the simulator's last next_run with DONE before leaving.
    linger = time.monotonic() + 3
    while time.monotonic() < linger:
        executor.spin_once(timeout_sec=0.05)
    rclpy.shutdown()


if __name__ == "__main__":
    main()
