"""The resolution of a Verified claim, measured on spike landscapes of known width.

No finite sample rules out a failure region narrower than the sampling can
see: a GP that has never observed inside a narrow dip predicts the smooth
landscape around it and may verify. The *resolution* of a campaign's
settings is the narrowest failure region they find; this module measures it
offline (no simulation), by running Algorithm 1 (:class:`Verifier`) on
synthetic landscapes:

- a constant positive ``base`` robustness [-] everywhere (the easiest
  landscape to verify, so the one sampled most sparsely: the worst case for
  finding a hidden failure),
- except a box, the *spike*, of robustness ``depth`` < 0: every grid point
  with |p_i − c_i| ≤ w_i/2 on every axis i, where w_i = ``k``·ℓ_i is the
  spike's width in units of the campaign's length scale ℓ_i and the centre c
  is a grid point drawn uniformly (``numpy.random.default_rng((seed,
  SPIKE_STREAM))``). A box leaks nothing outside it, so no observation near
  the spike hints at it: again the worst case.

A trial *detects* the spike when its verdict is FALSIFIED (an observation
landed in the box). :func:`measure` counts the detections per width over
``trials`` centres × LHS seeds; the measured resolution ratio is the smallest
tested k from which on every trial detects (:attr:`ResolutionTable.ratio`).
With n trials and no miss, the one-sided 95 % upper bound of the miss rate
is 1 − 0.05^(1/n) (:func:`miss_rate_bound`): 100 trials bound it by 3 %,
so a stated δ = 0.01 needs ~300 trials per width. The claim reads "no failure
box wider than k·ℓ_i along every axis i": the resolution in parameter units
is k·ℓ_i (:func:`resolution_of`).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..search.case import CaseDefinition
from ..search.verifier import GPSettings, Verdict, Verifier

#: Spike widths k (in length scales) the measurement tries, narrowest first.
WIDTHS = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0)
#: Base robustness [-] outside the spike, and the spike's robustness.
BASE = 0.6
DEPTH = -0.2
#: Random stream of the spike centres (second element of the rng seed).
SPIKE_STREAM = 17


def spike_landscape(case: CaseDefinition, centre: int, width: float, *, base: float = BASE,
                    depth: float = DEPTH) -> np.ndarray:
    """Robustness (n_points,) [-]: ``base`` except ``depth`` in the box of half-width
    ``width``·ℓ_i/2 around grid point ``centre`` (flat index) on every axis i."""
    grid = case.grid
    half = 0.5 * width * np.asarray(case.length_scales, dtype=float)
    inside = np.all(np.abs(grid - grid[centre]) <= half + 1e-9, axis=1)
    return np.where(inside, depth, base)


def run_on_values(verifier: Verifier, values: np.ndarray) -> Verifier:
    """Ask/tell ``verifier`` on a landscape (flat grid order) until its verdict."""
    while verifier.verdict is Verdict.RUNNING:
        point = verifier.ask()
        if point is None:
            break
        verifier.tell(point, float(values[verifier.case.index_of(point)]))
    return verifier


@dataclass(frozen=True)
class WidthResult:
    """``detected`` of ``trials`` spikes of width ``width`` (length scales) found
    (FALSIFIED); ``verified`` of them missed with a Verified verdict;
    ``points`` the median number of grid points inside the box; ``simulations``
    the median simulations to verdict."""

    width: float
    trials: int
    detected: int
    verified: int
    points: float
    simulations: float


@dataclass(frozen=True)
class ResolutionTable:
    """Spike detections per width for one case geometry and GP settings."""

    case: str
    length_scales: tuple[float, ...]
    units: tuple[str, ...]
    rows: tuple[WidthResult, ...]

    @property
    def ratio(self) -> float | None:
        """Smallest tested width (length scales) from which every trial, at it and
        at every wider width, detected the spike; None if none did."""
        ratio = None
        for row in reversed(self.rows):
            if row.detected < row.trials:
                break
            ratio = row.width
        return ratio

    def resolution(self) -> tuple[float, ...] | None:
        """The measured resolution per axis [units]: ratio·ℓ_i (None if no width was found
        every time)."""
        ratio = self.ratio
        return None if ratio is None else resolution_of(ratio, self.length_scales)


def resolution_of(ratio: float, length_scales: Sequence[float]) -> tuple[float, ...]:
    """Per axis: the failure width [units] ``ratio`` length scales wide."""
    return tuple(float(ratio * s) for s in length_scales)


def miss_rate_bound(trials: int, confidence: float = 0.95) -> float:
    """One-sided upper bound of the miss rate after ``trials`` trials without a miss."""
    return float(1.0 - (1.0 - confidence) ** (1.0 / trials))


def measure(case: CaseDefinition, settings: GPSettings, *, widths: Sequence[float] = WIDTHS,
            centres: int = 10, seeds: Sequence[int] = (0,), budget: int = 300,
            base: float = BASE, depth: float = DEPTH) -> ResolutionTable:
    """Run Algorithm 1 with ``settings`` on ``centres`` spike landscapes per width
    and LHS seed (see the module docstring); deterministic."""
    requirement = case.requirements[0]
    rows = []
    for width in widths:
        centre_rng = np.random.default_rng((int(round(1000 * width)), SPIKE_STREAM))
        detected = verified = 0
        points, simulations = [], []
        for centre in centre_rng.choice(case.n_points, size=centres, replace=False):
            values = spike_landscape(case, int(centre), width, base=base, depth=depth)
            points.append(int(np.sum(values < 0)))
            for seed in seeds:
                verifier = run_on_values(Verifier(case, requirement, budget=budget, seed=seed,
                                                  settings=settings), values)
                detected += verifier.verdict is Verdict.FALSIFIED
                verified += verifier.verdict is Verdict.VERIFIED
                simulations.append(verifier.n_obs)
        rows.append(WidthResult(width, centres * len(seeds), detected, verified,
                                float(np.median(points)), float(np.median(simulations))))
    return ResolutionTable(case.name, tuple(case.length_scales),
                           tuple(p.unit for p in case.parameters), tuple(rows))


def table_markdown(table: ResolutionTable) -> str:
    """One Markdown table: width, points in the box, detected, missed as Verified."""
    scales = ", ".join(f"{s:g} {u}" for s, u in zip(table.length_scales, table.units))
    lines = [f"| width (ℓ = {scales}) | grid points in box | detected | missed, Verified | "
             "simulations (median) |", "|---|---|---|---|---|"]
    for row in table.rows:
        width = ", ".join(f"{row.width * s:g} {u}" for s, u in zip(table.length_scales,
                                                                    table.units))
        lines.append(f"| {row.width:g} ℓ ({width}) | {row.points:g} | {row.detected}/{row.trials}"
                     f" | {row.verified} | {row.simulations:g} |")
    return "\n".join(lines)
