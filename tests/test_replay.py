"""Replay of recorded runs: re-scoring MCAP files, ``scripts/replay.py``, and the
report's use of the counterexample's MCAP file.

Most run files here are built in the test the way the test manager records
them: real autosim_msgs messages (made with the simulator node's own
conversions from a ``direct.simulate`` run, scored with the RunScorer as
the monitor node does), serialized with ``rclpy.serialization`` and
written with ``McapRunRecorder``. The ``dds`` tests use files recorded by
the real node graph (``scripts/run_campaign.py``).
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pytest
from autosim_contract import (CLOCK, FRAME_ID, ODOMETRY, ROBUSTNESS, ROUTE, RUN_EVENT, TOPIC_QOS,
                              TRAFFIC, TRUTH, VERDICT)
from autosim_msgs.msg import RobustnessBatch, Route, RunEvent, RunVerdict, TrafficState
from mcap_ros2._dynamic import serialize_dynamic
from autosim_time import seconds, stamp_nanoseconds, to_nanoseconds
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from stl_monitor.core.requirements import requirements_from_spec
from stl_monitor.core.scoring import RunScorer

import campaign_texts as texts
from test_manager.orchestration.composition import complete_parameters, load_bench_campaign
from test_manager.orchestration.direct import DirectResult, simulate
from test_manager.runs.mcap_log import open_run
from test_manager.runs.msg_schema import ament_share_dirs, ros2msg_schema
from test_manager.runs.recorder import McapRunRecorder
from test_manager.runs.session import CampaignSession
from test_manager.manager_node import offered, type_name
from test_manager.analysis.replay import ReplayError, rescore, resimulate
from test_manager.analysis.report import write_report
from vessel_sim.core import SCENARIOS, TruthBatch, VesselState, make_scenario
from vessel_sim.sim_node import odometry_enu, to_time, truth_msg, vessel_msg

ROOT = Path(__file__).resolve().parent.parent
REPLAY = ROOT / "scripts" / "replay.py"
RUN_CAMPAIGN = ROOT / "scripts" / "run_campaign.py"

SPEC = ["safety", "mission",
        {"name": "wide_berth", "formula": "always (d >= 400)", "normalization": {"d": 100.0},
         "per_obstacle": True}]
SCENARIO = "case1_radial"
# Short runs (121 samples) keep the tests fast; theta -120 passes close.
PARAMETERS = SCENARIOS[SCENARIO].with_defaults({"theta": -120.0, "duration": 60.0,
                                                "time_to_collision": 40.0})

CAMPAIGN = texts.campaign(
    "replay-test", mode="shared", seed=3, budget=3,
    requirements=["safety", "mission", texts.WIDE_BERTH],
    cases=[texts.radial(-160, 160, 40, 40, fixed={"duration": 60, "time_to_collision": 40})])


#: The autosim_msgs 1.1.0 message files a 1.x run file's schemas come from.
MSGS_1X = ROOT / "tests" / "data" / "autosim_msgs_1.1.0" / "share"


class _Writer:
    """Messages into a run file as the test manager records them: a channel at a
    topic's first message, log times on the simulation clock, strictly increasing."""

    def __init__(self, recorder: McapRunRecorder, skip: Sequence[str], version: int) -> None:
        self.recorder, self.skip = recorder, skip
        self.log_ns = 0
        self.share = ([MSGS_1X] if version == 1 else []) + ament_share_dirs()
        self.encoders: dict[str, object] = {}
        self.channels: set[str] = set()

    def write(self, topic: str, msg: object, t: float, schema_name: str = "") -> None:
        """``msg``, a message object, or with ``schema_name`` a dict of that 1.x type."""
        if topic in self.skip:
            return
        name = schema_name or type_name(type(msg))
        if topic not in self.channels:
            self.recorder.add_channel(f"/{topic}", name, self.schema(name),
                                      offered(TOPIC_QOS[topic]))
            self.channels.add(topic)
        self.log_ns = max(self.log_ns + 1, to_nanoseconds(t))
        data = self.encode(name, msg) if schema_name else serialize_message(msg)
        self.recorder.write(f"/{topic}", data, self.log_ns, self.log_ns)

    def schema(self, name: str) -> str:
        return ros2msg_schema(name, self.share)

    def encode(self, name: str, fields: Mapping[str, object]) -> bytes:
        """CDR of a 1.x message given as a dict, by mcap_ros2's encoder of its schema."""
        if name not in self.encoders:
            self.encoders[name] = serialize_dynamic(name, self.schema(name))[name]
        return self.encoders[name](fields)


