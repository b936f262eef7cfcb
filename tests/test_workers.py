"""N simulations at once on Ray: the direct backend's campaigns and the ground truths.

One local Ray of 2 CPUs is started for the module and shut down after it;
the campaign scripts join it with ``--ray-address`` (so its start-up is paid
once, and the join path with the bench's environment as ``runtime_env`` is
the one tested). Random delays are injected into the workers with
``AUTOSIM_INJECT_DELAY``, so that results come back in other orders.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from campaign_util import ROOT, RUN_CAMPAIGN, journal, load_script, run_dir_of
from test_manager.analysis import ground_truth as gt
from test_manager.orchestration.bench import load_bench_campaign
from test_manager.runs.journal import Journal
from test_manager.orchestration.pool import INJECT_DELAY, PoolError, init_ray, injected_delay

WORKERS_CAMPAIGN = ROOT / "tests" / "data" / "workers.yaml"
TINY_GROUND_TRUTH = """\
campaign: tiny
mode: shared
seed: 1
budget: 10
requirements: [safety, mission, colreg]
cases:
  - name: case1
    scenario: case1_radial
    parameters:
      theta: {low: -40, high: 40, step: 20, length_scale: 10, unit: deg}
    fixed: {duration: 50, time_to_collision: 40}
"""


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
    script = load_script("ground_truth")
    campaign_file = tmp_path / "tiny.yaml"
    campaign_file.write_text(TINY_GROUND_TRUTH)
    truths = {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        assert script.main(["case1", "--campaign", str(campaign_file), "--out", str(out),
                            "--workers", str(workers), "--checkpoint", "2"]) == 0
        truths[workers] = gt.load(out / "case1.npz")
    assert "5 to simulate with 2 worker(s)" in capsys.readouterr().err
    one, two = truths[1], truths[2]
    assert two.metadata["info"]["workers"] == 2 and one.complete and two.complete
    for field in ("robustness", "valid", "end_reason", "samples"):
        np.testing.assert_array_equal(getattr(two, field), getattr(one, field))
    assert two.case == one.case


@pytest.mark.slow
def test_two_workers_give_one_journal_under_random_delays_and_ctrl_c_resumes_it(
        tmp_path, spawn, ray_address):
    common = ("--campaign", str(WORKERS_CAMPAIGN), "--backend", "direct", "--workers", "2",
              "--ray-address", ray_address)
    first = campaign(*common, "--out", str(tmp_path / "a"), delay_seed=1)
    assert first.returncode == 0, first.stdout + first.stderr
    reference = run_dir_of(first.stdout)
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
    (["--workers", "2"], "--workers N > 1 needs --backend direct"),
    (["--workers", "0", "--backend", "direct"], "--workers must be >= 1"),
    (["--ray-address", "127.0.0.1:6379"], "--ray-address needs --backend direct"),
])
def test_worker_options_are_checked(args, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        load_script("run_campaign").parse_args(args)
    assert exit_.value.code == 2 and message in capsys.readouterr().err


def test_a_journal_of_two_workers_resumes_only_with_two(tmp_path, capsys):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "campaign.yaml").write_bytes(WORKERS_CAMPAIGN.read_bytes())
    config = load_bench_campaign(WORKERS_CAMPAIGN)
    Journal.open(run_dir / "journal.jsonl", config.fingerprint(), campaign=config.name,
                 workers=2).close()
    script = load_script("run_campaign")
    assert script.main(["--resume", str(run_dir), "--backend", "direct", "--workers", "1"]) == 2
    assert "written with 2 worker(s), not --workers 1" in capsys.readouterr().err
    assert script.main(["--resume", str(run_dir)]) == 2
    assert "resume it with --backend direct" in capsys.readouterr().err
