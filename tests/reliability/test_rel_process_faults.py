"""Process faults during a campaign: killed, hung and lossy nodes, and a full disk.

For each fault: what the user is told (the node and the reason), what the
journal holds (never a valid record of a faulty run, so no GP is told of
one), and that the campaign recovers, or stops cleanly and resumes, to the
undisturbed campaign's verdicts (``rel_util``). The reference is
``data/rel.yaml`` run undisturbed (the ``reference`` fixture).
"""
from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from campaign_util import GATE_FAILED, RUN_CAMPAIGN, domain_of, journal, pid_of
from full_disk import can_mount_tmpfs, tmpfs_command
from rel_util import (PEERS, REL_CAMPAIGN, ROOT, assert_same_verdicts, run_dir_announced,
                      valid_outcomes, verdicts, wait_for_path, without_timings)
from test_manager.orchestration.composition import load_bench_campaign, requirement_specs
from test_manager.runs.mcap_log import open_run
from test_manager.orchestration.orchestrator import STOP_ORDER
from test_manager.analysis.gate import EXIT_BENCH_ERROR
from test_manager.analysis.report import write_report
from test_manager.orchestration.supervisor import STORAGE_ERROR_EXIT, NodeProcess, Supervisor, ros_args

pytestmark = [pytest.mark.dds, pytest.mark.slow]

NODES = {"vessel_sim": "vessel_sim.sim_node", "bcmpc_ca": "bcmpc_ca.ca_node",
         "stl_monitor": "stl_monitor.monitor_node", "test_manager": "test_manager.manager_node"}


def recording(run_dir: Path, run: int) -> Path:
    """The file of run ``run`` while it is being recorded (so: while it is out)."""
    return run_dir / "runs" / "case1" / f"case1-{run:04d}.mcap.partial"


def start_campaign(spawn, out: Path, *extra: str):
    bench = spawn("run_campaign", RUN_CAMPAIGN, "--campaign", str(REL_CAMPAIGN),
                  "--out", str(out), *extra)
    run_dir = run_dir_announced(bench)
    bench.wait_for(r"ROS domain \d+", timeout=60)
    return bench, run_dir, domain_of(bench.output())


def assert_aborted_attempts_are_marked(run_dir: Path) -> None:
    """An interrupted attempt's file, where one was finished, says so; none is left half-written."""
    for path in (run_dir / "runs").rglob("*.aborted-*.mcap"):
        assert open_run(path).recording_status == "aborted", path
    assert not list(run_dir.rglob("*.partial"))


def restart_message(node: str) -> str:
    """What the bench says when ``node`` died: a node of the worker graph restarts
    that graph alone (the manager keeps the campaign); the manager restarts all."""
    if node == "test_manager":
        return "restarting the node graph; the campaign resumes from its journal"
    return "restarting the worker graph (restart"


def kill_in_run(node: str, run_file: Path, domain: int) -> None:
    """SIGKILL ``node`` inside the run whose file is ``run_file``, however fast the
    machine: the CA node is stopped (SIGSTOP) as the file appears (the run is handed
    out), so the simulator waits at one of the run's first decisions, well inside
    its CA timeout (3 s), and cannot end the run before the kill; then it goes on."""
    ca = pid_of(NODES["bcmpc_ca"], domain, timeout=120)
    wait_for_path(run_file, timeout=180)
    os.kill(ca, signal.SIGSTOP)
    if node == "bcmpc_ca":
        os.kill(ca, signal.SIGKILL)
        return
    try:
        os.kill(pid_of(NODES[node], domain, timeout=10), signal.SIGKILL)
    finally:
        os.kill(ca, signal.SIGCONT)


@pytest.mark.parametrize("first, second", [("vessel_sim", "stl_monitor"),
                                           ("bcmpc_ca", "test_manager")])