def record_run(path: Path, *, run_id: str = "radial-0001", case: str = "radial",
               scenario: str = SCENARIO, parameters: Mapping[str, float] = PARAMETERS,
               spec: Sequence[object] = SPEC, verdict_robustness: Mapping[str, float] = {},
               metadata_robustness: Mapping[str, float] = {}, status: str = "valid",
               skip: Sequence[str] = (), version: int = 2) -> DirectResult:
    """Simulate one run and record it as the test manager would; returns the run.

    ``version`` 2: what autosim_msgs 2.0 nodes record: the truth in batches of
    the samples up to each decision (``sim/truth``), the online robustness per
    batch, the CA system's traffic at the decisions only, the clock per
    decision; 1: what 1.x nodes recorded: every sample a ``TrafficState``, the
    clock and a 1.x ``Robustness`` per sample (from the 1.1.0 message files).
    ``verdict_robustness``/``metadata_robustness`` replace recorded final
    values (tampering), ``status="invalid"`` records an INVALID verdict,
    ``skip`` leaves topics out of the file.
    """
    requirements = requirements_from_spec(spec)
    result = simulate(scenario, parameters, requirements, run_id=run_id)
    world = make_scenario(scenario, parameters)
    route = world.route
    hulls = [world.ownship] + [o.initial for o in world.obstacles]
    recorder = McapRunRecorder(path, metadata={
        "autosim.run": {"run_id": run_id, "case": case, "scenario": scenario,
                        "campaign": "replay-test", "run_key": case, "attempt": "1"},
        "autosim.parameters": {k: repr(float(v)) for k, v in parameters.items()},
        "autosim.requirements": {"spec": json.dumps(list(spec))}})
    out = _Writer(recorder, skip, version)
    route_msg = Route(run_id=run_id, waypoints_north=list(route.waypoints_north),
                      waypoints_east=list(route.waypoints_east), cruise_speed=route.cruise_speed)
    route_msg.header.frame_id = FRAME_ID
    out.write(ROUTE, route_msg, 0.0)
    event = RunEvent(event=RunEvent.START, run_id=run_id, case_name=case, scenario=scenario,
                     parameter_names=list(parameters),
                     parameter_values=[float(v) for v in parameters.values()])
    out.write(RUN_EVENT, event, 0.0)
    scorer = RunScorer(requirements, route.waypoints_north, route.waypoints_east)
    names = [r.name for r in requirements]
    trace = result.trace
    first = 0
    for k, (t_ns, t) in enumerate(zip(trace.t_ns.tolist(), trace.t.tolist())):
        vessels = [VesselState(h.id, *row, h.length, h.beam) for h, row in
                   zip(hulls, [trace.ownship[k].tolist(), *trace.obstacles[k].tolist()])]
        stamp = to_time(t_ns)
        requested = bool(trace.setpoint_requested[k])
        traffic = TrafficState(run_id=run_id, sample_index=k, ownship=vessel_msg(vessels[0]),
                               obstacles=[vessel_msg(v) for v in vessels[1:]],
                               setpoint_requested=requested)
        traffic.header.stamp = stamp
        traffic.header.frame_id = FRAME_ID
        if version == 1:
            out.write(CLOCK, Clock(clock=stamp), t)
            out.write(TRAFFIC, traffic, t)
            out.write(ODOMETRY, odometry_enu(vessels[0], stamp), t)
            online = scorer.update(seconds(stamp_nanoseconds(stamp.sec, stamp.nanosec)),
                                   traffic.ownship, traffic.obstacles)
            out.write(ROBUSTNESS, {
                "header": {"stamp": {"sec": stamp.sec, "nanosec": stamp.nanosec},
                           "frame_id": FRAME_ID},
                "run_id": run_id, "sample_index": k, "requirement_names": names,
                "robustness": [online[n].value for n in names],
                "lower": [online[n].lower for n in names],
                "upper": [online[n].upper for n in names]}, t, "autosim_msgs/msg/Robustness")
            continue
        if requested:
            out.write(CLOCK, Clock(clock=stamp), t)
            out.write(TRAFFIC, traffic, t)
        if not requested and k < trace.sample_count - 1:
            continue
        # A decision sample (or the last) closes the batch since the previous one.
        batch = TruthBatch(run_id, first, tuple(trace.t_ns[first:k + 1].tolist()),
                           tuple(h.id for h in hulls), tuple(h.length for h in hulls),
                           tuple(h.beam for h in hulls),
                           np.concatenate([trace.ownship[first:k + 1, None],
                                           trace.obstacles[first:k + 1]], axis=1), None)
        truth = truth_msg(batch)
        out.write(TRUTH, truth, t)
        online = scorer.update_batch(batch.times, batch.ownship, batch.obstacles)
        streamed = RobustnessBatch(run_id=run_id, first_sample_index=first,
                                   stamps=truth.stamps, requirement_names=names,
                                   robustness=online.value.ravel().tolist(),
                                   lower=online.lower.ravel().tolist(),
                                   upper=online.upper.ravel().tolist())
        streamed.header.stamp = stamp
        out.write(ROBUSTNESS, streamed, t)
        first = k + 1
    final = scorer.finish()
    assert final == dict(result.robustness)  # the monitor's scoring is the direct backend's
    end_t = float(trace.t[-1])
    out.write(RUN_EVENT, RunEvent(event=RunEvent.END, run_id=run_id, case_name=case,
                                  scenario=scenario, end_reason=int(result.end_reason),
                                  sample_count=result.samples), end_t)
    valid = status == "valid"
    values = {**final, **verdict_robustness} if valid else {n: math.nan for n in names}
    verdict = RunVerdict(run_id=run_id, requirement_names=names,
                         robustness=[values[n] for n in names], samples=result.samples,
                         status=RunVerdict.STATUS_VALID if valid else RunVerdict.STATUS_INVALID,
                         reason="" if valid else "CA timeout (recorded so by the test)")
    out.write(VERDICT, verdict, end_t)
    recorder.add_metadata("autosim.verdict", {
        "status": status, "reason": verdict.reason, "samples": str(result.samples),
        "end_reason": result.end_reason.name.lower(),
        **{f"robustness.{n}": repr(v) for n, v in {**values, **metadata_robustness}.items()}})
    recorder.finish(status="completed")
    return result


