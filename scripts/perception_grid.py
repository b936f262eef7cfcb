#!/usr/bin/env python3
"""Case 1 with and without perception: ``python3 scripts/perception_grid.py [options]``.

Simulates the default campaign's Case 1 on a coarse theta grid on the
direct backend (BC-MPC and the monitor), once with the truth (no
perception block) and ``--seeds`` times with the "typical coastal"
perception and current (``perception: {preset: typical_coastal}``,
``environment: {preset: typical_coastal}``; run seeds from the campaign
seed, the case and the point, repetitions 0..seeds-1), and prints per theta
the robustness of each requirement with the truth and the minimum over the
seeds with perception, then the minimum over the grid. A first look at
what perception does to the BC-MPC, not the RESULTS study (docs/RESULTS.md).

Options: ``--step DEG`` (default 20), ``--seeds N`` (default 5),
``--campaign FILE`` (default campaigns/default.yaml; its first case).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()

import numpy as np  # noqa: E402

from stl_monitor.core.requirements import requirements_from_spec  # noqa: E402
from test_manager.orchestration.bench import (complete_parameters,  # noqa: E402
                                              load_bench_campaign, requirement_specs)
from test_manager.orchestration.direct import simulate  # noqa: E402
from vessel_sim.core import run_seed  # noqa: E402

COASTAL = ("\nperception: {preset: typical_coastal}\n"
           "environment: {preset: typical_coastal}\n")


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="perception_grid.py",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--step", type=float, default=20.0, help="theta step [deg] (20)")
    parser.add_argument("--seeds", type=int, default=5, help="runs per point (5)")
    parser.add_argument("--campaign", type=Path,
                        default=autosim_env.ROOT / "campaigns" / "default.yaml")
    args = parser.parse_args(argv)
    if not args.step > 0 or args.seeds < 1:
        parser.error("--step must be > 0 and --seeds >= 1")
    return args


def main(argv: list[str]) -> int:
    args = parse_args(argv)
    campaign = load_bench_campaign(args.campaign)
    case = campaign.cases[0]
    names = [spec.name for spec in campaign.requirements]
    requirements = requirements_from_spec(requirement_specs(campaign))
    sim = {"sample_period": campaign.sim.sample_period, "ca_period": campaign.sim.ca_period}
    axis = case.parameters[0]
    thetas = np.arange(axis.low, axis.high + 1e-9, args.step)
    print(f"{axis.name:>8s}  " + "  ".join(f"{n + ' truth':>13s} {n + ' min':>11s}"
                                           for n in names))
    truth_min = {n: np.inf for n in names}
    perceived_min = {n: np.inf for n in names}
    for value in thetas:
        point = {axis.name: float(value)}
        parameters = complete_parameters(case, {**case.fixed, **point})
        truth = simulate(case.scenario, parameters, requirements,
                         scenario_source=case.scenario_text, **sim).robustness
        runs = [simulate(case.scenario, parameters, requirements,
                         scenario_source=case.scenario_text + COASTAL,
                         seed=run_seed(campaign.seed, case.name, point, repetition),
                         **sim).robustness for repetition in range(args.seeds)]
        worst = {n: min(r[n] for r in runs) for n in names}
        for n in names:
            truth_min[n] = min(truth_min[n], truth[n])
            perceived_min[n] = min(perceived_min[n], worst[n])
        print(f"{value:8g}  " + "  ".join(f"{truth[n]:+13.3f} {worst[n]:+11.3f}"
                                          for n in names), flush=True)
    print("minimum   " + "  ".join(f"{truth_min[n]:+13.3f} {perceived_min[n]:+11.3f}"
                                   for n in names))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
