"""Which parameters drive the robustness of a candidate search, near its worst point.

For a case searched on candidates (``search/falsifier.py``: 6-12 parameters,
no grid to draw), the report fits its own GP to every observation
(:func:`model`): the bench's Matérn 5/2 with a constant mean, σ and one
length scale per parameter fitted, each between a tenth of its parameter's
range and the whole range. The search's GP is never smoother than the
campaign's ℓ (a cautious search), so a parameter that does not matter keeps
that ℓ and, in ten dimensions with tens of runs, its mean along any axis
just returns to the prior mean away from the runs: every parameter then
looked alike (test_falsifier.py). Per requirement, the report states:

- the fitted **length scale** as a share of the parameter's range: short
  means the robustness changes fast along it, the whole range that it does
  not change measurably;
- the **local effect**: the spread (max − min) of the model's mean along the
  parameter's whole range through the worst point (the counterexample, else
  the lowest observation), the others held there [-], a one-at-a-time
  sensitivity of the model.

Parameters are ranked by local effect; the slices of the report show the same
model for every pair of the :data:`SLICED` highest ranked.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..search.falsifier import Falsifier
from ..search.gp import GaussianProcess

#: Points along each parameter for its local effect.
SWEEP_POINTS = 41
#: Parameters whose pairs are sliced in the report (6 pairs of 4).
SLICED = 4


@dataclass(frozen=True)
class Sensitivity:
    """One parameter's fitted ``length_scale`` [its unit], its ``relative`` share of
    the range, and its ``effect`` [-] near the worst point."""

    parameter: str
    unit: str
    length_scale: float
    relative: float
    effect: float

    def to_dict(self) -> dict[str, object]:
        return {"parameter": self.parameter, "unit": self.unit,
                "length_scale": self.length_scale, "relative_length_scale": self.relative,
                "effect": self.effect}


def model(verifier: Falsifier) -> GaussianProcess:
    """The report's GP of every observation of ``verifier`` (module docstring), in
    parameter units."""
    spans = [p.high - p.low for p in verifier.case.parameters]
    settings = verifier.settings
    gp = GaussianProcess(spans, sigma=settings.sigma, sigma_n=settings.sigma_n,
                         variance=settings.variance, fit_hyperparameters=True)
    return gp.fit(*verifier.observed())


def sensitivities(gp: GaussianProcess, verifier: Falsifier, through: Mapping[str, float]
                  ) -> list[Sensitivity]:
    """Every swept parameter's :class:`Sensitivity` under ``gp`` (:func:`model`) at
    ``through``, highest effect first (ties in parameter order)."""
    case = verifier.case
    row = np.array([float(through[name]) for name in case.names])
    _, scales = gp.hyperparameters_
    found = []
    for axis, parameter in enumerate(case.parameters):
        points = np.tile(row, (SWEEP_POINTS, 1))
        points[:, axis] = np.linspace(parameter.low, parameter.high, SWEEP_POINTS)
        mean, _ = gp.posterior(points)
        found.append(Sensitivity(parameter.name, parameter.unit, float(scales[axis]),
                                 float(scales[axis]) / (parameter.high - parameter.low),
                                 float(mean.max() - mean.min())))
    order = sorted(range(len(found)), key=lambda i: (-found[i].effect, i))
    return [found[i] for i in order]


def sliced_pairs(ranked: list[Sensitivity], names: tuple[str, ...]) -> list[tuple[int, int]]:
    """The axis pairs (in parameter order) of the :data:`SLICED` highest ranked."""
    axes = sorted(names.index(s.parameter) for s in ranked[:SLICED])
    return [(i, j) for n, i in enumerate(axes) for j in axes[n + 1:]]