def run_replay(*args: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(REPLAY), *map(str, args)], capture_output=True,
                          text=True, timeout=120, cwd=ROOT)


@pytest.fixture(scope="module", params=[2, 1], ids=["2.x", "1.x"])
def recorded(request, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, DirectResult]:
    """The run recorded as autosim_msgs 2.x nodes record it, and as 1.x nodes did."""
    path = tmp_path_factory.mktemp("recorded") / "radial-0001.mcap"
    return path, record_run(path, version=request.param)


def test_rescoring_reproduces_the_recorded_verdict_exactly(recorded):
    path, run = recorded
    result = rescore(path)
    assert result.run_id == "radial-0001" and result.status == "valid"
    assert result.reproduced and not result.problems
    assert {c.name: c.rescored for c in result.checks} == dict(run.robustness)
    assert all(c.in_verdict == c.rescored == c.in_metadata for c in result.checks)
    assert run.robustness["wide_berth"] == -1.0  # the close pass violates the user requirement
    assert result.recorded_samples == run.samples == 121
    assert (result.online_compared, result.online_mismatches) == (121, 0)
    lapse = result.time_lapse
    assert lapse.source == "mcap" and lapse.samples == 121
    np.testing.assert_array_equal(lapse.t, run.trace.t)
    np.testing.assert_array_equal(lapse.ownship, run.trace.ownship)
    np.testing.assert_array_equal(lapse.obstacles, run.trace.obstacles)
    assert lapse.requirements == ("safety", "mission", "wide_berth")
    assert dict(lapse.parameters) == PARAMETERS
    # Online robustness is monotone for always-formulas and ends at the final value.
    assert np.all(np.diff(lapse.robustness, axis=0) <= 0)
    assert list(lapse.robustness[-1]) == [run.robustness[n] for n in lapse.requirements]
    # The band of possible final values is open while the run goes on (an always can
    # still fall to -1) and closes on the final value once it has ended.
    assert np.all(lapse.lower[:-1] == -1.0) and np.all(lapse.upper[:-1] == lapse.robustness[:-1])
    for values in (lapse.lower[-1], lapse.upper[-1]):
        assert list(values) == [run.robustness[n] for n in lapse.requirements]


