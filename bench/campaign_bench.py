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

``--trace`` instead runs the campaign once over DDS with every node traced
(``bench/lockstep_trace/sitecustomize.py``: wall-clock stamps at rclpy's
publish, take, wait and callbacks, no node changes) and prints one
lock-step decision segment by segment (``SEGMENTS``: from the simulator
publishing a request, through the CA node, to the next request), how far
the CA node trails each request and the monitor and manager each truth
batch, and each process's CPU time per sample and per CA decision without
a profiler (docs/RESULTS.md, "Speed of a run over DDS").

    python3 bench/campaign_bench.py --trace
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


# The lock-step decision, segment by segment (--trace): (name, from, to), each
# point a key of ``decision_points``; they chain from one decision sample's
# publication by the simulator to the next's.
SEGMENTS = (
    ("sim: publish the request (TrafficState)", "sim_pub0", "sim_pub1"),
    ("DDS delivery + CA wake-up", "sim_pub1", "ca_wake"),
    ("CA executor: ready scan, handler", "ca_wake", "ca_take0"),
    ("CA take + deserialise", "ca_take0", "ca_take1"),
    ("CA executor: dispatch", "ca_take1", "ca_cb0"),
    ("CA planner + reply message", "ca_cb0", "ca_pub0"),
    ("CA publish the setpoint", "ca_pub0", "ca_pub1"),
    ("DDS delivery + sim wake-up", "ca_pub1", "sim_wake"),
    ("sim executor: ready scan, handler", "sim_wake", "sim_take0"),
    ("sim take + deserialise", "sim_take0", "sim_take1"),
    ("sim executor: dispatch + callback", "sim_take1", "sim_cb1"),
    ("sim: back in the loop, the samples to the next decision", "sim_cb1", "sim_next0"),
    ("sim: what goes out before the request", "sim_next0", "sim_npub0"),
)


def traces(folder: Path) -> dict[str, dict]:
    """Each node's trace. Its events: ``("pub", topic, run_id, stamp_ns, requested, t0,
    t1)`` and ``("cb", topic, run_id, stamp_ns, requested, t0, t1, take0, take1, wait0,
    wait1)`` (monotonic ns; take and wait 0 where C++ took the message)."""
    return {t["node"]: t for t in (json.loads(p.read_text()) for p in folder.glob("*.trace.json"))}


def _taken(cb: list, published: int) -> tuple[int, int, int]:
    """A callback's wake-up, take start and take end; all its start where rclpy's
    Python executor did not take the message (EventsExecutor: C++)."""
    if cb[7] == 0:
        return cb[5], cb[5], cb[5]
    return min(max(cb[10], published), cb[7]), cb[7], cb[8]


def decision_points(nodes: dict[str, dict]) -> list[dict[str, int]]:
    """Per CA decision: the monotonic time [ns] of each point of ``SEGMENTS``."""
    sim, ca = nodes["sim_node"]["events"], nodes["ca_node"]["events"]
    ca_cb = {(e[2], e[3]): e for e in ca if e[0] == "cb" and e[1] == "sim/traffic"}
    ca_pub = {(e[2], e[3]): e for e in ca if e[0] == "pub" and e[1].endswith("ca/setpoint")}
    decisions = []
    requests = [i for i, e in enumerate(sim) if e[0] == "pub" and e[1].endswith("sim/traffic")
                and e[4]]
    for i, j in zip(requests, requests[1:]):
        request, key = sim[i], (sim[i][2], sim[i][3])
        answer = next((k for k in range(i + 1, j) if sim[k][0] == "cb"
                       and sim[k][1] == "ca/setpoint" and (sim[k][2], sim[k][3]) == key), None)
        if answer is None or key not in ca_cb or key not in ca_pub or sim[j][2] != key[0]:
            continue
        cb, pub, got = ca_cb[key], ca_pub[key], sim[answer]
        after = next(e for e in sim[answer + 1:] if e[0] == "pub")
        point = {"sim_pub0": request[5], "sim_pub1": request[6], "ca_cb0": cb[5],
                 "ca_pub0": pub[5], "ca_pub1": pub[6], "sim_cb1": got[6],
                 "sim_next0": after[5], "sim_npub0": sim[j][5]}
        point["ca_wake"], point["ca_take0"], point["ca_take1"] = _taken(cb, request[6])
        point["sim_wake"], point["sim_take0"], point["sim_take1"] = _taken(got, pub[6])
        decisions.append(point)
    return decisions


