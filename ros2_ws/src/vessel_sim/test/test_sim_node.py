"""The vessel_sim node over real DDS, against scripted peers in other processes."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from vessel_sim.core import (SCENARIOS, EndReason, LockStepLoop, LoopSettings, SimConfig, SimEnv,
                             make_scenario, parse_scenario)
from vessel_sim.core.setpoint import Setpoint

pytestmark = pytest.mark.dds

PEERS = Path(__file__).resolve().parents[4] / "tests" / "peers"
PARAMS = SCENARIOS["case1_radial"].with_defaults({"theta": 30.0, "duration": 40.0, "time_to_collision": 30.0})
COASTAL = SCENARIOS.path("case1_radial").read_text() + "\nperception: {preset: typical_coastal}\n"


def _sim(spawn, *params: str):
    args = ["-m", "vessel_sim.sim_node", "--ros-args", "-p", "traffic_subscribers:=2",
            "-p", "truth_subscribers:=1", "-p", "perception_subscribers:=0",
            "-p", "event_subscribers:=1", "-p", "ca_timeout:=2.0"]
    for p in params:
        args += ["-p", p]
    return spawn("vessel_sim", *args)


def _lines(proc, kind=None):
    out = []
    for line in proc.output().splitlines():
        if line.startswith("{"):
            record = json.loads(line)
            if kind is None or record.get("kind") == kind:
                out.append(record)
    return out


def _start(spawn, runs, ca_mode, *ca_args):
    manager = spawn("manager", str(PEERS / "scripted_manager.py"), json.dumps(runs))
    manager.wait_for("READY", timeout=30)
    ca = spawn("ca", str(PEERS / "scripted_ca.py"), ca_mode, *ca_args)
    ca.wait_for("READY", timeout=30)
    return manager, ca


def test_lock_step_consumes_every_setpoint_at_its_stamp(spawn):
    runs = [{"run_id": "r1", "scenario": "case1_radial", "parameters": PARAMS}]
    manager, ca = _start(spawn, runs, "hold")
    sim = _sim(spawn, "truth_batch_period:=0.0")
    assert manager.wait(timeout=120) == 0, manager.output()
    assert sim.wait(timeout=30) == 0, sim.output()

    truth = _lines(manager, "truth")
    end = [e for e in _lines(manager, "event") if e["event"] == 1][0]
    assert end["end_reason"] == EndReason.COMPLETED, sim.output()
    assert [t["sample_index"] for t in truth] == list(range(end["sample_count"]))
    # The CA system gets the traffic at the decision samples only, each a request;
    # the truth of every sample comes in one batch per decision.
    traffic = _lines(manager, "traffic")
    assert all(t["requested"] for t in traffic)
    assert [t["sample_index"] for t in traffic] == list(range(0, end["sample_count"] - 1, 2))
    assert sorted({t["first_sample_index"] for t in truth}) == \
        [0] + list(range(1, end["sample_count"], 2))
    requested = [t["stamp"] for t in traffic]
    answered = [a["stamp"] for a in _lines(ca)]
    # Every request answered once, in order; the last sample requests no reply.
    assert answered[:len(requested)] == requested

    # The lock-step trace is the core's trace under the same setpoints, bit for bit.
    env = SimEnv(SimConfig())
    trace = env.run(make_scenario("case1_radial", PARAMS), lambda obs: Setpoint(0.3, 9.0), "r1")
    assert trace.sample_count == end["sample_count"]
    assert [t["north"] for t in truth] == trace.ownship[:, 0].tolist()
    assert [t["course"] for t in truth] == trace.ownship[:, 2].tolist()
    assert [t["north"] for t in traffic] == trace.ownship[::2, 0].tolist()[:len(traffic)]


def test_every_sample_on_request_and_a_stochastic_run_needs_its_seed(spawn):
    """traffic_every_sample: the 1.x stream of every sample; a stochastic scenario
    without a seed is an invalid run that names why, and with one the node's run
    is the core loop's with that seed, bit for bit."""
    runs = [{"run_id": "r1", "scenario": "case1_radial", "parameters": PARAMS},
            {"run_id": "r2", "scenario": "case1_radial", "parameters": PARAMS,
             "source": COASTAL},
            {"run_id": "r3", "scenario": "case1_radial", "parameters": PARAMS,
             "source": COASTAL, "seed": 2**64 - 5}]
    manager, _ca = _start(spawn, runs, "hold")
    sim = _sim(spawn, "traffic_every_sample:=true", "truth_batch_period:=10.0")
    assert manager.wait(timeout=120) == 0, manager.output()
    assert sim.wait(timeout=30) == 0, sim.output()
    ends = {e["run_id"]: e for e in _lines(manager, "event") if e["event"] == 1}
    traffic = [t for t in _lines(manager, "traffic") if t["run_id"] == "r1"]
    assert [t["sample_index"] for t in traffic] == list(range(ends["r1"]["sample_count"]))
    assert [t["requested"] for t in traffic[:4]] == [True, False, True, False]
    assert ends["r2"]["end_reason"] == EndReason.FAULT and ends["r2"]["sample_count"] == 0
    assert ends["r2"]["detail"] == (
        "scenario 'case1_radial' is stochastic (its perception or environment draws random "
        "numbers), but the test manager sent no run seed for it (NextRun.seeded is false)")
    assert ends["r3"]["end_reason"] == EndReason.COMPLETED, sim.output()
    # With perception, the CA system gets the (perceived) traffic at decisions only.
    assert all(t["requested"] for t in _lines(manager, "traffic") if t["run_id"] == "r3")
    truth = [t for t in _lines(manager, "truth") if t["run_id"] == "r3"]
    spec = parse_scenario(COASTAL, "case1_radial.yaml")
    loop = LockStepLoop(SimEnv(SimConfig()), LoopSettings(truth_batch_period=10.0))
    steps = [loop.start(spec.make(PARAMS), "r3", 2**64 - 5)]
    while not steps[-1].done:
        steps.append(loop.step(Setpoint(0.3, 9.0) if steps[-1].request else None))
    batches = [s.truth for s in steps if s.truth is not None]
    assert sorted({t["first_sample_index"] for t in truth}) == \
        [b.first_sample_index for b in batches]
    assert [t["north"] for t in truth] == [row for b in batches
                                           for row in b.ownship[:, 0].tolist()]