def test_resimulated_time_lapse_equals_the_recorded_one(recorded):
    path, _run = recorded
    from_file = rescore(path).time_lapse
    again, valid = resimulate(SCENARIO, PARAMETERS, requirements_from_spec(SPEC),
                              sample_period=0.5, ca_period=1.0, run_id="radial-0001",
                              case="radial")
    assert valid and again.source == "resimulated"
    for field in ("t", "ownship", "obstacles", "route_north", "route_east", "robustness",
                  "lower", "upper"):
        np.testing.assert_array_equal(getattr(again, field), getattr(from_file, field),
                                      err_msg=field)
    assert dict(again.final) == dict(from_file.final)
    assert again.obstacle_ids == from_file.obstacle_ids == ("obstacle_0",)


def test_cli_prints_recorded_and_rescored_values_and_exits_0(recorded, tmp_path):
    path, run = recorded
    out = tmp_path / "plots" / "lapse.png"
    done = run_replay(path, "--plot", out)
    assert done.returncode == 0, done.stdout + done.stderr
    for name, value in run.robustness.items():
        line = next(l for l in done.stdout.splitlines() if l.startswith(name + " "))
        assert line.split()[1:] == [repr(value)] * 3 + ["equal"]
    assert "verdict reproduced exactly" in done.stdout
    assert "121 of 121 samples recorded, all equal" in done.stdout
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("where", ["verdict", "metadata"])
def test_a_tampered_verdict_is_a_mismatch(tmp_path, where):
    path = tmp_path / "tampered.mcap"
    honest = simulate(SCENARIO, PARAMETERS, requirements_from_spec(SPEC)).robustness
    # One ulp off: equality must be exact, not approximate.
    forged = {"safety": math.nextafter(honest["safety"], 1.0)}
    record_run(path, **{f"{where}_robustness": forged})
    result = rescore(path)
    assert not result.reproduced
    assert [c.name for c in result.checks if not c.matches] == ["safety"]
    done = run_replay(path)
    assert done.returncode == 1, done.stdout + done.stderr
    safety = next(l for l in done.stdout.splitlines() if l.startswith("safety "))
    assert safety.endswith("MISMATCH") and repr(forged["safety"]) in safety
    assert "verdict NOT reproduced" in done.stdout


def test_an_invalid_run_is_reported_as_such(tmp_path):
    path = tmp_path / "invalid.mcap"
    record_run(path, status="invalid")
    result = rescore(path)
    assert result.status == "invalid" and not result.reproduced and result.checks == ()
    done = run_replay(path)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "recorded verdict INVALID (CA timeout (recorded so by the test))" in done.stdout


