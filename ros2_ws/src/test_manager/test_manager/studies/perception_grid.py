"""A case with and without perception: the robustness on a coarse grid, with the truth
and with the "typical coastal" perception and current, and what the perception did.

Every point is simulated on the direct backend (BC-MPC and the monitor), once with
the truth (no perception block) and ``seeds`` times with ``perception: {preset:
typical_coastal}`` and ``environment: {preset: typical_coastal}`` appended to the
case's scenario (run seeds from the campaign seed, the case and the point,
repetitions 0..seeds-1), so every number is reproducible.

- :func:`perception_grid`: the first case along its first parameter (the
  command line ``test_manager.cli.perception_grid``, a first look);
- :func:`perception_study`: any case on its grid thinned by strides, with a
  :class:`PerceptionReport` of each perceived run (the study of docs/RESULTS.md,
  "What perception does to the BC-MPC"; ``test_manager.cli.perception_study``).
"""
from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from stl_monitor.core.requirements import requirements_from_spec
from vessel_sim.core import run_seed

from ..orchestration.ca import BCMPC
from ..orchestration.composition import complete_parameters, requirement_specs
from ..orchestration.direct import DirectResult, simulate
from ..search.campaign import CampaignConfig
from ..search.case import CaseDefinition

COASTAL = ("\nperception: {preset: typical_coastal}\n"
           "environment: {preset: typical_coastal}\n")
#: A track within this of a vessel [m] is on it (the safety distance: a track
#: farther off misplaces its target by more than the CA system keeps clear).
MATCH_DISTANCE = 50.0


@dataclass(frozen=True)
class GridPoint:
    """One grid value of the first parameter (in its unit) and the robustness per
    requirement [-]: with the truth, and the minimum over the seeds with perception."""

    value: float
    truth: dict[str, float]
    worst: dict[str, float]


@dataclass(frozen=True)
class PerceptionReport:
    """What the perception gave the CA system in one run, measured against the truth
    at each decision (a track is on a vessel within :data:`MATCH_DISTANCE`).

    ``initiation`` [s]: per obstacle, the first decision with a track on it
    (inf: never). ``clutter_tracks``: confirmed tracks never on any vessel.
    ``worst_error`` [m]: per obstacle, the largest distance to its nearest
    track at the decisions after its initiation. ``ownship_error`` [m]: the
    largest error of the measured own-ship position.
    """

    initiation: tuple[float, ...]
    clutter_tracks: int
    worst_error: tuple[float, ...]
    ownship_error: float


@dataclass(frozen=True)
class StudyPoint:
    """One grid point of a case: its swept parameters (their units), the robustness
    per requirement [-] with the truth, and per perceived run (its run seed and
    :class:`PerceptionReport`), in repetition order."""

    case: str
    point: dict[str, float]
    truth: dict[str, float]
    perceived: tuple[dict[str, float], ...]
    seeds: tuple[int, ...]
    reports: tuple[PerceptionReport, ...]

    def worst(self, requirement: str) -> tuple[float, int]:
        """The lowest perceived robustness of ``requirement`` and its repetition."""
        values = [run[requirement] for run in self.perceived]
        index = int(np.argmin(values))
        return values[index], index


def perception_report(result: DirectResult) -> PerceptionReport:
    """:class:`PerceptionReport` of a run simulated with perception (``result.perceived``)."""
    trace = result.trace
    n_obstacles = len(trace.obstacle_ids)
    initiation = [math.inf] * n_obstacles
    worst_error = [0.0] * n_obstacles
    on_a_vessel: dict[int, bool] = {}
    ownship_error = 0.0
    for perceived in result.perceived:
        index = int(np.argmin(np.abs(trace.t - perceived.t)))
        own = trace.ownship[index, :2]
        ownship_error = max(ownship_error, float(np.hypot(*(
            np.array([perceived.ownship.north, perceived.ownship.east]) - own))))
        vessels = np.vstack([own[None, :], trace.obstacles[index, :, :2]])
        tracks = np.array([[track.north, track.east] for track in perceived.tracks]).reshape(-1, 2)
        distance = np.hypot(*(tracks[:, None, :] - vessels[None, :, :]).transpose(2, 0, 1))
        for track, row in zip(perceived.tracks, distance):
            on_a_vessel[track.id] = on_a_vessel.get(track.id, False) or bool(
                row.min() <= MATCH_DISTANCE)
        for k in range(n_obstacles):
            nearest = float(distance[:, k + 1].min()) if tracks.size else math.inf
            if math.isinf(initiation[k]) and nearest <= MATCH_DISTANCE:
                initiation[k] = perceived.t
            if not math.isinf(initiation[k]):
                worst_error[k] = max(worst_error[k], nearest)
    return PerceptionReport(tuple(initiation), sum(not on for on in on_a_vessel.values()),
                            tuple(worst_error), ownship_error)


