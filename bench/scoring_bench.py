"""Cost per sample of the run scorer (signals, COLREG FSMs and online monitors of
the three built-in requirements), one sample at a time and in batches.

Run: python3 bench/scoring_bench.py [--repeats R] [--clock cpu|wall] [--profile B]

Scores two runs simulated with the direct backend at the default periods (0.5 s
samples, 1 s decisions, BC-MPC): Case 1 of the default campaign (one obstacle,
theta = 20 deg) and Imazu 12 (three obstacles), 601 samples each. Prints, in us
per sample, best of R repeats (a repeat is one whole run, the RunScorer's
construction included), with the load average. The clock is the thread's CPU
time (``--clock cpu``, the default: on a shared machine the wall clock also
counts the time other processes hold the core) or the wall clock:

- ``RunScorer.update`` per sample (message-like objects, as the callers feed it
  today) and ``RunScorer.update_batch`` in batches of 2 (one decision's samples
  at the default periods), 10, 100 and the whole run, each batched result
  checked bit for bit against the per-sample one;
- the parts alone, per sample in plain floats and with numpy at every batch
  size (the scorer takes numpy from ``scoring.VECTOR_MIN_ROWS`` vessel rows a
  batch on): the signals (``row_signals``, ``batch_signals``), the FSMs
  (``SituationFSM.update`` per sample, a tight loop, against
  ``advance_fsms``) and the monitors (``OnlineMonitor.update`` with its input
  checks, ``advance_lanes``); and the offline ``score_trace``.

``--profile B`` prints instead where ``update_batch``'s time goes at batch size B
(cProfile: the shares of the signals, FSMs and monitors, and the top functions).
"""
from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
from pathlib import Path
from types import SimpleNamespace

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import autosim_env  # noqa: E402
import timing  # noqa: E402

autosim_env.ensure_environment()

import numpy as np  # noqa: E402

from stl_monitor.core.colreg import SituationFSM, advance_fsms, flag_arrays  # noqa: E402
from stl_monitor.core.online import OnlineMonitor, advance_lanes  # noqa: E402
from stl_monitor.core.requirements import BUILTIN_REQUIREMENTS  # noqa: E402
from stl_monitor.core.scoring import RunScorer, score_trace  # noqa: E402
from stl_monitor.core.signals import PlannedRoute, VESSEL_COLUMNS, batch_signals, row_signals  # noqa: E402
from test_manager.orchestration.composition import complete_parameters, load_bench_campaign  # noqa: E402
from test_manager.orchestration.direct import simulate  # noqa: E402
from vessel_sim.core import make_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
REQUIREMENTS = list(BUILTIN_REQUIREMENTS.values())
BATCHES = (2, 10, 100)
RUNS = (  # campaign file, case, parameters
    ("campaigns/default.yaml", "case1", {"theta": 20.0}),
    ("campaigns/imazu.yaml", "imazu_12", {}),
)
FSM_SIGNALS = ("d_cpa", "t_cpa", "beta_r", "rel_heading")


def simulated_run(campaign: str, name: str, parameters: dict) -> "Run":
    case = next(c for c in load_bench_campaign(ROOT / campaign).cases if c.name == name)
    values = complete_parameters(case, parameters)
    source = case.scenario_source.text
    route = make_scenario(case.scenario, values, source=source).route
    trace = simulate(case.scenario, values, REQUIREMENTS, scenario_source=source).trace
    return Run(trace, PlannedRoute(route.waypoints_north, route.waypoints_east))


CLOCK = "cpu"  # set from --clock


def best_of(repeats: int, function) -> float:
    return timing.best_of(repeats, function, CLOCK)


def chunks(n: int, size: int) -> list[slice]:
    return [slice(a, min(a + size, n)) for a in range(0, n, size)]


