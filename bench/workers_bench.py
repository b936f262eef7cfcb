"""N simulations at once, over DDS and on the direct backend: throughput and simulations to verdict.

Prints the time to import Ray, to start a local Ray of N CPUs and to run
its first N trivial tasks; then runs a campaign (default:
``campaigns/default.yaml``) on each backend with each number of workers and
prints its wall time, simulations per minute, and per case and requirement
the verdict and the simulations it took. Direct: ``run_direct`` in this
process (Ray's start included for N > 1). DDS: ``scripts/run_campaign.py
--workers N`` as a user runs it (N worker graphs and one test manager); the
wall time is the campaign's own ("done in ... s": node start-up included,
the report excluded). The machine's load average is printed before and
after each campaign: on a machine that other work keeps busy, N workers
cannot run N times as fast.

    python3 bench/workers_bench.py [--campaign FILE] [--workers 1,2] [--backends dds,direct]
"""
from __future__ import annotations

import argparse
import io
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()

from test_manager.orchestration.composition import (complete_parameters,  # noqa: E402
                                                    load_bench_campaign)
from test_manager.orchestration.console import CampaignConsole  # noqa: E402
from test_manager.orchestration.orchestrator import Options, run_direct  # noqa: E402
from test_manager.orchestration.pool import init_ray  # noqa: E402
from test_manager.runs.journal import read_journal  # noqa: E402
from test_manager.runs.session import CampaignSession  # noqa: E402


def load() -> str:
    return " ".join(f"{value:.2f}" for value in os.getloadavg())


def ray_start(workers: int) -> dict[str, float]:
    started = time.monotonic()
    import ray
    imported = time.monotonic()
    init_ray(workers)
    initialised = time.monotonic()
    ray.get([ray.remote(lambda: None).remote() for _ in range(workers)])
    first_tasks = time.monotonic()
    ray.shutdown()
    return {"import": imported - started, "init": initialised - imported,
            "first tasks": first_tasks - initialised, "shutdown": time.monotonic() - first_tasks}


def campaign(path: Path, workers: int) -> dict[str, object]:
    """``path`` through the direct backend with ``workers`` workers, in this process."""
    config = load_bench_campaign(path)
    with tempfile.TemporaryDirectory() as folder:
        run_dir = Path(folder)
        started = time.monotonic()
        run_direct(config, Options(run_dir=run_dir, resume=False, workers=workers),
                   CampaignConsole(config, stream=io.StringIO()), autosim_env.runtime_env())
        return outcome(config, run_dir, workers, time.monotonic() - started)


def campaign_dds(path: Path, workers: int) -> dict[str, object]:
    """``path`` through ``run_campaign.py --workers N`` over DDS."""
    config = load_bench_campaign(path)
    with tempfile.TemporaryDirectory() as folder:
        result = subprocess.run(
            [sys.executable, str(autosim_env.ROOT / "scripts" / "run_campaign.py"), "--campaign",
             str(path), "--workers", str(workers), "--out", folder, "--fail-on", "none"],
            capture_output=True, text=True, check=False)
        done = re.search(r"done in ([\d.]+) s", result.stdout)
        if result.returncode != 0 or done is None:
            raise SystemExit(f"the DDS campaign failed:\n{result.stdout}\n{result.stderr}")
        run_dir = next(Path(folder).iterdir())
        wall = float(done.group(1))
        return outcome(config, run_dir, workers, wall)


def outcome(config, run_dir: Path, workers: int, wall: float) -> dict[str, object]:
    """Throughput and verdicts of the finished campaign in ``run_dir``."""
    records = read_journal(run_dir / "journal.jsonl").records
    # The verdicts, replayed from the journal.
    session = CampaignSession(config, run_dir, complete_parameters, resume=True,
                              workers=workers)
    states = session.states
    session.close()
    simulated = [r for r in records if r.status != "cancelled"]
    return {"wall_s": wall, "simulations": len(simulated),
            "per_minute": 60.0 * len(simulated) / wall,
            "run_s": sum(r.timings["wall"] for r in simulated) / len(simulated),
            "verdicts": {f"{case}/{requirement}": [s.verdict.name, s.decided_at]
                         for (case, requirement), s in states.items()}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--campaign", type=Path,
                        default=autosim_env.ROOT / "campaigns" / "default.yaml")
    parser.add_argument("--workers", default="1,2", help="comma-separated, e.g. 1,2,4")
    parser.add_argument("--backends", default="dds,direct", help="comma-separated: dds, direct")
    args = parser.parse_args()
    counts = [int(n) for n in args.workers.split(",")]
    backends = args.backends.split(",")
    print(f"load average before: {load()} ({os.cpu_count()} cores)")
    if "direct" in backends:
        for name, seconds in ray_start(max(counts)).items():
            print(f"ray {name:12s} {seconds:6.2f} s")
    runners = {"dds": campaign_dds, "direct": campaign}
    for backend in backends:
        results = {}
        for workers in counts:
            results[workers] = result = runners[backend](args.campaign, workers)
            print(f"{backend} workers {workers}: {result['simulations']} simulations in "
                  f"{result['wall_s']:.1f} s = {result['per_minute']:.1f} per minute, "
                  f"{result['run_s']:.2f} s per run (hand-out to journal); verdicts "
                  f"{json.dumps(result['verdicts'])} (load {load()})", flush=True)
        base = results[counts[0]]
        for workers in counts[1:]:
            result = results[workers]
            print(f"{backend} workers {workers} vs {counts[0]}: "
                  f"{result['per_minute'] / base['per_minute']:.2f} x the throughput, "
                  f"{result['simulations'] / base['simulations']:.2f} x the simulations, "
                  f"{base['wall_s'] / result['wall_s']:.2f} x as fast to the verdicts")
    print(f"load average after: {load()}")


if __name__ == "__main__":
    main()
