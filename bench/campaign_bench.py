"""Wall time per simulation over DDS against the direct backend, on the default campaign's points.

Runs ``campaigns/default.yaml`` (or ``--campaign FILE``) through
``scripts/run_campaign.py`` with ``--backend direct`` and ``--backend dds``,
alternating in one sitting in the order direct, dds, dds, direct, ...
(``--rounds`` pairs, mirrored, so that a drift of the machine's load
weighs on both backends alike). Both backends are deterministic, so every
campaign simulates the same points in the same order; the script checks
that, and that the robustness of every point is bit-identical.

Per run it prints the point and the wall time of each campaign (the
journal's ``timings.wall``: from ``next_run`` handing the run out to its
journal line, the whole lock-step loop over DDS), and their ratio; then,
per backend, the mean wall time per run, the campaign's elapsed time
(start-up and the gaps between runs included) and the load average before
and after each campaign. On this 2-core machine the four DDS processes
compete for the cores with each other (and with whatever else runs), so
compare ratios from one sitting only. Target: DDS <= 1.3x direct per run.

    python3 bench/campaign_bench.py [--campaign FILE] [--rounds N]

``--profile`` instead runs the campaign once over DDS with every node under
cProfile (``AUTOSIM_PROFILE``, see ``orchestration/supervisor.py``) and
prints a table: per process, its CPU time per sample (all its threads,
DDS's included) split into waiting, executor, messages, core and other,
then its largest items (cProfile's own overhead inflates Python-heavy
parts; compare processes and changes, not absolute values).

    python3 bench/campaign_bench.py --profile
"""
from __future__ import annotations

import argparse
import json
import os
import pstats
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()

TARGET = 1.3


def load() -> str:
    return " ".join(f"{value:.2f}" for value in os.getloadavg())


def run(backend: str, folder: Path, campaign: Path, env: dict[str, str] | None = None
        ) -> tuple[list[dict], float, str]:
    """One campaign: its journal records, elapsed seconds and the load before → after."""
    before = load()
    started = time.monotonic()
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_campaign.py"),
                             "--campaign", str(campaign), "--out", str(folder),
                             "--backend", backend, "--fail-on", "none"],
                            capture_output=True, text=True, env=env)
    elapsed = time.monotonic() - started
    if result.returncode != 0:
        sys.exit(f"{backend} campaign failed:\n{result.stdout}\n{result.stderr}")
    run_dir = Path(re.search(r"\) in (\S+)", result.stdout).group(1))
    lines = (run_dir / "journal.jsonl").read_text().splitlines()[1:]
    return [json.loads(line) for line in lines], elapsed, f"{before} -> {load()}"


def outcome(records: list[dict]) -> list[tuple]:
    return [(r["parameters"], r["robustness"], r["samples"], r["status"]) for r in records]


# What a profiled function's own time is spent on, by where it lives (first match).
CATEGORIES = (
    ("waiting", ("_rclpy_pybind11.wait}",)),
    ("executor", ("rclpy/executors.py", "rclpy/waitable.py", "rclpy/callback_groups.py",
                  "rclpy/event_handler.py", "rclpy/task.py", "contextlib.py")),
    ("messages", ("_rclpy_pybind11.publish}", "_rclpy_pybind11.take_message}",
                  "_rclpy_pybind11.rclpy_deserialize}", "/msg/_", "/srv/_")),
    ("core", ("/core/", "/runs/", "/search/")),
)


def category(func: tuple) -> str:
    name = pstats.func_std_string(func)
    return next((c for c, marks in CATEGORIES if any(m in name for m in marks)), "other")


