#!/usr/bin/env python3
"""Cost of perception per run: ``python bench/perception_bench.py [--step DEG] [--repeats N]``.

Simulates points of the default campaign's Case 1 (theta from -160 to 160
deg every ``--step`` deg, the campaign's other parameters and timing) on
the direct backend, BC-MPC and the monitor included, in three settings,
interleaved point by point so that a changing machine load hits all alike:

- perfect: no perception block (the CA system receives the truth);
- coastal: ``perception: {preset: typical_coastal}`` (AIS class A on the
  target, ARPA radar with clutter, GNSS/gyro/log noise, Kalman tracker);
- coastal + current: the same and ``environment: {preset: typical_coastal}``
  (a 0.5 m/s Gauss–Markov current).

It prints the CPU time (``time.process_time``) per run and per simulated
second of each setting, the ratio to perfect perception (the target is at
most 1.5), and the mean safety robustness of each, best of ``--repeats``
passes.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()

import numpy as np  # noqa: E402

from stl_monitor.core.requirements import requirements_from_spec  # noqa: E402
from test_manager.orchestration.composition import (complete_parameters,  # noqa: E402
                                              load_bench_campaign, requirement_specs)
from test_manager.orchestration.direct import simulate  # noqa: E402
from vessel_sim.core import run_seed  # noqa: E402

CAMPAIGN = ROOT / "campaigns" / "default.yaml"
SETTINGS = {
    "perfect": "",
    "coastal": "\nperception: {preset: typical_coastal}\n",
    "coastal + current": ("\nperception: {preset: typical_coastal}\n"
                          "environment: {preset: typical_coastal}\n"),
}


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--step", type=float, default=20.0, help="theta step [deg] (20)")
    parser.add_argument("--repeats", type=int, default=1, help="passes, best taken (1)")
    return parser.parse_args(argv)


def main(argv: list[str]) -> int:
    args = parse_args(argv)
    campaign = load_bench_campaign(CAMPAIGN)
    case = campaign.cases[0]
    text = case.scenario_text
    requirements = requirements_from_spec(requirement_specs(campaign))
    sim = {"sample_period": campaign.sim.sample_period, "ca_period": campaign.sim.ca_period}
    thetas = np.arange(-160.0, 160.0 + 1e-9, args.step)
    best = {name: np.inf for name in SETTINGS}
    seconds = {name: 0.0 for name in SETTINGS}
    safety = {name: [] for name in SETTINGS}
    for _ in range(args.repeats):
        spent = {name: 0.0 for name in SETTINGS}
        for theta in thetas:
            parameters = complete_parameters(case, {**case.fixed, "theta": float(theta)})
            seed = run_seed(campaign.seed, case.name, {"theta": float(theta)}, 0)
            for name, block in SETTINGS.items():
                started = time.process_time()
                result = simulate(case.scenario, parameters, requirements,
                                  scenario_source=text + block, seed=seed, **sim)
                spent[name] += time.process_time() - started
                seconds[name] += result.trace.t[-1]
                safety[name].append(result.robustness["safety"])
        for name in SETTINGS:
            best[name] = min(best[name], spent[name])
    runs = len(thetas)
    print(f"== perception cost on the direct backend: {runs} Case 1 points (theta every "
          f"{args.step:g} deg), best of {args.repeats} pass(es), CPU time")
    base = best["perfect"] / runs
    for name in SETTINGS:
        per_run = best[name] / runs
        simulated = seconds[name] / args.repeats / runs
        print(f"{name:18s} {per_run * 1e3:8.1f} ms/run  {per_run / simulated * 1e3:6.2f} ms per "
              f"simulated s  x{per_run / base:5.2f}  mean safety robustness "
              f"{np.mean(safety[name]):+.3f}, min {np.min(safety[name]):+.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