def lag(nodes: dict[str, dict], node: str, topic: str) -> list[float]:
    """Per message of ``topic``: how long after the simulator published it ``node``'s
    callback ended [ms]."""
    published = {(e[2], e[3]): e[6] for e in nodes["sim_node"]["events"]
                 if e[0] == "pub" and e[1].endswith(topic)}
    return [(e[6] - published[(e[2], e[3])]) / 1e6 for e in nodes[node]["events"]
            if e[0] == "cb" and e[1].endswith(topic) and (e[2], e[3]) in published]


def trace(campaign: Path) -> None:
    """One DDS campaign with every node traced (``bench/lockstep_trace``); the breakdown."""
    with tempfile.TemporaryDirectory() as tmp:
        hook = str(ROOT / "bench" / "lockstep_trace")
        env = dict(os.environ, AUTOSIM_TRACE=tmp,
                   PYTHONPATH=os.pathsep.join(filter(None, (hook, os.environ.get("PYTHONPATH")))))
        records, elapsed, loads = run("dds", Path(tmp) / "dds", campaign, env)
        nodes = traces(Path(tmp))
    missing = {"sim_node", "ca_node", "monitor_node", "manager_node"} - set(nodes)
    if missing:
        sys.exit(f"no trace from {', '.join(sorted(missing))}")
    samples = sum(r["samples"] for r in records)
    wall = sum(r["timings"]["wall"] for r in records)
    points = decision_points(nodes)
    print(f"{len(records)} runs, {samples} samples, {len(points)} decisions traced, "
          f"{elapsed:.1f} s elapsed, {wall / len(records):.3f} s wall per run, load {loads}")
    print("\none lock-step decision (two samples), ms: mean, median, 90th percentile")
    total = 0.0
    for name, start, end in SEGMENTS:
        values = [(p[end] - p[start]) / 1e6 for p in points]
        total += statistics.fmean(values)
        print(f"  {name:42s} {statistics.fmean(values):7.3f} {statistics.median(values):7.3f} "
              f"{statistics.quantiles(values, n=10)[-1]:7.3f}")
    print(f"  {'sum of the segments':42s} {total:7.3f}")
    cycles = [(p["sim_npub0"] - p["sim_pub0"]) / 1e6 for p in points]
    print(f"  {'decision to decision':42s} {statistics.fmean(cycles):7.3f} "
          f"{statistics.median(cycles):7.3f} {statistics.quantiles(cycles, n=10)[-1]:7.3f}")
    print(f"  run wall time / decisions traced: {wall / len(points) * 1e3:.3f} ms "
          f"(start-up, the run's end and its verdict included)")
    print("\nin parallel: a message's processing ended, after the simulator published it "
          "[ms]: median, 90th percentile, max")
    for node, topic in (("ca_node", "sim/traffic"), ("monitor_node", "sim/truth"),
                        ("manager_node", "sim/truth")):
        values = lag(nodes, node, topic)
        if len(values) > 1:
            print(f"  {node:14s} {topic:12s} {statistics.median(values):8.2f} "
                  f"{statistics.quantiles(values, n=10)[-1]:8.2f} {max(values):8.2f}")
    decisions = sum(1 for e in nodes["sim_node"]["events"]
                    if e[0] == "pub" and e[1].endswith("sim/traffic") and e[4])
    print(f"\nCPU (whole process, user + system, no profiler) [ms] per sample and per CA "
          f"decision ({decisions} requests published)")
    for node, data in sorted(nodes.items()):
        cpu = data["cpu_user"] + data["cpu_system"]
        print(f"  {node:14s} {cpu / samples * 1e3:7.3f} {cpu / decisions * 1e3:7.3f}")
    cpu = sum(d["cpu_user"] + d["cpu_system"] for d in nodes.values())
    print(f"  {'all four':14s} {cpu / samples * 1e3:7.3f} {cpu / decisions * 1e3:7.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--campaign", type=Path, default=ROOT / "campaigns" / "default.yaml")
    parser.add_argument("--rounds", type=int, default=1,
                        help="pairs of campaigns (direct + dds), mirrored (default: 1)")
    parser.add_argument("--profile", action="store_true",
                        help="profile the DDS campaign's processes instead (module docstring)")
    parser.add_argument("--trace", action="store_true",
                        help="trace one lock-step decision across the DDS campaign's processes "
                             "instead (module docstring)")
    args = parser.parse_args()
    if args.profile:
        profile(args.campaign)
        return
    if args.trace:
        trace(args.campaign)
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
