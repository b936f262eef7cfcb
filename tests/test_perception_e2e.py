"""Perception over real DDS: an external CA node gets only what the ship's sensors see.

One campaign (``tests/data/e2e_perception.yaml``: Case 1 with the case's own
"typical coastal" perception, so every run is seeded) runs through
``scripts/run_campaign.py --ca external`` against ``tests/peers/perceiving_ca.py``,
the built-in BC-MPC node that prints every input it receives. Checked with
independent readers (rosbags for the MCAP files, plain JSON for the journal):

- no kinematic field of what the CA node received equals the truth the run
  file records for that sample (the hull of an AIS-tracked target is its
  static data and a constant-velocity track turns at 0: the truth by design);
- the run file holds every sample (truth batches), every robustness value,
  the perceived inputs, the seed and the repetition (the campaign runs one
  point twice under the stochastic claim), and rosbags decodes it;
- the direct backend gives the same runs bit for bit (same seeds);
- each run simulated again from its journal line (its seed, the run folder's
  campaign) and from its run file alone gives the same robustness.
"""
from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from campaign_util import (ROOT, campaign_args, domain_of, exit_code, journal, run_dir_of,
                           wait_for_text)
from stl_monitor.core.requirements import requirements_from_spec
from test_manager.analysis.replay import resimulate, resimulate_run_file
from test_manager.orchestration.composition import (complete_parameters, load_run_campaign,
                                                    requirement_specs)
from test_manager.orchestration.isolation import allocate_domain
from test_manager.orchestration.supervisor import NodeProcess

pytestmark = [pytest.mark.dds]

CAMPAIGN = ROOT / "tests" / "data" / "e2e_perception.yaml"
PEER = ROOT / "tests" / "peers" / "perceiving_ca.py"
KINEMATIC = ("north", "east", "course", "speed")


@pytest.fixture(scope="module")
def perceived(tmp_path_factory):
    """The campaign's run folder and the JSON lines the CA node printed."""
    out = tmp_path_factory.mktemp("perception")
    log = out / "run_campaign.log"
    with allocate_domain() as lease, open(log, "w") as sink:
        bench = subprocess.Popen([sys.executable, *campaign_args(
            "--campaign", str(CAMPAIGN), "--out", str(out / "runs"), "--ca", "external",
            "--ca-wait-timeout", "120", "--fail-on", "none")], cwd=ROOT, stdout=sink,
            stderr=subprocess.STDOUT)
        node = None
        try:
            wait_for_text(log, "waiting for your CA node", timeout=120)
            env = lease.env()
            env.update(ROS_DOMAIN_ID=str(domain_of(log.read_text())), PYTHONUNBUFFERED="1")
            node = NodeProcess("perceiving_ca", [sys.executable, str(PEER)], env,
                               out / "perceiving_ca.log", ROOT)
            assert exit_code(bench, 300, log.read_text) == 0, log.read_text()
            time.sleep(0.5)  # the node's last lines
            lines = [json.loads(line) for line in node.output().splitlines()
                     if line.startswith("{")]
        finally:
            if bench.poll() is None:
                bench.kill()
            if node is not None:
                node.stop(grace=5)
    return run_dir_of(log.read_text()), lines


def _recorded(path):
    """The run file's truth per sample index (V, 5) and its decoded messages by topic."""
    with AnyReader([path]) as reader:
        by_topic: dict[str, list] = {}
        for connection, _t, raw in reader.messages():
            by_topic.setdefault(connection.topic, []).append(
                reader.deserialize(raw, connection.msgtype))
    truth = {}
    for batch in by_topic["/sim/truth"]:
        states = np.asarray(batch.states).reshape(len(batch.stamps), len(batch.vessel_ids), 5)
        for row, state in enumerate(states):
            truth[batch.first_sample_index + row] = state
    return truth, by_topic