class Run:
    """One simulated run, laid out for every way of feeding it."""

    def __init__(self, trace, route) -> None:
        self.times, self.own, self.obstacles = trace.t, trace.ownship, trace.obstacles
        self.n, self.count = self.times.size, self.obstacles.shape[1]
        self.route = route
        names = VESSEL_COLUMNS
        self.messages = [(float(t), SimpleNamespace(**dict(zip(names, own[:4].tolist()))),
                          [SimpleNamespace(**dict(zip(names, row[:4].tolist()))) for row in rows])
                         for t, own, rows in zip(self.times, self.own, self.obstacles)]

    def scorer(self) -> RunScorer:
        return RunScorer(REQUIREMENTS, self.route.north, self.route.east, self.route.acceptance_radius)

    def per_sample(self) -> list[dict]:
        scorer = self.scorer()
        results = [scorer.update(t, own, obstacles) for t, own, obstacles in self.messages]
        scorer.finish()
        return results

    def reference(self) -> np.ndarray:
        """The per-sample results as (n, R, 3): value, lower, upper."""
        names = [r.name for r in REQUIREMENTS]
        return np.array([[tuple(result[name]) for name in names] for result in self.per_sample()])

    def batched(self, size: int) -> np.ndarray:
        scorer = self.scorer()
        parts = [scorer.update_batch(self.times[s], self.own[s], self.obstacles[s]) for s in chunks(self.n, size)]
        scorer.finish()
        return np.stack([np.concatenate([getattr(p, f) for p in parts]) for f in ("value", "lower", "upper")], axis=2)


def us(seconds: float, samples: int) -> str:
    return f"{1e6 * seconds / samples:8.2f}"


def parts(run: Run, repeats: int) -> list[tuple[str, list[float]]]:
    """us per sample of the signals, FSMs and monitors alone, per sample and per batch size."""
    rows = [(own[:4].tolist(), obstacles[:, :4].tolist()) for own, obstacles in zip(run.own, run.obstacles)]
    route, stamps = run.route, run.times.tolist()
    signals = batch_signals(run.own, run.obstacles, route, 0)
    columns = signals.obstacles
    states = advance_fsms([SituationFSM() for _ in range(run.count)], *(columns[s] for s in FSM_SIGNALS))
    lanes = {**columns, "e": np.broadcast_to(signals.e[:, None], (run.n, run.count)), **flag_arrays(states)}
    samples = [{name: float(v[k, 0]) for name, v in lanes.items()} for k in range(run.n)]
    sizes = (1, *BATCHES, run.n)

    def signals_at(size: int) -> None:
        segment = 0
        if size == 1:
            for own, obstacles in rows:
                _, segment = row_signals(own, obstacles, route, segment)
            return
        for s in chunks(run.n, size):
            segment = batch_signals(run.own[s], run.obstacles[s], route, segment).segment

    def fsms_at(size: int) -> None:
        fsms = [SituationFSM() for _ in range(run.count)]
        if size == 1:
            for k in range(run.n):
                for j, fsm in enumerate(fsms):
                    fsm.update(*(float(columns[s][k, j]) for s in FSM_SIGNALS))
            return
        for s in chunks(run.n, size):
            advance_fsms(fsms, *(columns[name][s] for name in FSM_SIGNALS))

    def monitors_at(size: int) -> None:
        for requirement in REQUIREMENTS:
            monitors = [OnlineMonitor(requirement.formula, requirement.normalization)
                        for _ in range(run.count if requirement.per_obstacle else 1)]
            if size == 1:
                for t, sample in zip(stamps, samples):
                    for monitor in monitors:
                        monitor.update(t, sample)
                continue
            width = len(monitors)
            for s in chunks(run.n, size):
                advance_lanes(monitors, stamps[s], {name: v[s, :width] for name, v in lanes.items()})

    return [(label, [best_of(repeats, lambda: part(size)) for size in sizes])
            for label, part in (("signals", signals_at), ("FSMs", fsms_at), ("monitors", monitors_at))]