def test_sigkill_of_nodes_mid_run_is_reported_and_recovered(first, second, spawn, tmp_path,
                                                            reference):
    """SIGKILL ``first`` in run 2 and, once the graph is back, ``second`` in run 3
    (two nodes per campaign keeps the suite short)."""
    bench, run_dir, domain = start_campaign(spawn, tmp_path / "out")
    kill_in_run(first, recording(run_dir, 2), domain)
    # The graph that lost ``first`` is gone; the next kill is in the new one.
    bench.wait_for(re.escape(restart_message(first)), timeout=120)
    kill_in_run(second, recording(run_dir, 3), domain)
    assert bench.wait(timeout=300) == GATE_FAILED, bench.output()
    output = bench.output()
    for node in (first, second):
        assert f"node {node} exited unexpectedly with code -9" in output
    restarts = [restart_message(node) for node in (first, second)]
    for message in restarts:
        assert output.count(message) == restarts.count(message), message
    # The killed attempts left no journal line: the journal is the undisturbed one.
    assert without_timings(journal(run_dir)) == without_timings(journal(reference))
    assert_same_verdicts(run_dir, reference)
    assert_aborted_attempts_are_marked(run_dir)


def test_hung_ca_node_is_taken_for_stalled_and_the_graph_restarted(spawn, tmp_path, reference):
    bench, run_dir, domain = start_campaign(spawn, tmp_path / "out")
    pid = pid_of(NODES["bcmpc_ca"], domain, timeout=120)
    wait_for_path(recording(run_dir, 2), timeout=180)
    os.kill(pid, signal.SIGSTOP)  # alive, but answers nothing any more (from run 2 on)
    assert bench.wait(timeout=300) == GATE_FAILED, bench.output()
    output = bench.output()
    records = journal(run_dir)
    stalled = [r for r in records if r["status"] == "invalid"]
    # Two CA_TIMEOUT runs in a row (the point and its retry), then the restart.
    assert [r["end_reason"] for r in stalled] == ["ca_timeout", "ca_timeout"]
    assert stalled[0]["parameters"] == stalled[1]["parameters"]
    first = records.index(stalled[0])
    assert records[first + 1] == stalled[1]
    assert (f"the CA node stopped answering: runs {stalled[0]['run_id']}, "
            f"{stalled[1]['run_id']} got no ca/setpoint") in output
    assert "restarting the node graph" in output
    assert all(r["status"] == "valid" and r["end_reason"] == "completed"
               for r in records if r not in stalled)
    # Before the hang the campaign is the undisturbed one; the stalled point is
    # excluded (invalid twice), so the search goes on elsewhere to its budget.
    assert valid_outcomes(run_dir)[:first] == valid_outcomes(reference)[:first]
    summary = {(e["case"], e["requirement"]): e for e in
               json.loads((run_dir / "summary.json").read_text())["entries"]}
    assert stalled[0]["parameters"] in [x["point"] for x in summary["case1", "safety"]["excluded"]]
    assert summary["case1", "safety"]["simulations"] == 3


def test_hung_simulator_is_taken_for_a_stalled_campaign_and_recovered(spawn, tmp_path,
                                                                      reference):
    """The simulator hangs mid-run (SIGSTOP): no run finishes, so after the stall
    timeout the graph is restarted; the hung run was never journaled."""
    bench, run_dir, domain = start_campaign(spawn, tmp_path / "out", "--stall-timeout", "8")
    pid = pid_of(NODES["vessel_sim"], domain, timeout=120)
    wait_for_path(recording(run_dir, 2), timeout=180)
    os.kill(pid, signal.SIGSTOP)  # as run 2 is handed out: before it can end
    assert bench.wait(timeout=300) == GATE_FAILED, bench.output()
    output = bench.output()
    assert "no run finished in 8 s: the campaign is stalled; last lines of each node:" in output
    assert "--- vessel_sim" in output and "restarting the node graph" in output
    assert without_timings(journal(run_dir)) == without_timings(journal(reference))
    assert_same_verdicts(run_dir, reference)
    assert_aborted_attempts_are_marked(run_dir)


