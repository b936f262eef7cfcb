"""N simulations at once: the direct backend on Ray, the ground truths, and N worker graphs over DDS.

One local Ray of 2 CPUs is started for the module and shut down after it;
the campaign scripts join it with ``--ray-address`` (so its start-up is paid
once, and the join path with the bench's environment as ``runtime_env`` is
the one tested). Random delays are injected into the workers with
``AUTOSIM_INJECT_DELAY``, so that results come back in other orders.

Over DDS, the same campaign runs on two worker graphs (/w0, /w1) under one
test manager: its journal must be the direct backend's, every run recorded
once in its worker's topics; a killed simulator, Ctrl-C and resume, and a
worker on another "host" (a network namespace joined by a veth pair) must
all leave that same journal.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

import campaign_texts as texts
from campaign_util import (ROOT, RUN_CAMPAIGN, checkout, domain_of, exit_code, journal,
                           node_pids, run_dir_of, wait_for_text)
from test_manager.studies import ground_truth as gt
from test_manager.cli import ground_truth as ground_truth_cli
from test_manager.cli import run_campaign, run_worker
from test_manager.orchestration.composition import load_bench_campaign
from test_manager.runs.journal import Journal
from test_manager.orchestration.pool import INJECT_DELAY, PoolError, init_ray, injected_delay
from test_manager.orchestration.isolation import (LOCALHOST, Network, fastdds_profile,
                                                  network_mode, participant_range, profile_file)
from test_manager.orchestration.workers import (WorkerConfigError, check_worker_config,
                                                worker_config)
from test_manager.orchestration.supervisor import NodeProcess
from test_manager.runs.mcap_log import open_run

WORKERS_CAMPAIGN = ROOT / "tests" / "data" / "workers.yaml"
TINY_GROUND_TRUTH = texts.campaign(
    "tiny", mode="shared", budget=10, requirements=["safety", "mission", "colreg"],
    cases=[texts.radial(-40, 40, 20, 10, name="case1",
                        fixed={"duration": 50, "time_to_collision": 40})])


@pytest.fixture(scope="module")
def ray_address():
    import ray

    init_ray(2)
    try:
        yield ray.get_runtime_context().gcs_address
    finally:
        ray.shutdown()


def without_timings(records):
    return [{k: v for k, v in r.items() if k != "timings"} for r in records]


def summary_verdicts(run_dir):
    summary = json.loads((run_dir / "summary.json").read_text())
    return {(e["case"], e["requirement"]): (e["verdict"], e["simulations"])
            for e in summary["entries"]}


def campaign(*args, delay_seed, timeout=240.0):
    env = {**os.environ, INJECT_DELAY: f"0.3:{delay_seed}"}
    return subprocess.run([sys.executable, RUN_CAMPAIGN, *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_injected_delays_are_seeded_per_run():
    delays = [injected_delay(f"case1-{k:04d}", "0.3:1") for k in range(1, 40)]
    assert all(0.0 <= d < 0.3 for d in delays) and len(set(delays)) == len(delays)
    assert delays[0] == injected_delay("case1-0001", "0.3:1")
    assert delays[0] != injected_delay("case1-0001", "0.3:2")
    assert injected_delay("case1-0001", None) == 0.0
    with pytest.raises(PoolError, match="MAX_S:SEED"):
        injected_delay("case1-0001", "0.3")


@pytest.mark.slow
def test_ground_truth_on_two_ray_workers_equals_one_worker(tmp_path, ray_address, capsys):
    campaign_file = tmp_path / "tiny.yaml"
    campaign_file.write_text(TINY_GROUND_TRUTH)
    truths = {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        assert ground_truth_cli.main(["case1", "--campaign", str(campaign_file), "--out",
                                      str(out), "--workers", str(workers), "--checkpoint", "2"],
                                     checkout()) == 0
        truths[workers] = gt.load(out / "case1.npz")
    assert "5 to simulate with 2 worker(s)" in capsys.readouterr().err
    one, two = truths[1], truths[2]
    assert two.metadata["info"]["workers"] == 2 and one.complete and two.complete
    for field in ("robustness", "valid", "end_reason", "samples"):
        np.testing.assert_array_equal(getattr(two, field), getattr(one, field))
    assert two.case == one.case


def direct_args(ray_address):
    return ("--campaign", str(WORKERS_CAMPAIGN), "--backend", "direct", "--workers", "2",
            "--ray-address", ray_address)


@pytest.fixture(scope="module")
def direct_reference(ray_address, tmp_path_factory):
    """The run folder of workers.yaml on 2 Ray workers, under random delays."""
    first = campaign(*direct_args(ray_address), "--out", str(tmp_path_factory.mktemp("direct")),
                     delay_seed=1)
    assert first.returncode == 0, first.stdout + first.stderr
    return run_dir_of(first.stdout)


@pytest.mark.slow
def test_two_workers_give_one_journal_under_random_delays_and_ctrl_c_resumes_it(
        tmp_path, spawn, ray_address, direct_reference):
    common = direct_args(ray_address)
    reference = direct_reference
    expected = journal(reference)
    assert json.loads((reference / "journal.jsonl").read_text().splitlines()[0])["workers"] == 2
    assert len(expected) >= 6 and {r["status"] for r in expected} <= {"valid", "cancelled"}

    # The same campaign with other delays, interrupted with Ctrl-C, then resumed
    # with others again: every journaled run is as in the first, in the same order.
    # With these delays run 4 (0.2 s) finishes about 1.8 s before run 3 (2.0 s),
    # and waits for it: Ctrl-C then, and the bench finishes run 3 to journal both.
    assert [round(injected_delay(f"case1-{k:04d}", "2.0:4"), 2) for k in (3, 4)] == [1.98, 0.17]
    bench = spawn("run_campaign", RUN_CAMPAIGN, *common, "--out", str(tmp_path / "b"),
                  env={INJECT_DELAY: "2.0:4"})
    bench.wait_for(r"case1-0004: finished; it is journaled after", timeout=180)
    bench.popen.send_signal(signal.SIGINT)
    assert bench.wait(timeout=120) == 130, bench.output()
    assert "interrupted: finishing 1 run(s) in flight that 1 finished run(s)" in bench.output()
    assert "--resume" in bench.output()
    run_dir = run_dir_of(bench.output())
    interrupted = journal(run_dir)
    assert [r["run_id"] for r in interrupted][-2:] == ["case1-0003", "case1-0004"]
    assert len(interrupted) < len(expected)
    assert without_timings(interrupted) == without_timings(expected[:len(interrupted)])

    resumed = campaign("--resume", str(run_dir), "--backend", "direct", "--ray-address",
                       ray_address, delay_seed=3)
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    assert f"resumed: replayed {len(interrupted)} journaled runs" in resumed.stdout
    assert "warning" not in resumed.stdout
    assert without_timings(journal(run_dir)) == without_timings(expected)
    assert summary_verdicts(run_dir) == summary_verdicts(reference)


@pytest.mark.parametrize("args, message", [
    (["--workers", "0", "--backend", "direct"], "--workers must be >= 1"),
    (["--ray-address", "127.0.0.1:6379"], "--ray-address needs --backend direct"),
    (["--workers", "2", "--remote-workers", "3"], "--remote-workers 3 exceeds --workers 2"),
    (["--remote-workers", "-1"], "--remote-workers must be >= 0"),
    (["--backend", "direct", "--workers", "2", "--remote-workers", "1"],
     "--remote-workers needs --backend dds"),
    (["--backend", "direct", "--peers", "10.0.0.2"], "--interface and --peers need --backend dds"),
    (["--remote-wait-timeout", "0"], "--remote-wait-timeout must be > 0"),
])
def test_worker_options_are_checked(args, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        run_campaign.parse_args(args, checkout())
    assert exit_.value.code == 2 and message in capsys.readouterr().err


def test_a_journal_of_two_workers_resumes_only_with_two(tmp_path, capsys):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "campaign.yaml").write_bytes(WORKERS_CAMPAIGN.read_bytes())
    config = load_bench_campaign(WORKERS_CAMPAIGN)
    Journal.open(run_dir / "journal.jsonl", config.fingerprint(), campaign=config.name,
                 workers=2).close()
    assert run_campaign.main(["--resume", str(run_dir), "--backend", "direct", "--workers", "1"],
                             checkout()) == 2
    assert "written with 2 worker(s), not --workers 1" in capsys.readouterr().err
    assert run_campaign.main(["--resume", str(run_dir), "--remote-workers", "3"],
                             checkout()) == 2
    assert "--remote-workers 3 exceeds the campaign's 2 worker(s)" in capsys.readouterr().err


def test_network_mode_profile_binds_one_address_and_names_its_peers():
    where = network_mode("lo", ["127.0.0.2", "localhost"])
    assert where == Network("127.0.0.1", ("127.0.0.2",), "lo")  # itself is no peer
    profile = fastdds_profile(where, participant_range(16))
    assert profile.count("<address>127.0.0.1</address>") == 4  # bind, meta, default, peer
    assert "<address>127.0.0.2</address>" in profile and "0.0.0.0" not in profile
    assert "<maxInitialPeersRange>64</maxInitialPeersRange>" in profile
    assert participant_range(2) == 32
    assert profile_file(where, 64) != profile_file(LOCALHOST, 32)
    assert network_mode(None, ["127.0.0.1"]).localhost  # the route to a peer picks lo


@pytest.mark.parametrize("args, message", [
    (["--interface", "nosuchif0"], "run_campaign: --interface nosuchif0: no such network "
                                   "interface (this host has: "),
    (["--interface", "192.0.2.254"], "run_campaign: --interface 192.0.2.254: not an IPv4 "
                                     "address of this host"),
    (["--peers", "no-such-host.invalid"], "run_campaign: --peers no-such-host.invalid: not an "
                                          "IPv4 address, and the host name does not resolve"),
])
def test_network_options_are_refused_in_one_line_before_anything_is_written(
        args, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert run_campaign.main([*args, "--out", str(out)], checkout()) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and len(err.splitlines()) == 1, err
    assert not out.exists()


@pytest.mark.parametrize("args, message", [
    (["--namespace", "w1", "--domain-id", "5"], "--namespace 'w1' is not a ROS namespace"),
    (["--namespace", "/w1", "--domain-id", "5", "--wait-timeout", "0"],
     "--wait-timeout must be > 0"),
])
def test_worker_script_options_are_checked(args, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        run_worker.parse_args(args)
    assert exit_.value.code == 2 and message in capsys.readouterr().err


def test_a_worker_without_a_bench_gives_up_with_a_reason(tmp_path):
    result = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "run_worker.py"), "--namespace", "/w1",
         "--domain-id", "231", "--wait-timeout", "1", "--logs", str(tmp_path)],
        cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert result.returncode == 1, result.stdout + result.stderr
    assert result.stderr.splitlines() == [
        "run_worker: no campaign's bench heard in ROS domain 231 within 1 s (discovery and "
        "transports on localhost only); is run_campaign.py running with --remote-workers, "
        "and do --interface/--peers reach it?"]
    bad = run_worker.main(["--namespace", "/w1", "--domain-id", "500"], checkout())
    assert bad == 2


def test_a_worker_takes_only_a_remote_namespace_of_the_bench_s_campaign():
    config = load_bench_campaign(WORKERS_CAMPAIGN)
    text = json.dumps(worker_config(config, "bcmpc", ["/w0", "/w1", "/w2"], ["/w2"]))
    assert set(check_worker_config(text, "/w2")["nodes"]) == {"stl_monitor", "bcmpc_ca",
                                                                "vessel_sim"}
    with pytest.raises(WorkerConfigError, match=r"/w5 is not a worker of campaign 'workers' "
                                                r"\(its workers: /w0, /w1, /w2\)"):
        check_worker_config(text, "/w5")
    with pytest.raises(WorkerConfigError, match="/w0 is a worker the bench of campaign "
                                                "'workers' starts itself; the workers it waits "
                                                "for: /w2"):
        check_worker_config(text, "/w0")
    with pytest.raises(WorkerConfigError, match="not the bench's"):
        check_worker_config('{"nodes": {}}', "/w2")
    external = worker_config(config, "external", ["/w0", "/w1"], ["/w1"])
    assert "bcmpc_ca" not in external["nodes"]


# --- N worker graphs over DDS ------------------------------------------------------------

def dds_campaign(*args, timeout=300.0):
    return subprocess.run([sys.executable, RUN_CAMPAIGN, *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def comparable(records):
    """Journal records without what depends on the backend or the clock."""
    return [{k: v for k, v in r.items() if k not in ("timings", "mcap")} for r in records]


def recorded_runs(run_dir):
    """Per MCAP file of the run folder: its name, worker, recording status, topics,
    the run id of each sample of its truth batches (read with rosbags) and its verdict."""
    found = {}
    for path in sorted((run_dir / "runs").rglob("*.mcap")):
        log = open_run(path)
        with AnyReader([path]) as reader:
            topics = {c.topic for c in reader.connections}
            traffic, verdict = [], None
            for connection, _t, raw in reader.messages():
                if connection.topic.endswith("/sim/truth"):
                    batch = reader.deserialize(raw, connection.msgtype)
                    traffic.extend([batch.run_id] * len(batch.stamps))
                elif connection.topic.endswith("/monitor/verdict"):
                    verdict = reader.deserialize(raw, connection.msgtype)
        found[path.name] = {"worker": log.metadata["autosim.run"]["worker"],
                            "status": log.recording_status, "topics": topics,
                            "traffic": traffic, "verdict": verdict}
    return found


def assert_recorded_once(run_dir, records):
    """Every journaled run has one completed file, of its worker's topics only, holding
    its own samples and verdict; other files are marked aborted attempts."""
    files = recorded_runs(run_dir)
    for record in records:
        name = f"{record['run_id']}.mcap"
        assert record["mcap"] == f"runs/case1/{name}"
        run = files.pop(name)
        namespace = run["worker"]
        assert namespace in ("/w0", "/w1") and run["status"] == "completed"
        assert all(topic.startswith(namespace + "/") for topic in run["topics"]), run["topics"]
        assert run["traffic"] == [record["run_id"]] * record["samples"]
        assert dict(zip(run["verdict"].requirement_names, run["verdict"].robustness)) == \
            record["robustness"]
    assert all(".aborted-" in name and run["status"] == "aborted"
               for name, run in files.items()), files
    assert not list(run_dir.rglob("*.partial"))
    return files


def _ip(*args, check=True):
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=check)


@pytest.fixture(scope="module")
def two_hosts():
    """Two network namespaces joined by a veth pair, standing in for two hosts:
    {"manager": (namespace, interface, address), "worker": (...)}, removed at the
    end; None (and a loud reason) where network namespaces cannot be made."""
    if shutil.which("ip") is None:
        yield None, "iproute2 ('ip') is missing"
        return
    tag = f"as{os.getpid() % 100000}"
    hosts = {"manager": (f"{tag}m", f"{tag}vm", "10.213.77.1"),
             "worker": (f"{tag}w", f"{tag}vw", "10.213.77.2")}
    made = []
    try:
        for namespace, _, _ in hosts.values():
            created = _ip("netns", "add", namespace, check=False)
            if created.returncode != 0:
                yield None, f"cannot create a network namespace ({created.stderr.strip()})"
                return
            made.append(namespace)
        (ns_m, if_m, _), (ns_w, if_w, _) = hosts["manager"], hosts["worker"]
        _ip("link", "add", if_m, "netns", ns_m, "type", "veth", "peer", "name", if_w,
            "netns", ns_w)
        for namespace, interface, address in hosts.values():
            _ip("-n", namespace, "addr", "add", f"{address}/24", "dev", interface)
            _ip("-n", namespace, "link", "set", interface, "up")
            _ip("-n", namespace, "link", "set", "lo", "up")
        yield hosts, ""
    finally:
        for namespace in made:  # deleting a namespace deletes its end of the veth pair
            _ip("netns", "del", namespace, check=False)


def received_bytes(namespace, interface):
    stats = json.loads(_ip("-j", "-s", "-n", namespace, "link", "show", interface).stdout)
    return stats[0]["stats64"]["rx"]["bytes"]


@pytest.fixture(scope="module")
def dds_reference(tmp_path_factory, two_hosts):
    """workers.yaml on two worker graphs over DDS, undisturbed: its run folder and,
    where network namespaces can be made, what the two-host run showed. Then the
    test manager and /w0 run in one namespace, /w1 (scripts/run_worker.py) in the
    other, as on two hosts; else both workers run on this host."""
    out = tmp_path_factory.mktemp("dds")
    hosts, _ = two_hosts
    if hosts is None:
        result = dds_campaign("--campaign", str(WORKERS_CAMPAIGN), "--workers", "2",
                              "--out", str(out))
        assert result.returncode == 0, result.stdout + result.stderr
        assert "2 worker graphs: /w0, /w1" in result.stdout
        return run_dir_of(result.stdout), None
    (ns_m, if_m, _), (ns_w, if_w, _) = hosts["manager"], hosts["worker"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    bench = NodeProcess("run_campaign", [
        "ip", "netns", "exec", ns_m, sys.executable, RUN_CAMPAIGN, "--campaign",
        str(WORKERS_CAMPAIGN), "--workers", "2", "--remote-workers", "1", "--interface", if_m,
        "--out", str(out)], env, out / "bench.log", ROOT)
    worker = None
    try:
        command = wait_for_text(bench.log, r"python3 scripts/run_worker\.py (--namespace /w1 "
                                r"--domain-id \d+ --peers [\d.]+)", timeout=120).group(1)
        worker = NodeProcess("run_worker", [
            "ip", "netns", "exec", ns_w, sys.executable, str(ROOT / "scripts" / "run_worker.py"),
            *command.split(), "--interface", if_w, "--logs", str(out / "worker_logs")],
            env, out / "worker.log", ROOT)
        assert exit_code(bench.popen, 240, lambda: bench.output() + worker.output()) == 0, \
            bench.output() + worker.output()
        assert exit_code(worker.popen, 60, worker.output) == 0, worker.output()
        return run_dir_of(bench.output()), {
            "bench": bench.output(), "worker": worker.output(),
            "received": received_bytes(ns_m, if_m), "hosts": hosts}
    finally:
        for proc in (bench, worker):
            if proc is not None:
                proc.stop(grace=5)


@pytest.mark.dds
@pytest.mark.slow
def test_two_worker_graphs_over_dds_journal_as_the_direct_backend(dds_reference,
                                                                   direct_reference):
    run_dir, _ = dds_reference
    records = journal(run_dir)
    header = json.loads((run_dir / "journal.jsonl").read_text().splitlines()[0])
    assert header["workers"] == 2
    assert [r["run_id"] for r in records] == [f"case1-{k:04d}" for k in
                                              range(1, len(records) + 1)]  # ask order
    assert comparable(records) == comparable(journal(direct_reference))
    assert summary_verdicts(run_dir) == summary_verdicts(direct_reference)
    assert not assert_recorded_once(run_dir, records)  # and no aborted attempt
    workers = [open_run(run_dir / r["mcap"]).metadata["autosim.run"]["worker"] for r in records]
    assert set(workers) == {"/w0", "/w1"}, workers  # both worked


@pytest.mark.dds
@pytest.mark.slow
def test_a_worker_on_another_host_joined_the_campaign_over_a_veth_pair(dds_reference,
                                                                        two_hosts):
    run_dir, two_host_run = dds_reference
    if two_host_run is None:
        pytest.skip(f"LOUD SKIP: {two_hosts[1]}; network namespaces need root or "
                    "CAP_SYS_ADMIN: the two-host test over a veth pair did NOT run")
    (_, if_m, addr_m), (_, if_w, addr_w) = (two_host_run["hosts"]["manager"],
                                             two_host_run["hosts"]["worker"])
    assert f"discovery and transports on {if_m} ({addr_m})" in two_host_run["bench"]
    assert "remote worker /w1 joined" in two_host_run["bench"]
    assert f"discovery and transports on {if_w} ({addr_w}), static peers {addr_m}" in \
        two_host_run["worker"]
    assert "campaign done" in two_host_run["worker"]
    # The remote worker's streams reached the manager over the veth pair (not over
    # loopback or shared memory): its recorded traffic alone is hundreds of kB.
    remote = [r for r in journal(run_dir)
              if open_run(run_dir / r["mcap"]).metadata["autosim.run"]["worker"] == "/w1"]
    assert remote and two_host_run["received"] > 100_000 * len(remote)


@pytest.mark.dds
@pytest.mark.slow
def test_a_killed_simulator_and_ctrl_c_leave_the_undisturbed_journal(spawn, tmp_path,
                                                                     dds_reference):
    bench = spawn("run_campaign", RUN_CAMPAIGN, "--campaign", str(WORKERS_CAMPAIGN),
                  "--workers", "2", "--out", str(tmp_path / "out"))
    bench.wait_for(r"ROS domain \d+", timeout=60)
    run_dir, domain = run_dir_of(bench.output()), domain_of(bench.output())
    manager_log = run_dir / "logs" / "test_manager.log"

    # SIGKILL the simulator of run 1 in its run: its worker graph is restarted and
    # the run given to the next worker that asks; the other worker goes on.
    worker = wait_for_text(manager_log, r"run case1-0001 for (/w\d)", timeout=120).group(1)
    # Inside the run, whatever the machine's speed: with its CA node stopped, the
    # simulator waits at a decision of run 1 (ca_timeout 10 s) and cannot end it.
    (ca,) = node_pids("bcmpc_ca.ca_node", domain, namespace=worker)
    os.kill(ca, signal.SIGSTOP)
    try:
        time.sleep(0.5)  # the run's START is out within milliseconds of the answer
        (pid,) = node_pids("vessel_sim.sim_node", domain, namespace=worker)
        os.kill(pid, signal.SIGKILL)
    finally:
        os.kill(ca, signal.SIGCONT)
    bench.wait_for(rf"node {worker[1:]}/vessel_sim exited unexpectedly with code -9",
                   timeout=60)
    bench.wait_for(rf"restarting worker {worker} \(restart 1 of 2\); its run is simulated "
                   "again", timeout=60)
    wait_for_text(manager_log, rf"run case1-0001 on worker {worker} abandoned: its worker "
                  r"asked for a new run without ending it \(the worker was restarted\)",
                  timeout=60)

    # Ctrl-C while run 4 has finished and waits for run 3, whose simulator is paused:
    # the bench finishes run 3 first, so that both are journaled.
    holder = wait_for_text(manager_log, r"run case1-0003 for (/w\d)", timeout=120).group(1)
    (paused,) = node_pids("vessel_sim.sim_node", domain, namespace=holder)
    os.kill(paused, signal.SIGSTOP)
    try:
        wait_for_text(manager_log, r"run case1-0004 on /w\d valid.*journaled after the runs "
                      "asked before it", timeout=120)
        bench.popen.send_signal(signal.SIGINT)
        bench.wait_for(r"interrupted: finishing the run\(s\) in flight that 1 finished run\(s\) "
                       r"wait for \(case1-0004\)", timeout=30)
    finally:
        os.kill(paused, signal.SIGCONT)
    assert bench.wait(timeout=120) == 130, bench.output()
    assert f"--resume {run_dir}" in bench.output()
    interrupted = journal(run_dir)
    expected = journal(dds_reference[0])
    assert without_timings(interrupted) == without_timings(expected[:4])
    aborted = assert_recorded_once(run_dir, interrupted)
    assert "case1-0001.aborted-1.mcap" in aborted  # the killed attempt, marked

    resumed = dds_campaign("--resume", str(run_dir))
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    wait_for_text(manager_log, r"resumed: replayed 4 journaled runs", timeout=1)
    assert without_timings(journal(run_dir)) == without_timings(expected)
    assert_recorded_once(run_dir, journal(run_dir))
    assert summary_verdicts(run_dir) == summary_verdicts(dds_reference[0])
