"""Case 1 with and without perception: the robustness on a coarse grid of the first
parameter, with the truth and with the "typical coastal" perception and current.

Every point is simulated on the direct backend (BC-MPC and the monitor), once with
the truth (no perception block) and ``seeds`` times with ``perception: {preset:
typical_coastal}`` and ``environment: {preset: typical_coastal}`` appended to the
case's scenario (run seeds from the campaign seed, the case and the point,
repetitions 0..seeds-1). A first look at what perception does to the BC-MPC, not
the RESULTS study (docs/RESULTS.md). The command line is
``test_manager.cli.perception_grid``.
"""
from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from stl_monitor.core.requirements import requirements_from_spec
from vessel_sim.core import run_seed

from ..orchestration.composition import complete_parameters, requirement_specs
from ..orchestration.direct import simulate
from ..search.campaign import CampaignConfig

COASTAL = ("\nperception: {preset: typical_coastal}\n"
           "environment: {preset: typical_coastal}\n")


@dataclass(frozen=True)
class GridPoint:
    """One grid value of the first parameter (in its unit) and the robustness per
    requirement [-]: with the truth, and the minimum over the seeds with perception."""

    value: float
    truth: dict[str, float]
    worst: dict[str, float]


def perception_grid(campaign: CampaignConfig, step: float, seeds: int) -> Iterator[GridPoint]:
    """The first case of ``campaign`` along its first parameter from its low to its
    high end in ``step`` (its unit), the other parameters at the case's fixed values
    and the scenario's defaults; one point at a time, ``seeds`` >= 1 perceived runs each."""
    case = campaign.cases[0]
    names = [spec.name for spec in campaign.requirements]
    requirements = requirements_from_spec(requirement_specs(campaign))
    sim = {"sample_period": campaign.sim.sample_period, "ca_period": campaign.sim.ca_period}
    axis = case.parameters[0]
    for value in np.arange(axis.low, axis.high + 1e-9, step):
        point = {axis.name: float(value)}
        parameters = complete_parameters(case, {**case.fixed, **point})
        truth = simulate(case.scenario, parameters, requirements,
                         scenario_source=case.scenario_text, **sim).robustness
        runs = [simulate(case.scenario, parameters, requirements,
                         scenario_source=case.scenario_text + COASTAL,
                         seed=run_seed(campaign.seed, case.name, point, repetition),
                         **sim).robustness for repetition in range(seeds)]
        yield GridPoint(float(value), {n: truth[n] for n in names},
                        {n: min(r[n] for r in runs) for n in names})


__all__ = ["COASTAL", "GridPoint", "perception_grid"]