def axis_values(case: CaseDefinition, strides: Sequence[int]) -> list[np.ndarray]:
    """The values of each swept parameter of ``case``, every ``strides[i]``-th grid value."""
    if len(strides) != len(case.parameters) or any(s < 1 for s in strides):
        raise ValueError(f"case {case.name!r} needs one stride >= 1 per parameter "
                         f"({len(case.parameters)}), got {list(strides)}")
    return [np.arange(p.low, p.high + 1e-9 * max(1.0, abs(p.high)), p.step)[::stride]
            for p, stride in zip(case.parameters, strides)]


def simulate_point(campaign: CampaignConfig, case: CaseDefinition, point: Mapping[str, float],
                   seeds: int, ca: str = BCMPC, fixed: Mapping[str, float] | None = None
                   ) -> tuple[DirectResult, list[DirectResult], list[int]]:
    """The run of ``point`` (swept parameters) with the truth and its ``seeds`` runs with
    the coastal perception and their run seeds; ``fixed`` overrides the case's fixed
    parameters."""
    requirements = requirements_from_spec(requirement_specs(campaign))
    sim = {"sample_period": campaign.sim.sample_period, "ca_period": campaign.sim.ca_period,
           "ca": ca}
    parameters = complete_parameters(case, {**case.fixed, **(fixed or {}), **point})
    truth = simulate(case.scenario, parameters, requirements, scenario_source=case.scenario_text,
                     **sim)
    run_seeds = [run_seed(campaign.seed, case.name, point, repetition)
                 for repetition in range(seeds)]
    runs = [simulate(case.scenario, parameters, requirements,
                     scenario_source=case.scenario_text + COASTAL, seed=seed, **sim)
            for seed in run_seeds]
    return truth, runs, run_seeds


def perception_grid(campaign: CampaignConfig, step: float, seeds: int) -> Iterator[GridPoint]:
    """The first case of ``campaign`` along its first parameter from its low to its
    high end in ``step`` (its unit), the other parameters at the case's fixed values
    and the scenario's defaults; one point at a time, ``seeds`` >= 1 perceived runs each."""
    case = campaign.cases[0]
    names = [spec.name for spec in campaign.requirements]
    axis = case.parameters[0]
    for value in np.arange(axis.low, axis.high + 1e-9, step):
        truth, runs, _ = simulate_point(campaign, case, {axis.name: float(value)}, seeds)
        yield GridPoint(float(value), {n: truth.robustness[n] for n in names},
                        {n: min(r.robustness[n] for r in runs) for n in names})


def perception_study(campaign: CampaignConfig, case: CaseDefinition, strides: Sequence[int],
                     seeds: int, fixed: Mapping[str, float] | None = None
                     ) -> Iterator[StudyPoint]:
    """Every point of ``case``'s grid thinned by ``strides`` (first parameter slowest),
    one at a time, with the truth and ``seeds`` >= 1 perceived runs each;
    ``fixed`` overrides the case's fixed parameters (e.g. shorter runs)."""
    names = [spec.name for spec in campaign.requirements]
    for values in _product(axis_values(case, strides)):
        point = {p.name: float(v) for p, v in zip(case.parameters, values)}
        truth, runs, run_seeds = simulate_point(campaign, case, point, seeds, fixed=fixed)
        yield StudyPoint(case.name, point, {n: truth.robustness[n] for n in names},
                         tuple({n: r.robustness[n] for n in names} for r in runs),
                         tuple(run_seeds), tuple(perception_report(r) for r in runs))


def _product(axes: list[np.ndarray]) -> Iterator[tuple[float, ...]]:
    grids = np.meshgrid(*axes, indexing="ij")
    yield from zip(*(g.ravel() for g in grids))


__all__ = ["COASTAL", "MATCH_DISTANCE", "GridPoint", "PerceptionReport", "StudyPoint",
           "axis_values", "perception_grid", "perception_report", "perception_study",
           "simulate_point"]
