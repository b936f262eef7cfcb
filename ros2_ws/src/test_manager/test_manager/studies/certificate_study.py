"""The study that decides the certificate defaults: multiplier × gate × fit on ground truths.

For every ground truth (:class:`~test_manager.studies.ground_truth.GroundTruth`:
the committed Case 1, Case 2 and Case 2 zoom grids, and derived what-if
landscapes such as :func:`~test_manager.studies.study.stricter`), every
requirement, every configuration of :data:`CONFIGURATIONS` and every seed,
Algorithm 1 runs on the looked-up robustness (:func:`study.run_gp`,
separate protocol, no simulation). Per case × requirement × configuration
it reports:

- the verdicts, and **false Verified**: a VERIFIED where the ground truth
  has a failure region at least as wide as the stated resolution
  (:func:`wide_failure`: some grid box RESOLUTION_RATIO·ℓ_i wide on every
  axis i, the shape the resolution was measured with, in which every point
  violates); VERIFIED over narrower failures are counted apart
  (``narrow_verified``): the claim does not cover them;
- the simulations to verdict (median over seeds), and the *floor* at the
  configuration's resolution (:func:`~test_manager.search.certificate.simulation_floor`: no search
  verifies with fewer);
- the normalised errors of the final GP against every valid ground-truth
  point (eq. 24; mean and std, median over seeds), which should be about
  N(0, 1) (std well below 1: under-confident, costs simulations; above 1:
  over-confident, a Verified may be false).

The configurations combine the claim's parts (:mod:`test_manager.search.claims`):
Table 4's fixed ``n_conf = 3`` or a stated δ = :data:`DELTA`; validation gate
off/on; hyperparameters fixed, fitted or the scale of fixed hyperparameters
calibrated by its upper confidence bound (``cal``, ``gp.calibrate_sigma``);
and the stated resolution's boxes covered before a Verified (``cover``,
``gp.cover_resolution``). Each is named by its parts' labels
(:meth:`GPSettings.label`). A false Verified is judged at each
configuration's own stated resolution.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..search import certificate
from ..search.certificate import RESOLUTION_RATIO
from ..search.claims import (CalibratedScale, Check, Confidence, CoverResolution, FittedScale,
                             FixedMultiplier, FixedScale, ScaleModel, StatedDelta,
                             ValidationGate)
from ..search.verifier import GPSettings, Verdict
from . import study
from .ground_truth import GroundTruth

#: The stated confidence of the δ configurations.
DELTA = 0.01


@dataclass(frozen=True)
class Configuration:
    """The parts of a claim a configuration puts on the campaign's settings."""

    confidence: Confidence
    scale: ScaleModel = FixedScale()
    checks: tuple[Check, ...] = ()

    def on(self, base: GPSettings) -> GPSettings:
        """``base`` (κ, σ, σ_ε, n_seed, variance) with these parts."""
        return dataclasses.replace(base, confidence=self.confidence, scale=self.scale,
                                   checks=self.checks)


_TABLE4, _DELTA = FixedMultiplier(), StatedDelta(DELTA)
_GATE, _COVER = ValidationGate(), CoverResolution()
#: The configurations by name (their parts' labels, :meth:`GPSettings.label`).
CONFIGURATIONS: Mapping[str, Configuration] = {
    configuration.on(GPSettings()).label(): configuration for configuration in (
        Configuration(_TABLE4), Configuration(_TABLE4, checks=(_GATE,)),
        Configuration(_TABLE4, FittedScale()), Configuration(_TABLE4, FittedScale(), (_GATE,)),
        Configuration(_DELTA), Configuration(_DELTA, checks=(_GATE,)),
        Configuration(_DELTA, FittedScale()), Configuration(_DELTA, FittedScale(), (_GATE,)),
        Configuration(_DELTA, CalibratedScale()),
        Configuration(_DELTA, CalibratedScale(), (_GATE,)),
        Configuration(_DELTA, checks=(_GATE, _COVER)),
        Configuration(_DELTA, CalibratedScale(), (_COVER,)),
        Configuration(_DELTA, CalibratedScale(), (_GATE, _COVER)),
        Configuration(_DELTA, FittedScale(), (_COVER,)))}


def settings_for(name: str, base: GPSettings) -> GPSettings:
    """``base`` (the campaign's settings: κ, σ, σ_ε, n_seed, variance) with the
    parts of configuration ``name``."""
    if name not in CONFIGURATIONS:
        raise study.StudyError(f"unknown configuration {name!r}; known: {', '.join(CONFIGURATIONS)}")
    return CONFIGURATIONS[name].on(base)


def wide_failure(truth: GroundTruth, requirement: str,
                 ratio: float = RESOLUTION_RATIO) -> bool:
    """True when some box ``ratio``·ℓ_i wide on every axis (grid points with
    |p_i − c_i| ≤ ratio·ℓ_i/2 around a grid point c, clipped to the grid) violates
    everywhere."""
    violating = (np.nan_to_num(truth.values(requirement), nan=np.inf) < 0) & truth.valid
    return bool(certificate.box_centres(violating, truth.case, ratio).any())


