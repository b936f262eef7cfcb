"""Whole campaigns through scripts/run_campaign.py: four node processes over DDS.

Every campaign here runs in a ROS domain that run_campaign.py locks for
itself, with localhost-only discovery, and is checked with independent
readers (rosbags for the MCAP files, plain JSON for the journal).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import pytest
from rosbags.highlevel import AnyReader

from campaign_util import (E2E_CAMPAIGN, ROOT, campaign_args, domain_of, journal, node_pids,
                           run_dir_of)

FINE_CAMPAIGN = ROOT / "tests" / "data" / "e2e_fine.yaml"

pytestmark = [pytest.mark.dds, pytest.mark.slow]


def _run(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    result = subprocess.run([sys.executable, *campaign_args(*args)], cwd=ROOT,
                            capture_output=True, text=True, timeout=timeout)
    return result


@pytest.fixture(scope="module")
def dds_campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("dds")
    result = _run("--campaign", str(E2E_CAMPAIGN), "--out", str(out))
    assert result.returncode == 0, result.stdout + result.stderr
    return run_dir_of(result.stdout), result.stdout


def test_campaign_reaches_verdicts_and_journals_every_run(dds_campaign):
    run_dir, output = dds_campaign
    records = journal(run_dir)
    assert len(records) == 3
    assert [r["run_id"] for r in records] == ["case1-0001", "case1-0002", "case1-0003"]
    assert all(r["status"] == "valid" for r in records)
    summary = json.loads((run_dir / "summary.json").read_text())
    verdicts = {(e["case"], e["requirement"]): e["verdict"] for e in summary["entries"]}
    # No run keeps 1000 m from the obstacle, so the user requirement falls at once.
    assert verdicts[("case1", "wide_berth")] == "FALSIFIED"
    assert verdicts[("case1", "safety")] in ("INCONCLUSIVE", "VERIFIED")
    assert "FALSIFIED" in output and "report:" in output


def test_every_run_file_is_read_by_an_independent_reader(dds_campaign):
    run_dir, _ = dds_campaign
    for record in journal(run_dir):
        path = run_dir / record["mcap"]
        with AnyReader([path]) as reader:
            topics = {c.topic: c for c in reader.connections}
            assert {"/sim/traffic", "/ca/setpoint", "/monitor/verdict",
                    "/sim/run_event", "/mission/route"} <= set(topics)
            counts: dict[str, int] = {}
            for connection, _t, raw in reader.messages():
                msg = reader.deserialize(raw, connection.msgtype)
                counts[connection.topic] = counts.get(connection.topic, 0) + 1
                if connection.topic == "/monitor/verdict":
                    verdict = msg
            assert counts["/sim/traffic"] == record["samples"]
            assert dict(zip(verdict.requirement_names, verdict.robustness)) == record["robustness"]
            assert all(c.ext.offered_qos_profiles for c in reader.connections)


def test_summary_and_figures_match_the_journal(dds_campaign):
    run_dir, _ = dds_campaign
    summary = json.loads((run_dir / "summary.json").read_text())
    records = journal(run_dir)
    assert summary["totals"]["runs"] == len(records)
    for entry in summary["entries"]:
        # A verifier stops observing once it has a verdict.
        expected = entry["decided_at"] if entry["verdict"] == "FALSIFIED" else len(records)
        assert entry["simulations"] == expected
        observed = [r["robustness"][entry["requirement"]] for r in records[:expected]]
        assert entry["min_observed"]["robustness"] == min(observed)
        assert entry["figures"]
        for figure in entry["figures"]:
            assert (run_dir / figure).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (run_dir / "report.md").is_file()


def test_direct_backend_gives_identical_robustness(dds_campaign, tmp_path):
    run_dir, _ = dds_campaign
    result = _run("--campaign", str(E2E_CAMPAIGN), "--out", str(tmp_path), "--backend", "direct")
    assert result.returncode == 0, result.stdout + result.stderr
    direct = journal(run_dir_of(result.stdout))
    dds = journal(run_dir)
    assert [(r["parameters"], r["robustness"], r["samples"]) for r in direct] == \
           [(r["parameters"], r["robustness"], r["samples"]) for r in dds]


def test_direct_backend_gives_identical_robustness_at_a_tenth_of_a_second(tmp_path):
    journals = []
    for backend in ("dds", "direct"):
        result = _run("--campaign", str(FINE_CAMPAIGN), "--out", str(tmp_path / backend),
                      "--backend", backend)
        assert result.returncode == 0, result.stdout + result.stderr
        journals.append(journal(run_dir_of(result.stdout)))
    dds, direct = journals
    assert len(dds) == 2 and all(r["status"] == "valid" for r in dds)
    assert all(r["samples"] == 401 for r in dds)  # 40 s at 0.1 s
    assert [(r["parameters"], r["robustness"], r["samples"]) for r in direct] == \
           [(r["parameters"], r["robustness"], r["samples"]) for r in dds]


def test_a_requirement_looking_beyond_the_runs_is_refused_before_any_node_starts(tmp_path):
    # Case 1's runs last 300 s; "eventually[400, 500]" would have an empty window in
    # every run (robustness -inf). Refused at load: one line, exit 2, nothing started.
    campaign = tmp_path / "late.yaml"
    campaign.write_text(E2E_CAMPAIGN.read_text()
                        .replace('name: wide_berth\n    formula: "always (d >= 1000)"',
                                 'name: late\n    formula: "eventually[400, 500] (d >= 50)"')
                        .replace("    fixed: {duration: 150}\n", ""))
    out = tmp_path / "out"
    result = _run("--campaign", str(campaign), "--out", str(out), timeout=120)
    assert result.returncode == 2, result.stdout + result.stderr
    assert result.stderr.splitlines() == [
        "run_campaign: cases[0]: requirement 'late' looks 500 s ahead (its temporal horizon), "
        "but case 'case1' runs only 300 s, so a window would be empty in every run; shorten "
        "the requirement's windows or give the case a longer duration"]
    assert result.stdout == "" and not out.exists()


def test_external_ca_node_in_each_worker_namespace(spawn, tmp_path):
    """Two worker graphs: the bench waits for one instance of the user's node per
    namespace, says which one still misses it, then runs the campaign on both."""
    bench = spawn("run_campaign", *campaign_args("--campaign", str(E2E_CAMPAIGN), "--out",
                                                 str(tmp_path), "--ca", "external",
                                                 "--workers", "2", "--ca-wait-timeout", "120"))
    bench.wait_for("waiting for your CA node: start one in each worker namespace", timeout=120)
    domain = domain_of(bench.output())
    for namespace in ("/w0", "/w1"):
        assert f"your_ca_node.py --ros-args -r __ns:={namespace}" in bench.output()
    spawn("simple_ca_w0", str(ROOT / "examples" / "simple_ca_node.py"), "--ros-args", "-r",
          "__ns:=/w0", env={"ROS_DOMAIN_ID": str(domain)})
    bench.wait_for(r"CA nodes found in 1 of 2 namespaces; still missing: /w1", timeout=120)
    spawn("simple_ca_w1", str(ROOT / "examples" / "simple_ca_node.py"), "--ros-args", "-r",
          "__ns:=/w1", env={"ROS_DOMAIN_ID": str(domain)})
    assert bench.wait(timeout=300) == 0, bench.output()
    assert "CA nodes found in all 2 namespaces; starting the simulators" in bench.output()
    records = journal(run_dir_of(bench.output()))
    assert len(records) == 3 and all(r["status"] == "valid" for r in records)


def test_killed_ca_node_is_reported_and_the_campaign_recovers(spawn, tmp_path):
    bench = spawn("run_campaign", *campaign_args("--campaign", str(E2E_CAMPAIGN), "--out",
                                                 str(tmp_path)))
    bench.wait_for(r"case1/safety: 1 sims", timeout=180)
    domain = domain_of(bench.output())
    pids = node_pids("bcmpc_ca.ca_node", domain)
    assert len(pids) == 1, pids
    os.kill(pids[0], signal.SIGKILL)
    assert bench.wait(timeout=400) == 0, bench.output()
    assert "node bcmpc_ca exited unexpectedly" in bench.output()
    records = journal(run_dir_of(bench.output()))
    run_ids = [r["run_id"] for r in records]
    assert len(run_ids) == len(set(run_ids))
    assert sum(r["status"] == "valid" for r in records) == 3


def test_interrupted_campaign_resumes_without_repeating_a_run(spawn, tmp_path):
    bench = spawn("run_campaign", *campaign_args("--campaign", str(E2E_CAMPAIGN), "--out",
                                                 str(tmp_path)))
    bench.wait_for(r"case1/safety: 1 sims", timeout=180)
    bench.popen.send_signal(signal.SIGINT)
    assert bench.wait(timeout=120) == 130, bench.output()
    assert "--resume" in bench.output()
    run_dir = run_dir_of(bench.output())
    before = journal(run_dir)
    assert 1 <= len(before) < 3
    for path in (run_dir / "runs").rglob("*.mcap"):
        with AnyReader([path]) as reader:  # finished, valid files only (aborted ones too)
            list(reader.messages())
    assert not list(run_dir.rglob("*.partial"))

    result = _run("--resume", str(run_dir))
    assert result.returncode == 0, result.stdout + result.stderr
    after = journal(run_dir)
    assert after[:len(before)] == before
    assert len(after) == 3 and len({r["run_id"] for r in after}) == 3
