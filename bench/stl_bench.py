"""Benchmark: offline and online STL robustness versus trace length and window width.

Run from the repository root:

    python3 bench/stl_bench.py [--repeats R] [--clock cpu|wall]

Prints, for traces of 10^3, 10^4 and 10^5 samples at 10 Hz:

- offline time for ``always (d > 50)`` (target <= 10 ms at 10^5) and for the
  paper's safety, mission and COLREG requirement shapes over stand-in
  signals (normalised as in Table 2), with the ratios time(10n)/time(n),
  which are about 10 for a linear algorithm;
- online microseconds per sample and per temporal operator (flat in the trace
  length), fed one sample at a time (``OnlineMonitor.update``);
- online microseconds per sample and per temporal operator at 10^4 samples for
  the three requirement shapes fed in batches (``OnlineMonitor.update_batch``)
  of 2 (one decision's samples at 0.5 s samples and 1 s decisions), 10 and 100
  (target <= 1, issue 27);

and, at 10^5 samples, how offline and online time scale with the window
width w = 1, 10, 100, 1000 s of ``always[0, w] (x > 0)`` and
``(x > 0) until[0, w] (y > 0)`` (flat for an O(n) algorithm). Online, an
operator at the top of the formula only tracks sample 0 and is decided after
w seconds, so the width rows nest the operator inside ``always (...)``,
which makes it produce a value at every sample.

Timing is best of R runs, of the thread's CPU time (``--clock cpu``, the
default: on a shared machine the wall clock also counts the time other
processes hold the core) or of the wall clock; the evaluators never read a
clock. The load average is printed with each table.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import autosim_env  # noqa: E402
import timing  # noqa: E402

autosim_env.ensure_environment()

from stl_monitor.core.formula import TEMPORAL, signals_of, walk  # noqa: E402
from stl_monitor.core.offline import robustness  # noqa: E402
from stl_monitor.core.online import OnlineMonitor  # noqa: E402
from stl_monitor.core.parser import parse  # noqa: E402

RATE = 10.0  # [Hz]
SIZES = (1_000, 10_000, 100_000)
# 10^6 too: from 10^5 to 10^6 numpy's per-element cost rises (8 MB arrays, fresh pages),
# which shows as a ratio above 10 even for single elementwise operations.
OFFLINE_SIZES = SIZES + (1_000_000,)
TARGET_OFFLINE_MS = 10.0
TARGET_ONLINE_US = 1.0
BATCHES = (2, 10, 100)
BATCH_TRACE = 10_000
NORMALIZATION = {"d": 100.0, "e": 400.0, "t_cpa": 10.0, "d_cpa": 100.0, "beta": 10.0}
SHAPES = {
    "always (d > 50)": "always (d > 50)",
    "safety": "always (not (d <= 50))",
    "mission": "always (abs(e) <= 400)",
    "colreg": "always ((HO -> (t_cpa <= 15 -> beta in [-170, -10])) and (GW -> (t_cpa <= 15 -> d_cpa >= 50))"
              " and (OT -> (t_cpa <= 15 -> d_cpa >= 50)))",
}
WIDTHS = (1.0, 10.0, 100.0, 1000.0)  # [s]


def stand_in_trace(n: int, seed: int = 0) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Random-walk signals with the ranges of Table 3, flags switching every ~50 s."""
    rng = np.random.default_rng(seed)
    times = np.arange(n) / RATE
    def random_walk(start: float, step: float) -> np.ndarray:
        return start + np.cumsum(rng.normal(0.0, step, n))

    flags = {name: np.where(rng.random(n // 500 + 1) < 0.5, 1.0, -1.0).repeat(500)[:n] for name in ("HO", "GW", "OT")}
    signals = {
        "d": np.abs(random_walk(300.0, 3.0)), "e": random_walk(0.0, 5.0), "t_cpa": np.abs(random_walk(60.0, 1.0)),
        "d_cpa": np.abs(random_walk(150.0, 2.0)), "beta": random_walk(-60.0, 2.0),
        "x": rng.normal(size=n), "y": rng.normal(size=n), **flags,
    }
    return times, signals


CLOCK = "cpu"  # set from --clock


def best_of(repeats: int, function) -> float:
    return timing.best_of(repeats, function, CLOCK)


def offline_seconds(formula, times, signals, repeats: int) -> float:
    return best_of(repeats, lambda: robustness(formula, times, signals, NORMALIZATION))


def online_seconds(formula, times, signals, repeats: int) -> float:
    names = sorted(signals_of(formula))
    rows = [dict(zip(names, values)) for values in zip(*(signals[name].tolist() for name in names))]
    stamps = times.tolist()

    def feed() -> None:
        monitor = OnlineMonitor(formula, NORMALIZATION)
        for t, row in zip(stamps, rows):
            monitor.update(t, row)
        monitor.finish()

    return best_of(repeats, feed)


def batched_seconds(formula, times, signals, size: int, repeats: int) -> float:
    names = sorted(signals_of(formula))
    cuts = [slice(a, a + size) for a in range(0, times.size, size)]
    batches = [(times[cut], {name: signals[name][cut] for name in names}) for cut in cuts]

    def feed() -> None:
        monitor = OnlineMonitor(formula, NORMALIZATION)
        for stamps, values in batches:
            monitor.update_batch(stamps, values)
        monitor.finish()

    return best_of(repeats, feed)


def temporal_count(formula) -> int:
    return sum(isinstance(node, TEMPORAL) for node in walk(formula))


def ratios(values: list[float]) -> str:
    return "  ".join(f"{b / a:5.1f}" for a, b in zip(values, values[1:]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="runs per measurement (best is printed)")
    parser.add_argument("--clock", choices=timing.CLOCKS, default="cpu",
                        help="cpu: the thread's CPU time (default; steadier on a shared machine), or wall")
    args = parser.parse_args()
    global CLOCK
    CLOCK = args.clock
    traces = {n: stand_in_trace(n) for n in OFFLINE_SIZES}

    print(f"offline [ms] per trace length (n = {', '.join(f'{n:.0e}' for n in OFFLINE_SIZES)}), "
          f"ratio 10n/n; {args.clock} time, {timing.load()}")
    for name, text in SHAPES.items():
        formula = parse(text)
        ms = [1e3 * offline_seconds(formula, *traces[n], args.repeats) for n in OFFLINE_SIZES]
        at_1e5 = ms[OFFLINE_SIZES.index(100_000)]
        mark = f"  (target <= {TARGET_OFFLINE_MS:g} ms at 1e5: {'ok' if at_1e5 <= TARGET_OFFLINE_MS else 'MISSED'})" \
            if name == "always (d > 50)" else ""
        print(f"  {name:16s} {'  '.join(f'{v:8.2f}' for v in ms)}   ratios {ratios(ms)}{mark}")

    print(f"online [us per sample per temporal operator] per trace length, ratio 10n/n; {timing.load()}")
    for name, text in SHAPES.items():
        formula = parse(text)
        us = [1e6 * online_seconds(formula, *traces[n], args.repeats) / n / temporal_count(formula) for n in SIZES]
        print(f"  {name:16s} {'  '.join(f'{v:8.2f}' for v in us)}   ratios {ratios(us)}")

    times, signals = traces[BATCH_TRACE]
    print(f"online [us per sample per temporal operator] at n = {BATCH_TRACE:.0e}: per sample, then in batches of "
          f"{', '.join(map(str, BATCHES))}; {timing.load()}")
    for name, text in SHAPES.items():
        formula = parse(text)
        per_operator = BATCH_TRACE * temporal_count(formula)
        us = [1e6 * online_seconds(formula, times, signals, args.repeats) / per_operator] + \
             [1e6 * batched_seconds(formula, times, signals, size, args.repeats) / per_operator for size in BATCHES]
        verdict = "ok" if us[1] <= TARGET_ONLINE_US else "MISSED"
        print(f"  {name:16s} {'  '.join(f'{v:8.2f}' for v in us)}"
              f"   (target <= {TARGET_ONLINE_US:g} at batch {BATCHES[0]}: {verdict})")

    n = 100_000
    times, signals = traces[n]
    print(f"window width at n = {n:.0e}, 10 Hz (w = {', '.join(f'{w:g}' for w in WIDTHS)} s), ratio vs w = 1 s; "
          f"{timing.load()}")
    for label, template in (("always[0,w] (x > 0)", "always[0, {w}] (x > 0)"),
                            ("x until[0,w] y", "(x > 0) until[0, {w}] (y > 0)")):
        formulas = [parse(template.format(w=w)) for w in WIDTHS]
        offline_ms = [1e3 * offline_seconds(f, times, signals, args.repeats) for f in formulas]
        nested = [parse(f"always ({template.format(w=w)})") for w in WIDTHS]
        online_us = [1e6 * online_seconds(f, times, signals, 1) / n / temporal_count(f) for f in nested]
        print(f"  {label:20s} offline [ms] {'  '.join(f'{v:7.2f}' for v in offline_ms)}"
              f"   ratio {offline_ms[-1] / offline_ms[0]:4.2f}")
        print(f"  {'':20s} online [us/op] {'  '.join(f'{v:6.2f}' for v in online_us)}"
              f"   ratio {online_us[-1] / online_us[0]:4.2f}  (nested in always)")


if __name__ == "__main__":
    main()