@dataclass(frozen=True)
class CellResult:
    """One case × requirement × configuration over seeds (see the module docstring)."""

    case: str
    requirement: str
    configuration: str
    truth: str
    wide_failure: bool
    verdicts: Mapping[str, int]
    false_verified: int
    narrow_verified: int
    median_simulations: float
    error_mean: float
    error_std: float
    gate_events: int
    floor: int


def study_cell(truth: GroundTruth, requirement: str, configuration: str, base: GPSettings, *,
               seeds: Sequence[int], budget: int) -> CellResult:
    """Algorithm 1 with ``configuration`` on ``requirement`` of ``truth`` for every seed."""
    pair = study.pair_truth(truth, requirement)
    settings = settings_for(configuration, base)
    ratio = settings.resolution_ratio()
    wide = wide_failure(truth, requirement, ratio)
    verdicts: list[str] = []
    simulations, means, stds = [], [], []
    gate_events = 0
    for seed in seeds:
        search = study.run_gp(truth, [requirement], mode="separate", settings=settings,
                              seed=seed, budget=budget)
        run = search.runs[requirement]
        verdicts.append(run.verdict.name)
        simulations.append(run.simulations)
        errors = study.validate(search, truth, requirement).reference
        means.append(errors.mean)
        stds.append(errors.std)
        gate_events += len(search.states[requirement].gate)
    verified = verdicts.count(Verdict.VERIFIED.name)
    return CellResult(
        case=truth.case.name, requirement=requirement, configuration=configuration,
        truth=pair.verdict.name, wide_failure=wide,
        verdicts={name: verdicts.count(name) for name in sorted(set(verdicts))},
        false_verified=verified if wide else 0,
        narrow_verified=verified if pair.falsifiable and not wide else 0,
        median_simulations=float(np.median(simulations)), error_mean=float(np.median(means)),
        error_std=float(np.median(stds)), gate_events=gate_events,
        floor=certificate.simulation_floor(truth.case, ratio))


def run_study(truths: Sequence[GroundTruth], base: GPSettings, *, seeds: Sequence[int],
              budget: int, configurations: Sequence[str] = tuple(CONFIGURATIONS),
              progress=None) -> list[CellResult]:
    """Every requirement of every ground truth under every configuration."""
    cells = []
    for truth in truths:
        for requirement in truth.requirements:
            for configuration in configurations:
                if progress is not None:
                    progress(f"{truth.case.name} / {requirement} / {configuration}")
                cells.append(study_cell(truth, requirement, configuration, base, seeds=seeds,
                                        budget=budget))
    return cells


def _verdicts(cell: CellResult) -> str:
    return ", ".join(f"{count} {name[0]}" for name, count in cell.verdicts.items())


def table(cells: Sequence[CellResult]) -> str:
    """The study table as Markdown, one row per case × requirement × configuration."""
    lines = ["| case | requirement | truth | failure ≥ resolution | configuration | verdicts "
             "(V/F/I) | false Verified | Verified over narrower failure | simulations (median) "
             "| vs table4 | floor | error mean | error std | gate events |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    reference = {(c.case, c.requirement): c.median_simulations for c in cells
                 if c.configuration == "table4"}
    for c in cells:
        base = reference.get((c.case, c.requirement))
        ratio = "—" if not base else f"{c.median_simulations / base:.2f}×"
        lines.append(f"| {c.case} | {c.requirement} | {c.truth} | {'yes' if c.wide_failure else 'no'}"
                     f" | {c.configuration} | {_verdicts(c)} | {c.false_verified} | "
                     f"{c.narrow_verified} | {c.median_simulations:g} | {ratio} | {c.floor} | "
                     f"{c.error_mean:+.2f} | {c.error_std:.2f} | {c.gate_events} |")
    return "\n".join(lines)


def totals(cells: Sequence[CellResult]) -> dict[str, dict[str, float]]:
    """Per configuration: false Verified, narrower-failure Verified, verified pairs' total
    median simulations, and the error std's range over cells."""
    result = {}
    for name in dict.fromkeys(c.configuration for c in cells):
        mine = [c for c in cells if c.configuration == name]
        verifying = [c for c in mine if c.verdicts.get("VERIFIED", 0) * 2 > sum(c.verdicts.values())]
        result[name] = {"false_verified": sum(c.false_verified for c in mine),
                        "narrow_verified": sum(c.narrow_verified for c in mine),
                        "verifying_pairs": len(verifying),
                        "simulations_verifying": sum(c.median_simulations for c in verifying),
                        "error_std_min": min(c.error_std for c in mine),
                        "error_std_max": max(c.error_std for c in mine)}
    return result


def totals_table(cells: Sequence[CellResult]) -> str:
    """One row per configuration: the numbers the default is chosen by."""
    lines = ["| configuration | false Verified | Verified over narrower failure | pairs verified "
             "(majority of seeds) | their simulations (sum of medians) | error std range |",
             "|---|---|---|---|---|---|"]
    for name, t in totals(cells).items():
        lines.append(f"| {name} | {t['false_verified']} | {t['narrow_verified']} | "
                     f"{t['verifying_pairs']} | {t['simulations_verifying']:g} | "
                     f"{t['error_std_min']:.2f} … {t['error_std_max']:.2f} |")
    return "\n".join(lines)