def profile(campaign: Path) -> None:
    """One DDS campaign under cProfile; per process: CPU ms per sample, where it goes."""
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, AUTOSIM_PROFILE=tmp)
        records, elapsed, loads = run("dds", Path(tmp) / "dds", campaign, env)
        samples = sum(r["samples"] for r in records)
        print(f"{len(records)} runs, {samples} samples, {elapsed:.1f} s elapsed, load {loads}")
        per = 1e3 / samples
        names = [c for c, _ in CATEGORIES] + ["other"]
        print(f"\nCPU ms per sample; waiting: DDS's threads while Python waits; executor: "
              f"rclpy's wait-set handling; messages: building, (de)serialising, "
              f"publishing, taking\n{'process':14s} {'total':>7s} "
              + " ".join(f"{n:>9s}" for n in names))
        tops = []
        for path in sorted(Path(tmp).glob("*.prof")):
            stats = pstats.Stats(str(path))
            split = dict.fromkeys(names, 0.0)
            for func, (_, _, tt, _, _) in stats.stats.items():
                split[category(func)] += tt
            print(f"{path.stem:14s} {stats.total_tt * per:7.3f} "
                  + " ".join(f"{split[n] * per:9.3f}" for n in names))
            own = sorted(((tt, pstats.func_std_string(f)) for f, (_, _, tt, _, _)
                          in stats.stats.items() if category(f) != "waiting"), reverse=True)
            tops.append((path.stem, own[:8]))
        for stem, own in tops:
            print(f"\n{stem}: largest items (own time, ms/sample)")
            for tt, name in own:
                print(f"  {tt * per:7.3f}  {name}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--campaign", type=Path, default=ROOT / "campaigns" / "default.yaml")
    parser.add_argument("--rounds", type=int, default=1,
                        help="pairs of campaigns (direct + dds), mirrored (default: 1)")
    parser.add_argument("--profile", action="store_true",
                        help="profile the DDS campaign's processes instead (module docstring)")
    args = parser.parse_args()
    if args.profile:
        profile(args.campaign)
        return
    order = []
    for pair in range(args.rounds):
        order += ["direct", "dds"] if pair % 2 == 0 else ["dds", "direct"]
    campaigns: list[tuple[str, list[dict], float, str]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for index, backend in enumerate(order):
            records, elapsed, loads = run(backend, Path(tmp) / f"{index}-{backend}", args.campaign)
            campaigns.append((backend, records, elapsed, loads))
            print(f"campaign {index + 1}/{len(order)}: {backend:6s} {len(records)} runs, "
                  f"{elapsed:.1f} s elapsed, load {loads}", flush=True)
    reference = outcome(campaigns[0][1])
    identical = all(outcome(records) == reference for _, records, _, _ in campaigns)
    walls = {b: [[r["timings"]["wall"] for r in records] for bb, records, _, _ in campaigns
                 if bb == b] for b in ("direct", "dds")}
    # Per run: the median over this sitting's campaigns of each backend.
    per_run = {b: [statistics.median(column) for column in zip(*lists)]
               for b, lists in walls.items()}
    names = list(campaigns[0][1][0]["parameters"])
    print(f"\n{'run':>4s} {' '.join(f'{n:>8s}' for n in names)} {'direct s':>9s} "
          f"{'dds s':>7s} {'ratio':>6s}")
    for k, record in enumerate(campaigns[0][1]):
        point = " ".join(f"{record['parameters'][n]:8g}" for n in names)
        d, s = per_run["direct"][k], per_run["dds"][k]
        print(f"{k + 1:4d} {point} {d:9.3f} {s:7.3f} {s / d:6.2f}")
    mean = {b: sum(v) / len(v) for b, v in per_run.items()}
    for backend in ("direct", "dds"):
        elapsed = [e for b, _, e, _ in campaigns if b == backend]
        print(f"{backend:6s}: {len(per_run[backend])} runs, {mean[backend]:.3f} s wall per run; "
              f"campaign elapsed {', '.join(f'{e:.1f}' for e in elapsed)} s")
    print(f"DDS / direct per run = {mean['dds'] / mean['direct']:.2f} (target <= {TARGET})")
    print(f"identical points, robustness, samples and status in all {len(campaigns)} "
          f"campaigns: {identical}")


if __name__ == "__main__":
    main()