def test_monitor_that_loses_a_sample_makes_the_run_invalid(ros_domain, tmp_path, reference):
    """A monitor that misses sample 40 of the first run (DDS lost it): that run is
    journaled invalid with the reason, never told to a GP, and run again."""
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    campaign = run_dir / "campaign.yaml"
    shutil.copyfile(REL_CAMPAIGN, campaign)
    config = load_bench_campaign(campaign)
    env = dict(ros_domain.env(), PYTHONUNBUFFERED="1")
    supervisor = Supervisor(env, run_dir / "logs", cwd=ROOT)
    try:
        supervisor.start("test_manager", "test_manager.manager_node", {
            "campaign": str(campaign), "run_dir": str(run_dir), "resume": False, "ca": "bcmpc"})
        supervisor.nodes["stl_monitor"] = NodeProcess(
            "stl_monitor", [sys.executable, str(PEERS / "lossy_monitor.py"), "1", "40",
                            *ros_args({"requirements": json.dumps(requirement_specs(config))})],
            env, run_dir / "logs" / "stl_monitor.log", ROOT)
        supervisor.start("bcmpc_ca", "bcmpc_ca.ca_node")
        supervisor.start("vessel_sim", "vessel_sim.sim_node", {
            "sample_period": config.sim.sample_period, "ca_period": config.sim.ca_period,
            "ca_timeout": config.sim.ca_timeout})
        code = supervisor.wait("test_manager", timeout=240)
        logs = {name: node.tail(30) for name, node in supervisor.nodes.items()}
    finally:
        supervisor.stop(STOP_ORDER)
    assert code == 0, logs
    assert '"dropped": "case1-0001", "sample": 40' in logs["stl_monitor"]
    records = journal(run_dir)
    lossy = records[0]
    assert lossy["status"] == "invalid" and lossy["robustness"] == {}
    # Sample 40 was in the batch of the samples since the previous batch (every
    # 10 s of simulation time: samples 21-40), so the next batch's first sample
    # arrived where sample 21 was expected.
    assert lossy["reason"] == ("sample 41 arrived where sample 21 was expected "
                               "(a truth batch was lost or reordered)")
    assert records[1]["parameters"] == lossy["parameters"] and records[1]["status"] == "valid"
    # The recorder heard every sample: the loss was the monitor's, and the file shows it.
    truth = sum(len(m.stamps) for _t, _l, m in
                open_run(run_dir / lossy["mcap"]).messages(["/sim/truth"]))
    assert truth == records[1]["samples"] == 301
    write_report(run_dir, backend="dds")
    assert_same_verdicts(run_dir, reference)


def test_stopping_a_hung_node_does_not_wait_out_the_grace_period(tmp_path):
    """A SIGSTOPped node acts on SIGTERM once continued: it ends by its own handler
    at once, instead of being SIGKILLed after the grace period."""
    node = NodeProcess("hung", [sys.executable, "-c", textwrap.dedent("""
        import signal, sys, time
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(7))
        print("READY", flush=True)
        time.sleep(60)
    """)], dict(os.environ, PYTHONUNBUFFERED="1"), tmp_path / "hung.log")
    deadline = time.monotonic() + 30
    while "READY" not in node.output():
        assert time.monotonic() < deadline and node.poll() is None, node.output()
        time.sleep(0.02)
    node.send(signal.SIGSTOP)
    started = time.monotonic()
    assert node.stop(grace=20) == 7
    assert time.monotonic() - started < 10  # well inside the grace period


# Builds the real ManagerNode, gives its core a finished run (END and verdict), and
# makes the journal's write fail as on a full disk.
JOURNAL_FAILURE = textwrap.dedent("""
    import json, sys
    import rclpy
    campaign, run_dir = sys.argv[1], sys.argv[2]
    rclpy.init(args=["--ros-args", "-p", f"campaign:={campaign}", "-p",
                     f"run_dir:={run_dir}", "-p", "record:=false", "-p", "ca:=bcmpc"])
    from test_manager.manager_node import ManagerNode
    from test_manager.runs.manager import MonitorVerdict, RunEnd
    core = ManagerNode().core
    run = core.serve("/").run
    core.started("/", run.run_id)
    core.ended("/", RunEnd(run.run_id, "completed", 301))
    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")
    core.session.journal.append = full_disk
    core.verdict("/", MonitorVerdict(run.run_id, True, {"safety": 0.5, "wide_berth": -1.0},
                                     "", 301))
    print(json.dumps({"exit_code": core.exit_code, "finished": core.finished,
                      "outstanding": bool(core.session.outstanding),
                      "journaled": len(core.session.journal.records)}))
""")