def test_silent_ca_ends_the_run_with_ca_timeout(spawn):
    runs = [{"run_id": "r1", "scenario": "case1_radial", "parameters": PARAMS}]
    manager, _ca = _start(spawn, runs, "mute", "4")
    sim = _sim(spawn)
    assert manager.wait(timeout=120) == 0, manager.output()
    assert sim.wait(timeout=30) == 0, sim.output()
    end = [e for e in _lines(manager, "event") if e["event"] == 1][0]
    assert end["end_reason"] == EndReason.CA_TIMEOUT
    assert "no ca/setpoint" in end["detail"]
    truth = _lines(manager, "truth")
    assert [t["sample_index"] for t in truth] == list(range(end["sample_count"]))
    # Four requests answered (samples 0, 2, 4, 6), the fifth (sample 8) timed out.
    assert end["sample_count"] == 9
    assert [t["sample_index"] for t in _lines(manager, "traffic")] == [0, 2, 4, 6, 8]


def test_nan_setpoint_ends_the_run_as_invalid_setpoint(spawn):
    runs = [{"run_id": "r1", "scenario": "case1_radial", "parameters": PARAMS},
            {"run_id": "r2", "scenario": "case1_radial", "parameters": PARAMS}]
    manager, _ca = _start(spawn, runs, "nan", "3")
    sim = _sim(spawn)
    assert manager.wait(timeout=120) == 0, manager.output()
    assert sim.wait(timeout=30) == 0, sim.output()
    ends = [e for e in _lines(manager, "event") if e["event"] == 1]
    assert [e["run_id"] for e in ends] == ["r1", "r2"]
    assert all(e["end_reason"] == EndReason.INVALID_SETPOINT for e in ends)
    assert "nan" in ends[0]["detail"].lower()


def test_free_running_mode_does_not_wait_for_the_ca(spawn):
    # The CA answers only its first request; lock-step would end in CA_TIMEOUT.
    runs = [{"run_id": "r1", "scenario": "case1_radial", "parameters": PARAMS}]
    manager, ca = _start(spawn, runs, "mute", "1")
    sim = _sim(spawn, "free_running:=true", "real_time_factor:=20.0")
    assert manager.wait(timeout=120) == 0, manager.output()
    assert sim.wait(timeout=30) == 0, sim.output()
    end = [e for e in _lines(manager, "event") if e["event"] == 1][0]
    assert end["end_reason"] == EndReason.COMPLETED, end
    truth = _lines(manager, "truth")
    assert [t["sample_index"] for t in truth] == list(range(end["sample_count"]))
    assert end["sample_count"] == 81  # 40 s at 0.5 s
    assert len(_lines(ca)) == 1
    assert abs(truth[-1]["course"] - 0.3) < 0.01  # the one setpoint received is held


def test_start_up_probe_is_repeated_until_the_ca_node_answers(spawn):
    # The CA node's first reply goes out through a writer that has matched no
    # reader yet, and is lost: without the probe, sample 0 of r1 would time out.
    runs = [{"run_id": "r1", "scenario": "case1_radial", "parameters": PARAMS}]
    manager, ca = _start(spawn, runs, "late_writer")
    sim = _sim(spawn)
    assert manager.wait(timeout=120) == 0, manager.output()
    assert sim.wait(timeout=30) == 0, sim.output()
    end = [e for e in _lines(manager, "event") if e["event"] == 1][0]
    assert end["end_reason"] == EndReason.COMPLETED, sim.output()
    # The lost reply's probe was repeated; the new writer was probed again.
    assert "no answer to start-up probe 1 yet" in sim.output()
    assert "the CA node answered start-up probe 2" in sim.output()
    assert all(p["requested"] and p["stamp"][0] in (1, 2) for p in _lines(manager, "probe"))
    requested = [t["stamp"] for t in _lines(manager, "traffic")]
    assert [a["stamp"] for a in _lines(ca)][:len(requested)] == requested