def test_the_ca_node_receives_only_perceived_data(perceived):
    run_dir, lines = perceived
    records = journal(run_dir)
    assert len(records) == 2 and all(r["status"] == "valid" for r in records)
    compared = 0
    for record in records:
        truth, _ = _recorded(run_dir / record["mcap"])
        traffic = [m for m in lines if m["kind"] == "traffic" and m["run_id"] == record["run_id"]]
        perception = {m["sample_index"]: m for m in lines
                      if m["kind"] == "perception" and m["run_id"] == record["run_id"]}
        # The CA node got its input at the decisions only, each with its perceived picture.
        assert traffic and all(m["requested"] for m in traffic)
        assert [m["sample_index"] for m in traffic] == list(range(0, record["samples"] - 1, 2))
        assert sorted(perception) == [m["sample_index"] for m in traffic]
        for msg in traffic:
            own, target = truth[msg["sample_index"]][0], truth[msg["sample_index"]][1]
            for field, true_value in zip((*KINEMATIC, "yaw_rate"), own):
                assert msg["ownship"][field] != true_value, (msg["sample_index"], field)
            picture = perception[msg["sample_index"]]
            assert picture["ownship"] == msg["ownship"]  # the same measured own ship
            assert [t["id"] for t in picture["tracks"]] == [o["id"] for o in msg["obstacles"]]
            for obstacle, track in zip(msg["obstacles"], picture["tracks"]):
                assert obstacle["id"].startswith("track_")
                assert all(obstacle[f] == track[f] for f in KINEMATIC)
                assert all(obstacle[f] != target[i] for i, f in enumerate(KINEMATIC)), \
                    (msg["sample_index"], obstacle)
                assert any(track["covariance"])  # a Kalman track, not the truth
                compared += 1
    assert compared >= sum(r["samples"] // 2 for r in records)  # the target is tracked


def test_the_run_file_holds_every_sample_robustness_value_and_perceived_input(perceived):
    run_dir, _lines = perceived
    records = journal(run_dir)
    # One point twice (the stochastic claim's repetitions), each run with its own seed.
    assert [r["repetition"] for r in records] == [0, 1]
    assert records[0]["parameters"] == records[1]["parameters"]
    assert records[0]["seed"] != records[1]["seed"]
    for record in records:
        assert isinstance(record["seed"], int)
        truth, by_topic = _recorded(run_dir / record["mcap"])
        assert sorted(truth) == list(range(record["samples"]))
        rows = [b.first_sample_index + k for b in by_topic["/monitor/robustness"]
                for k in range(len(b.stamps))]
        assert rows == list(range(record["samples"]))
        perceptions = by_topic["/sim/perception"]
        assert len(perceptions) == len(by_topic["/sim/traffic"]) == record["samples"] // 2
        assert sum(len(p.radar_scans) for p in perceptions) >= record["samples"] // 4 - 1
        assert sum(len(p.ais_reports) for p in perceptions) > 0
        (verdict,) = by_topic["/monitor/verdict"]
        assert dict(zip(verdict.requirement_names, verdict.robustness)) == record["robustness"]
        with (run_dir / record["mcap"]).open("rb") as stream:
            metadata = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}
        assert metadata["autosim.run"]["seed"] == str(record["seed"])
        assert metadata["autosim.run"]["repetition"] == str(record["repetition"])
        assert "perception:" in metadata["autosim.scenario"]["source"]


def test_the_direct_backend_gives_the_same_runs_with_the_same_seeds(perceived, tmp_path):
    run_dir, _lines = perceived
    done = subprocess.run([sys.executable, *campaign_args(
        "--campaign", str(CAMPAIGN), "--out", str(tmp_path), "--backend", "direct",
        "--fail-on", "none")], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    fields = ("parameters", "robustness", "samples", "seed", "repetition")
    assert [{k: r[k] for k in fields} for r in journal(run_dir_of(done.stdout))] == \
        [{k: r[k] for k in fields} for r in journal(run_dir)]


def test_a_run_simulated_again_from_its_journal_line_or_its_file_gives_its_robustness(
        perceived):
    run_dir, _lines = perceived
    config = load_run_campaign(run_dir)
    requirements = requirements_from_spec(requirement_specs(config))
    for record in journal(run_dir):
        case = config.case(record["case"])
        again, valid = resimulate(
            case.scenario, complete_parameters(case, case.scenario_parameters(
                record["parameters"])), requirements, sample_period=config.sim.sample_period,
            ca_period=config.sim.ca_period, run_id=record["run_id"],
            scenario_source=case.scenario_text, seed=record["seed"])
        assert valid and dict(again.final) == record["robustness"]
        from_file, valid = resimulate_run_file(run_dir / record["mcap"])
        assert valid and dict(from_file.final) == record["robustness"]


def test_a_perception_only_flaw_runs_the_same_in_the_bcmpc_node_as_in_process(tmp_path):
    """bcmpc:track_jump_gate reads each track against its fix at the previous decision
    (by the request's stamp and the track ids): the bcmpc_ca node over DDS and the
    direct backend give the same runs, and they are not the unflawed planner's."""
    fields = ("parameters", "robustness", "samples", "seed")

    def runs(*extra: str) -> list[dict]:
        done = subprocess.run([sys.executable, *campaign_args(
            "--campaign", str(CAMPAIGN), "--out", str(tmp_path), "--fail-on", "none", *extra)],
            cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stdout + done.stderr
        return [{k: r[k] for k in fields} for r in journal(run_dir_of(done.stdout))]

    flawed = runs("--ca", "bcmpc:track_jump_gate")
    assert runs("--ca", "bcmpc:track_jump_gate", "--backend", "direct") == flawed
    unflawed = runs("--backend", "direct")
    assert [r["seed"] for r in unflawed] == [r["seed"] for r in flawed]
    assert any(a["robustness"] != b["robustness"] for a, b in zip(unflawed, flawed))