def _truncated(tmp_path: Path, source: Path) -> Path:
    target = tmp_path / "truncated.mcap"
    data = source.read_bytes()
    target.write_bytes(data[: len(data) // 2])
    return target


def _corrupted(tmp_path: Path, source: Path) -> Path:
    target = tmp_path / "corrupted.mcap"
    data = bytearray(source.read_bytes())
    middle = len(data) // 3
    data[middle:middle + 64] = bytes(64)  # inside a compressed chunk: CRC and zstd fail
    target.write_bytes(bytes(data))
    return target


def _not_mcap(tmp_path: Path, _source: Path) -> Path:
    target = tmp_path / "notes.mcap"
    target.write_text("this is not a run file\n" * 20)
    return target


def _missing(tmp_path: Path, _source: Path) -> Path:
    return tmp_path / "nowhere.mcap"


def _without_truth(tmp_path: Path, _source: Path) -> Path:
    target = tmp_path / "no-truth.mcap"
    record_run(target, skip=(TRUTH,))
    return target


def _without_traffic_1x(tmp_path: Path, _source: Path) -> Path:
    target = tmp_path / "no-traffic.mcap"
    record_run(target, skip=(TRAFFIC,), version=1)
    return target


@pytest.mark.parametrize("make, problem", [
    (_truncated, "truncated"), (_corrupted, "cannot read messages"),
    (_not_mcap, "not an MCAP file"), (_missing, "cannot open"),
    (_without_truth, "no topic carries autosim_msgs/msg/TruthBatch"),
    (_without_traffic_1x, "no topic carries autosim_msgs/msg/TrafficState")])
def test_bad_files_exit_2_with_one_clear_line(recorded, tmp_path, make, problem):
    path = make(tmp_path, recorded[0])
    done = run_replay(path)
    assert done.returncode == 2, done.stdout + done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert lines[0].startswith(f"replay.py: {path}") and problem in lines[0], lines[0]


def test_rescore_names_the_file_when_the_requirements_cannot_be_rebuilt(tmp_path):
    forged = tmp_path / "forged.mcap"
    with McapRunRecorder(forged, metadata={"autosim.requirements": {"spec": '["nonsense"]'}}):
        pass
    with pytest.raises(ReplayError, match=r"forged\.mcap: the recorded requirements .*'nonsense'"):
        rescore(forged)


def _drive_campaign(run_dir: Path) -> None:
    """The campaign through CampaignSession with direct.simulate, recording
    every run to its MCAP path as the DDS test manager does."""
    config = load_bench_campaign(run_dir / "campaign.yaml")
    session = CampaignSession(config, run_dir, complete_parameters, resume=False)
    spec = [r.name if r.formula is None else {"name": r.name, "formula": r.formula,
                                              "normalization": dict(r.normalization),
                                              "per_obstacle": r.per_obstacle}
            for r in config.requirements]
    while (run := session.next_run()) is not None:
        run.mcap_path.parent.mkdir(parents=True, exist_ok=True)
        result = record_run(run.mcap_path, run_id=run.run_id, case=run.case,
                            scenario=run.scenario, parameters=run.scenario_parameters, spec=spec)
        session.complete(run.run_id, valid=result.valid, robustness=result.robustness,
                         end_reason=result.end_reason.name.lower(), samples=result.samples,
                         mcap=run.mcap_path)
    session.close()


def test_report_takes_the_time_lapse_from_the_counterexample_mcap(tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "campaign.yaml").write_text(CAMPAIGN)
    _drive_campaign(run_dir)
    write_report(run_dir, backend="dds")
    summary = json.loads((run_dir / "summary.json").read_text())
    entry = next(e for e in summary["entries"] if e["requirement"] == "wide_berth")
    ce = entry["counterexample"]
    assert entry["verdict"] == "FALSIFIED" and ce["mcap_exists"]
    assert ce["mcap"] == f"runs/radial/{ce['run_id']}.mcap"
    assert ce["time_lapse"] == {"figure": f"figures/{ce['run_id']}_timelapse.png",
                                "source": "mcap", "verdict_reproduced": True}
    report = (run_dir / "report.md").read_text()
    assert f"`python3 scripts/replay.py {run_dir.resolve() / ce['mcap']}`" in report
    # Without the file the report falls back to re-simulating, and says so.
    (run_dir / ce["mcap"]).unlink()
    write_report(run_dir, backend="dds")
    again = json.loads((run_dir / "summary.json").read_text())
    lapse = next(e for e in again["entries"]
                 if e["requirement"] == "wide_berth")["counterexample"]["time_lapse"]
    assert lapse["source"] == "resimulated" and lapse["reproduces_journal"] is True
    assert f"its MCAP file {ce['mcap']} is missing" in lapse["note"]


# --- the real node graph ----------------------------------------------------------


@pytest.fixture(scope="module")
def dds_run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny campaign run by the real nodes over DDS (scripts/run_campaign.py)."""
    base = tmp_path_factory.mktemp("dds")
    campaign = base / "campaign.yaml"
    campaign.write_text(CAMPAIGN.replace("budget: 3", "budget: 2"))
    done = subprocess.run([sys.executable, str(RUN_CAMPAIGN), "--campaign", str(campaign),
                           "--out", str(base / "out"), "--stall-timeout", "60",
                           "--fail-on", "none"],  # wide_berth falls; the runs are what counts
                          capture_output=True, text=True, timeout=240, cwd=ROOT)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    (run_dir,) = (base / "out").iterdir()
    return run_dir


@pytest.mark.dds
def test_runs_recorded_by_the_nodes_rescore_exactly(dds_run_dir):
    files = sorted((dds_run_dir / "runs" / "radial").glob("*.mcap"))
    assert [f.stem for f in files] == ["radial-0001", "radial-0002"]
    for path in files:
        result = rescore(path)
        assert result.reproduced, (path, result.checks, result.problems)
        assert result.online_mismatches == 0 and result.online_compared > 0
        done = run_replay(path)
        assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads((dds_run_dir / "summary.json").read_text())
    lapse = next(e for e in summary["entries"]
                 if e["requirement"] == "wide_berth")["counterexample"]["time_lapse"]
    assert lapse["source"] == "mcap" and lapse["verdict_reproduced"] is True


LISTENER = """
import sys
import rclpy
from rclpy.executors import SingleThreadedExecutor
from autosim_contract import TOPIC_QOS, TRAFFIC
from autosim_msgs.msg import TrafficState
expected = int(sys.argv[1])
rclpy.init()
node = rclpy.create_node("replay_listener")
executor = SingleThreadedExecutor()
executor.add_node(node)
got = []
node.create_subscription(TrafficState, TRAFFIC, got.append, TOPIC_QOS[TRAFFIC], raw=True)
print("SUBSCRIBED", flush=True)
while len(got) < expected:
    executor.spin_once(timeout_sec=0.1)
for data in got:
    print("CDR", data.hex(), flush=True)
"""


@pytest.mark.dds
def test_publish_replays_every_traffic_message(recorded, spawn):
    """A 2.x file's traffic is the CA system's, one per decision; a 1.x file's every
    sample (its Robustness, no type of 2.0, is left out, and said so)."""
    path, run = recorded
    recorded_cdr = [m.data for m in open_run(path).raw_messages([f"/{TRAFFIC}"])]
    version_1 = "autosim_msgs/msg/Robustness" in {c.type_name for c in
                                                  open_run(path).channels.values()}
    assert len(recorded_cdr) == (run.samples if version_1 else
                                 int(run.trace.setpoint_requested.sum()))
    listener = spawn("listener", "-c", LISTENER, str(len(recorded_cdr)))
    listener.wait_for("SUBSCRIBED", timeout=30)
    publisher = spawn("replay", str(REPLAY), str(path), "--publish", "--rate", "20")
    assert publisher.wait(timeout=90) == 0, publisher.output()
    assert ("not published: /monitor/robustness" in publisher.output()) == version_1
    assert listener.wait(timeout=30) == 0, listener.output()
    received = [bytes.fromhex(line.split()[1]) for line in listener.output().splitlines()
                if line.startswith("CDR ")]
    # Compared as messages: the wire form may pad the CDR to a 4-byte boundary.
    assert [deserialize_message(data, TrafficState) for data in received] == \
        [deserialize_message(data, TrafficState) for data in recorded_cdr]
    log = open_run(path)
    published = log.message_count - (run.samples if version_1 else 0)
    assert f"published {published} messages" in publisher.output()
