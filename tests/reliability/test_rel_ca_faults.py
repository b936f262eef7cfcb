"""A CA node under test that answers badly: NaN, inf, absurd values, a wrong
stamp, or not at all for one run (``tests/peers/faulty_ca.py``, taking the
bench's place with ``--ca external``).

Each spoiled run ends at once (INVALID_SETPOINT) or after the campaign's CA
timeout (CA_TIMEOUT, 3 s here); it is journaled invalid with the reason,
never told to a GP, and run again under a new id, which the peer answers
properly. So the campaign recovers to exactly the undisturbed campaign's
verdicts. The spoiled runs are the odd ones: each fault is on a first
attempt, its retry is clean (two invalid attempts would exclude the point).
"""
from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from campaign_util import GATE_FAILED, RUN_CAMPAIGN, domain_of, journal
from rel_util import PEERS, REL_CAMPAIGN, assert_same_verdicts, run_dir_announced

pytestmark = [pytest.mark.dds, pytest.mark.slow]


def run_with_faulty_ca(spawn, tmp_path, faults: dict[int, dict], *peer_options: str,
                       campaign: Path = REL_CAMPAIGN):
    bench = spawn("run_campaign", RUN_CAMPAIGN, "--campaign", str(campaign), "--out",
                  str(tmp_path / "out"), "--ca", "external", "--ca-wait-timeout", "120")
    bench.wait_for("waiting for your CA node", timeout=120)
    peer = spawn("faulty_ca", str(PEERS / "faulty_ca.py"), json.dumps(faults), *peer_options,
                 env={"ROS_DOMAIN_ID": str(domain_of(bench.output()))})
    assert bench.wait(timeout=300) == GATE_FAILED, bench.output() + peer.output()
    return run_dir_announced(bench), bench.output(), peer.output()


def check_spoiled_runs(records: list[dict], expected: list[tuple[str, str]]) -> None:
    """Runs 1, 3, 5, ... are the spoiled ones: invalid, with (end reason, reason text);
    each is followed by its clean retry at the same point."""
    spoiled = records[0:2 * len(expected):2]
    for record, retry, (end_reason, fragment) in zip(spoiled, records[1::2], expected):
        assert record["status"] == "invalid" and record["robustness"] == {}, record
        assert record["end_reason"] == end_reason, record
        assert fragment in record["reason"], record
        assert retry["status"] == "valid" and retry["parameters"] == record["parameters"]
    assert all(r["status"] == "valid" for r in records if r not in spoiled)


def test_nan_inf_and_absurd_setpoints_invalidate_only_their_runs(spawn, tmp_path, reference):
    faults = {1: {"kind": "nan_course", "request": 3}, 3: {"kind": "inf_speed", "request": 1},
              5: {"kind": "absurd_speed", "request": 5}}
    # The peer runs as the interface doc tells a user to (LOCALHOST range, Fast
    # DDS defaults): it meets a bench whose own nodes listen on 127.0.0.1 only.
    run_dir, output, peer = run_with_faulty_ca(spawn, tmp_path, faults, "--plain-localhost")
    assert peer.count('"fault"') == 3, peer
    records = journal(run_dir)
    assert len(records) == 6
    check_spoiled_runs(records, [
        ("invalid_setpoint", "setpoint course = nan rad is not allowed"),
        ("invalid_setpoint", "setpoint speed = inf m/s is not allowed"),
        ("invalid_setpoint", "setpoint speed = 1000000.0 m/s is not allowed")])
    totals = json.loads((run_dir / "summary.json").read_text())["totals"]
    assert (totals["valid"], totals["invalid"]) == (3, 3)
    assert_same_verdicts(run_dir, reference)


def test_wrong_stamp_and_silence_time_out_only_their_runs(spawn, tmp_path, reference):
    faults = {1: {"kind": "wrong_stamp", "request": 2}, 3: {"kind": "mute", "request": 4}}
    run_dir, output, peer = run_with_faulty_ca(spawn, tmp_path, faults)
    records = journal(run_dir)
    assert len(records) == 5
    check_spoiled_runs(records, [
        ("ca_timeout", "no ca/setpoint with stamp 1.000 s for run case1-0001 within 3 s"),
        ("ca_timeout", "no ca/setpoint with stamp 3.000 s for run case1-0003 within 3 s")])
    # One timed-out run is the CA system's fault on that run, not a stalled node.
    assert "stopped answering" not in output and "restarting" not in output
    assert_same_verdicts(run_dir, reference)


def two_short_runs_with(spawn, tmp_path: Path, kind: str, request: int
                        ) -> tuple[Path, list[dict]]:
    """The reliability campaign cut to two runs of 40 s, with fault ``kind`` on
    ``request`` of the first run (spoiled exactly once); its run folder and journal."""
    campaign = tmp_path / "short.yaml"
    campaign.write_text(REL_CAMPAIGN.read_text().replace("budget: 3", "budget: 2")
                        .replace("fixed: {duration: 150}",
                                 "fixed: {duration: 40, time_to_collision: 30}"))
    run_dir, _, peer = run_with_faulty_ca(spawn, tmp_path, {1: {"kind": kind, "request": request}},
                                          campaign=campaign)
    assert peer.count(f'"fault": "{kind}"') == 1, peer
    return run_dir, journal(run_dir)


def test_fallback_decisions_are_counted_journaled_and_reported(spawn, tmp_path):
    # Two short runs; in the first, the CA node's planner "fails" once and the node
    # answers with its safe fallback, flagged. The run is scored like any other.
    run_dir, records = two_short_runs_with(spawn, tmp_path, "fallback", 3)
    assert [(r["status"], r["fallbacks"]) for r in records] == [("valid", 1), ("valid", 0)]
    with open(run_dir / records[0]["mcap"], "rb") as stream:  # the official MCAP reader
        metadata = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}
    assert metadata["autosim.verdict"]["fallbacks"] == "1"
    summary = json.loads((run_dir / "summary.json").read_text())
    assert [(r["run_id"], r["fallbacks"]) for r in summary["fallback_runs"]] == \
        [("case1-0001", 1)]
    # No run keeps 1000 m from the obstacle: the first one falsifies wide_berth.
    entry = next(e for e in summary["entries"] if e["requirement"] == "wide_berth")
    assert entry["counterexample"]["run_id"] == "case1-0001"
    assert entry["counterexample"]["fallbacks"] == 1
    report = (run_dir / "report.md").read_text()
    assert "**From a run with CA fallbacks**: in 1 decision(s)" in report
    assert "| case1-0001 | case1 |" in report.split("## Runs with CA fallbacks")[1]


def test_a_message_of_another_run_is_not_recorded_in_a_run(spawn, tmp_path):
    # While run 1 is recorded, a Route and a TrafficState of the start-up probe
    # arrive (as a probe delivered late does): the run's MCAP holds only its own.
    run_dir, records = two_short_runs_with(spawn, tmp_path, "late_probe", 2)
    assert [r["status"] for r in records] == ["valid", "valid"], json.dumps(records, indent=1)
    for record in records:
        with AnyReader([run_dir / record["mcap"]]) as reader:
            run_ids = Counter(reader.deserialize(raw, c.msgtype).run_id
                              for c, _t, raw in reader.messages()
                              if c.topic in ("/sim/traffic", "/mission/route"))
        assert set(run_ids) == {record["run_id"]}, (record["run_id"], run_ids)
