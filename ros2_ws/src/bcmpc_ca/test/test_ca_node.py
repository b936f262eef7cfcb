"""The bcmpc_ca node over real DDS: lock-step replies with the right stamps."""
from __future__ import annotations

import json
import signal
from pathlib import Path

import pytest

from bcmpc_ca.core.planner import BCMPCPlanner

pytestmark = pytest.mark.dds

PEERS = Path(__file__).resolve().parents[4] / "tests" / "peers"
# What ``ros2 param get /bcmpc_ca variant`` does: the node's parameter services over DDS.
PARAM_GET = """
import rclpy
from rclpy.parameter_client import AsyncParameterClient
rclpy.init()
node = rclpy.create_node("param_get")
client = AsyncParameterClient(node, "bcmpc_ca")
assert client.wait_for_services(timeout_sec=30.0), "no parameter services"
future = client.get_parameters(["variant"])
rclpy.spin_until_future_complete(node, future, timeout_sec=30.0)
print("variant=" + repr(future.result().values[0].string_value))
"""
HULL = {"length": 8.45, "beam": 2.71}


def _vessel(name, north, east, course, speed):
    return {"id": name, "north": north, "east": east, "course": course, "speed": speed,
            "yaw_rate": 0.0, **HULL}


class _V:
    def __init__(self, d):
        self.__dict__.update(d)


def test_ca_node_answers_every_request_at_its_stamp_like_the_core(spawn):
    # Head-on encounter, own ship advancing north 10 m per second of stamps.
    samples = [{"t": k, "ownship": _vessel("ownship", 10.0 * k, 0.0, 0.0, 10.0),
                "obstacles": [_vessel("obstacle_0", 1500.0 - 10.0 * k, 5.0, 3.14159, 10.0)]}
               for k in range(8)]
    spec = {"route": {"north": [0.0, 6000.0], "east": [0.0, 0.0], "speed": 10.0},
            "samples": samples}
    spawn("bcmpc_ca", "-m", "bcmpc_ca.ca_node")
    probe = spawn("probe", str(PEERS / "ca_probe.py"), json.dumps(spec))
    assert probe.wait(timeout=90) == 0, probe.output()
    replies = [json.loads(line) for line in probe.output().splitlines() if line.startswith("{")]
    assert [r["t"] for r in replies] == list(range(8))
    assert all(r["run_id"] == "probe" and not r["fallback"] for r in replies)

    planner = BCMPCPlanner()
    route = spec["route"]
    for sample, reply in zip(samples, replies):
        decision = planner.plan(_V(sample["ownship"]), [_V(o) for o in sample["obstacles"]],
                                route["north"], route["east"], route["speed"])
        assert (reply["course"], reply["speed"]) == (decision.course, decision.speed)


def test_ca_node_serves_its_parameters_and_ends_on_sigterm(spawn):
    # The nodes spin rclpy's EventsExecutor (autosim_contract.spin_until_shutdown),
    # whose own spin() would serve parameters but never run a signal handler.
    node = spawn("bcmpc_ca", "-m", "bcmpc_ca.ca_node", "--ros-args",
                 "-p", "variant:=late_reaction")
    param = spawn("param_get", "-c", PARAM_GET)
    assert param.wait(timeout=60) == 0, param.output()
    assert "variant='late_reaction'" in param.output()
    node.popen.send_signal(signal.SIGTERM)
    assert node.wait(timeout=10) == 0, node.output()


def test_ca_node_refuses_an_unknown_variant(spawn):
    node = spawn("bcmpc_ca", "-m", "bcmpc_ca.ca_node", "--ros-args", "-p", "variant:=late")
    assert node.wait(timeout=60) == 2, node.output()
    assert "bcmpc_ca: unknown BC-MPC variant 'late'; known variants: late_reaction, " in \
        node.output()
