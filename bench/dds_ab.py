"""A/B timing of DDS campaigns under environment variants, interleaved in one sitting.

Each variant is ``NAME`` or ``NAME:VAR=VALUE[,VAR=VALUE...]`` (environment
variables for every process of the campaign, e.g. ``RMW_FASTRTPS_USE_QOS_FROM_XML=1``);
the campaigns run in the order A B .. B A, A B .. (``--rounds`` passes, every
other one mirrored) so that a drift of the machine's load weighs on all
variants alike. Per campaign it prints the mean wall time per run (the
journal's ``timings.wall``) and the load average; per variant, the median
over its campaigns and its ratio to the first variant, with the CPU time
(user + system) of the campaign's processes per CA decision (``resource``'s
children usage: all four nodes and the orchestrator, start-up included,
which a difference between variants cancels); and whether every
campaign simulated the same points with bit-identical robustness.

    python3 bench/dds_ab.py base "xml:RMW_FASTRTPS_USE_QOS_FROM_XML=1" [--campaign FILE]
        [--rounds N] [--backend dds|direct]

The bench writes the Fast DDS profile itself (``FASTRTPS_DEFAULT_PROFILES_FILE``,
``orchestration/isolation.py``), so a transport variant needs a change
there; docs/RESULTS.md ("The per-sample work, candidate by candidate")
used throw-away environment hooks for its code and profile variants.
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from campaign_bench import ROOT, outcome, run  # noqa: E402


def variant(text: str) -> tuple[str, dict[str, str]]:
    """``NAME[:VAR=VALUE,...]`` → (name, environment overrides)."""
    name, _, assignments = text.partition(":")
    env = {}
    for item in filter(None, assignments.split(",")):
        key, sep, value = item.partition("=")
        if not sep or not key:
            sys.exit(f"variant {text!r}: {item!r} is not VAR=VALUE")
        env[key] = value
    return name, env


def children_cpu() -> float:
    """CPU seconds (user + system) of this process's waited-for descendants."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("variants", nargs="+", type=variant)
    parser.add_argument("--campaign", type=Path, default=ROOT / "campaigns" / "default.yaml")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--backend", default="dds", choices=("dds", "direct"))
    args = parser.parse_args()
    walls: dict[str, list[float]] = {name: [] for name, _ in args.variants}
    cpus: dict[str, list[float]] = {name: [] for name, _ in args.variants}
    outcomes = []
    with tempfile.TemporaryDirectory() as tmp:
        for index in range(args.rounds):
            order = args.variants if index % 2 == 0 else args.variants[::-1]
            for name, extra in order:
                folder = Path(tmp) / f"{index}-{name}"
                before = children_cpu()
                records, elapsed, loads = run(args.backend, folder, args.campaign,
                                              dict(os.environ, **extra))
                wall = statistics.fmean(r["timings"]["wall"] for r in records)
                decisions = sum(r["samples"] for r in records) / 2
                cpu = (children_cpu() - before) / decisions * 1e3
                walls[name].append(wall)
                cpus[name].append(cpu)
                outcomes.append(outcome(records))
                print(f"pass {index + 1} {name:12s} {len(records)} runs, {wall:.3f} s wall per "
                      f"run, {cpu:.3f} ms CPU per decision, {elapsed:.1f} s elapsed, load {loads}",
                      flush=True)
    first = statistics.median(walls[args.variants[0][0]])
    first_cpu = statistics.median(cpus[args.variants[0][0]])
    print(f"\n{'variant':12s} {'median s/run':>12s} {'ratio':>6s} {'CPU ms/decision':>15s} "
          f"{'diff':>7s}  all s/run")
    for name, values in walls.items():
        median, cpu = statistics.median(values), statistics.median(cpus[name])
        print(f"{name:12s} {median:12.3f} {median / first:6.3f} {cpu:15.3f} "
              f"{cpu - first_cpu:+7.3f}  " + " ".join(f"{v:.3f}" for v in values))
    print(f"identical points, robustness, samples and status in all {len(outcomes)} campaigns: "
          f"{all(o == outcomes[0] for o in outcomes)}")


if __name__ == "__main__":
    main()