PARTS = (  # (label, (module file, function) pairs in the profile whose cumulative time it is)
    ("signals (row_signals, batch_signals)", (("signals.py", "row_signals"), ("signals.py", "batch_signals"))),
    ("COLREG FSMs (step, advance_fsms)", (("colreg.py", "_step"), ("colreg.py", "advance_fsms"))),
    ("online monitors (step, advance_lanes)", (("online.py", "_step"), ("online.py", "advance_lanes"))),
)


def shares(stats: pstats.Stats) -> None:
    """Where update_batch's time goes: the parts' cumulative shares, the rest being
    the scorer's own work (the batch's checks and conversions, each obstacle's
    sample, clipping, the result arrays)."""
    by_name: dict[tuple[str, str], float] = {}
    for (path, _, function), (_, _, _, cumulative, _) in stats.stats.items():
        key = (Path(path).name, function)
        by_name[key] = by_name.get(key, 0.0) + cumulative
    total = by_name["scoring.py", "update_batch"]
    rest = total
    for label, names in PARTS:
        part = sum(by_name.get(name, 0.0) for name in names)
        rest -= part
        print(f"  {label:42s} {100 * part / total:5.1f} %")
    print(f"  {'the rest: checks, conversions, bookkeeping':42s} {100 * rest / total:5.1f} %")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15, help="repeats per measurement (best is printed)")
    parser.add_argument("--profile", type=int, metavar="B", help="profile update_batch at batch size B")
    parser.add_argument("--clock", choices=timing.CLOCKS, default="cpu",
                        help="cpu: the thread's CPU time (default; steadier on a shared machine), or wall")
    args = parser.parse_args()
    global CLOCK
    CLOCK = args.clock
    runs = [(name, simulated_run(campaign, name, parameters)) for campaign, name, parameters in RUNS]
    if args.profile:
        for name, run in runs:
            profile = cProfile.Profile()
            profile.runcall(lambda: [run.batched(args.profile) for _ in range(20)])
            stats = pstats.Stats(profile)
            print(f"{name}: update_batch in batches of {args.profile}, 20 runs, cProfile "
                  f"(its overhead inflates the many small Python calls)")
            shares(stats)
            stats.sort_stats("tottime").print_stats(12)
        return
    header = "".join(f"{f'batch {b}':>9s}" for b in (*BATCHES, "run"))
    for name, run in runs:
        before = timing.load()
        reference = run.reference()
        for size in (*BATCHES, run.n):
            if not np.array_equal(run.batched(size).view(np.uint64), reference.view(np.uint64)):
                raise SystemExit(f"{name}: batches of {size} differ from the per-sample results")
        whole = [best_of(args.repeats, run.per_sample)] + \
                [best_of(args.repeats, lambda: run.batched(size)) for size in (*BATCHES, run.n)]
        offline = best_of(args.repeats, lambda: score_trace(
            REQUIREMENTS, run.times, dict(zip(VESSEL_COLUMNS, run.own[:, :4].T)),
            [dict(zip(VESSEL_COLUMNS, run.obstacles[:, k, :4].T)) for k in range(run.count)], run.route))
        print(f"{name}: {run.count} obstacle(s), {run.n} samples; us per sample ({args.clock}), best of {args.repeats}; "
              f"{before} -> {timing.load()[5:]}; batched == per sample bit for bit")
        print(f"  {'':22s}{'per sample':>11s}{header}")
        print(f"  {'RunScorer':22s}{us(whole[0], run.n):>11s}" + "".join(f"{us(v, run.n):>9s}" for v in whole[1:]))
        print(f"  {'parts, numpy at every batch size:'}")
        for label, values in parts(run, args.repeats):
            print(f"  {'  ' + label:22s}{us(values[0], run.n):>11s}"
                  + "".join(f"{us(v, run.n):>9s}" for v in values[1:]))
        print(f"  {'score_trace (offline)':22s}{us(offline, run.n):>11s}")


if __name__ == "__main__":
    main()