def test_journal_that_cannot_be_written_stops_the_manager_cleanly(tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    shutil.copyfile(REL_CAMPAIGN, run_dir / "campaign.yaml")
    script = tmp_path / "journal_failure.py"
    script.write_text(JOURNAL_FAILURE)
    result = subprocess.run([sys.executable, str(script), str(run_dir / "campaign.yaml"),
                             str(run_dir)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    outcome = json.loads(result.stdout.splitlines()[-1])
    assert outcome == {"exit_code": STORAGE_ERROR_EXIT, "finished": True, "outstanding": True,
                       "journaled": 0}
    assert ("run case1-0001 cannot be recorded or journaled in " f"{run_dir}: [Errno 28] No "
            "space left on device; it is not journaled, and the campaign stops") in result.stderr


def test_run_folder_that_cannot_take_run_files_stops_the_campaign(tmp_path):
    """``runs`` is a file, so no run file can be made: the campaign stops at once,
    saying where and why, without a traceback and without a journaled run."""
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    shutil.copyfile(REL_CAMPAIGN, run_dir / "campaign.yaml")
    (run_dir / "runs").write_text("in the way\n")
    result = subprocess.run([sys.executable, str(RUN_CAMPAIGN), "--resume", str(run_dir)],
                            capture_output=True, text=True, timeout=300, cwd=ROOT)
    output = result.stdout + result.stderr
    assert result.returncode == EXIT_BENCH_ERROR, output
    assert "Traceback" not in output
    assert f"the test manager cannot write to the run folder {run_dir}" in result.stderr
    assert "run case1-0001 cannot be recorded or journaled" in result.stderr
    assert "restarting" not in output  # a restart cannot make the folder writable
    assert journal(run_dir) == []


# Runs inside a user + mount namespace on a 2 MiB tmpfs: ballast leaves FREE
# bytes, enough for the first run's files but not the second run's MCAP file;
# then the ballast goes (the user frees space) and the campaign is resumed.
DISK_FULL_DRIVER = textwrap.dedent("""
    import json, os, re, shutil, subprocess, sys
    from pathlib import Path
    mount, campaign, keep = Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3])
    FREE = 140 * 1024
    stat = os.statvfs(mount)
    (mount / "ballast").write_bytes(b"x" * (stat.f_bavail * stat.f_frsize - FREE))
    def campaign_run(*args):
        result = subprocess.run([sys.executable, {run_campaign!r}, *args],
                                capture_output=True, text=True, timeout=300)
        return {{"code": result.returncode, "stdout": result.stdout, "stderr": result.stderr}}
    first = campaign_run("--campaign", campaign, "--out", str(mount / "out"))
    run_dir = Path(re.search(r"\\) in (\\S+)", first["stdout"]).group(1))
    (mount / "ballast").unlink()
    after_failure = sorted(str(p.relative_to(run_dir)) for p in run_dir.rglob("*"))
    journal_after_failure = (run_dir / "journal.jsonl").read_text()
    resumed = campaign_run("--resume", str(run_dir))
    shutil.copytree(run_dir, keep)
    print(json.dumps({{"first": first, "resumed": resumed, "after_failure": after_failure,
                      "journal_after_failure": journal_after_failure}}))
""")


@pytest.mark.skipif(not can_mount_tmpfs(), reason="cannot mount a tmpfs in a user namespace")
def test_full_disk_while_recording_stops_cleanly_and_resumes(tmp_path, reference):
    mount, keep = tmp_path / "tiny", tmp_path / "kept"
    mount.mkdir()
    driver = tmp_path / "driver.py"
    driver.write_text(DISK_FULL_DRIVER.format(run_campaign=RUN_CAMPAIGN))
    result = subprocess.run(
        tmpfs_command(mount, "2m", f"exec {sys.executable} {driver} {mount} {REL_CAMPAIGN} {keep}"),
        capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
    outcome = json.loads(result.stdout.splitlines()[-1])
    first, resumed = outcome["first"], outcome["resumed"]
    # Told plainly, no traceback, how to go on; exit 3 (the bench broke).
    assert first["code"] == EXIT_BENCH_ERROR, first
    assert "Traceback" not in first["stdout"] + first["stderr"]
    assert "cannot write to the run folder" in first["stderr"]
    assert "No space left on device" in first["stderr"]
    assert "--resume" in first["stderr"]
    # Run 1 is journaled; run 2, whose file could not be written, is not, and
    # leaves no file that could pass for its recording.
    records = [json.loads(line) for line in outcome["journal_after_failure"].splitlines()[1:]]
    assert [r["run_id"] for r in records] == ["case1-0001"]
    assert not [p for p in outcome["after_failure"] if "case1-0002" in p]
    assert "summary.json" not in outcome["after_failure"]
    # Space freed, resumed: the undisturbed campaign, exactly.
    assert resumed["code"] == GATE_FAILED, resumed
    assert without_timings(journal(keep)) == without_timings(journal(reference))
    assert verdicts(keep) == verdicts(reference)
