"""Benchmark: BC-MPC decision time for 1, 3 and 10 obstacles at the default tree size.

Run from the repository root:

    python3 bench/bcmpc_bench.py [--calls N]

Each call plans from a slightly different own-ship state (so nothing is
reused between calls) with obstacles on collision courses around the own
ship, i.e. every obstacle is in an encounter and every cost term is active.
Prints the median and 95th-percentile wall time per decision and the number
of trajectories evaluated, against the targets (<= 5 ms median for one
obstacle, <= 15 ms for three). Then the same for each flawed variant
(``bcmpc_ca.core.variants``, docs/flaws.md) with three obstacles, against
the unflawed planner: a flaw that shortens the horizon or hides obstacles
also changes the cost of a decision. Timing uses time.perf_counter here
only; the planner itself never reads a clock.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()

from bcmpc_ca.core.variants import UNFLAWED, VARIANTS, make_planner  # noqa: E402

TARGET_MEDIAN_MS = {1: 5.0, 3: 15.0}
ROUTE = ([-1000.0, 20000.0], [0.0, 0.0])
SPEED = 10.0


def _vessel(north: float, east: float, course: float, speed: float) -> SimpleNamespace:
    return SimpleNamespace(north=north, east=east, course=course, speed=speed, yaw_rate=0.0,
                           length=8.45, beam=2.71)


def _obstacles(count: int) -> list[SimpleNamespace]:
    """Obstacles on direct collision courses 60 s out, spread over theta in [-150, 150] deg."""
    out = []
    for theta in np.linspace(-150.0, 150.0, count) if count > 1 else [60.0]:
        course = math.pi + math.radians(theta)
        out.append(_vessel(SPEED * 60.0 - SPEED * 60.0 * math.cos(course),
                           -SPEED * 60.0 * math.sin(course), course, SPEED))
    return out


def time_decisions(count: int, calls: int, variant: str = UNFLAWED) -> tuple[np.ndarray, int]:
    """Wall time per decision [s] of ``variant`` over ``calls`` calls, and the tree size."""
    planner = make_planner(variant)
    obstacles = _obstacles(count)
    samples = np.empty(calls)
    for k in range(calls):
        own = _vessel(0.5 * k, 0.01 * k, 0.001 * k, SPEED)
        start = time.perf_counter()
        decision = planner.plan(own, obstacles, *ROUTE, SPEED)
        samples[k] = time.perf_counter() - start
    return samples, decision.tree.n_trajectories


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=400, help="decisions timed per case")
    args = parser.parse_args()
    time_decisions(1, 20)   # warm-up (imports, allocator)
    print(f"{'obstacles':>9} {'trajectories':>12} {'median ms':>10} {'p95 ms':>8} "
          f"{'target ms':>10} {'median/target':>13}")
    for count in (1, 3, 10):
        samples, n_traj = time_decisions(count, args.calls)
        median, p95 = 1e3 * np.median(samples), 1e3 * np.percentile(samples, 95)
        target = TARGET_MEDIAN_MS.get(count)
        target_text = f"{target:10.1f} {median / target:13.2f}" if target else f"{'-':>10} {'-':>13}"
        print(f"{count:9d} {n_traj:12d} {median:10.2f} {p95:8.2f} {target_text}")
    print(f"\n{'variant (3 obstacles)':>22} {'trajectories':>12} {'median ms':>10} "
          f"{'p95 ms':>8} {'/ unflawed':>10}")
    unflawed = None
    for variant in (UNFLAWED, *VARIANTS):
        samples, n_traj = time_decisions(3, args.calls, variant)
        median, p95 = 1e3 * np.median(samples), 1e3 * np.percentile(samples, 95)
        unflawed = unflawed or median
        print(f"{variant or 'unflawed':>22} {n_traj:12d} {median:10.2f} {p95:8.2f} "
              f"{median / unflawed:10.2f}")


if __name__ == "__main__":
    main()
