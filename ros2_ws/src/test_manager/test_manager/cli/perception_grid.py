"""Case 1 with and without perception: ``python3 scripts/perception_grid.py [options]``.

Simulates the campaign's first case on a coarse grid of its first parameter on
the direct backend, once with the truth and ``--seeds`` times with the
"typical coastal" perception and current (``test_manager.studies.perception_grid``),
and prints per grid value the robustness of each requirement with the truth and
the minimum over the seeds with perception, then the minimum over the grid.

Options: ``--step DEG`` (default 20), ``--seeds N`` (default 5),
``--campaign FILE`` (default campaigns/default.yaml; its first case). A bad
option or campaign file: one line on stderr and exit status 2.
"""
from __future__ import annotations

import argparse
import sys

from ..orchestration.composition import load_bench_campaign
from ..search.case import CampaignError
from ..studies.perception_grid import perception_grid
from .checkout import Checkout
from .parser import ArgumentParser, input_path


def parse_args(argv: list[str], checkout: Checkout) -> argparse.Namespace:
    parser = ArgumentParser(prog="perception_grid.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--step", type=float, default=20.0, help="theta step [deg] (20)")
    parser.add_argument("--seeds", type=int, default=5, help="runs per point (5)")
    parser.add_argument("--campaign", type=input_path, default=checkout.campaign("default"))
    args = parser.parse_args(argv)
    if not args.step > 0 or args.seeds < 1:
        parser.error("--step must be > 0 and --seeds >= 1")
    return args


def main(argv: list[str], checkout: Checkout) -> int:
    """``perception_grid.py ARGV`` in ``checkout``: the exit status (module docstring)."""
    args = parse_args(argv, checkout)
    try:
        campaign = load_bench_campaign(args.campaign)
    except CampaignError as error:
        print(f"perception_grid: {error}", file=sys.stderr)
        return 2
    names = [spec.name for spec in campaign.requirements]
    print(f"{campaign.cases[0].parameters[0].name:>8s}  "
          + "  ".join(f"{n + ' truth':>13s} {n + ' min':>11s}" for n in names))
    truth_min = {n: float("inf") for n in names}
    perceived_min = {n: float("inf") for n in names}
    for point in perception_grid(campaign, args.step, args.seeds):
        for n in names:
            truth_min[n] = min(truth_min[n], point.truth[n])
            perceived_min[n] = min(perceived_min[n], point.worst[n])
        print(f"{point.value:8g}  " + "  ".join(f"{point.truth[n]:+13.3f} {point.worst[n]:+11.3f}"
                                                for n in names), flush=True)
    print("minimum   " + "  ".join(f"{truth_min[n]:+13.3f} {perceived_min[n]:+11.3f}"
                                   for n in names))
    return 0
