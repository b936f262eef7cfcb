"""Which parameters drive the robustness near the worst point of a candidate search.

For a case searched on candidates (``search/falsifier.py``: 6-12 parameters,
no grid to draw), the report states, per requirement, two views of each
parameter near the worst point found (the counterexample, else the lowest
observation):

- the GP's **length scale** (fitted on the observations nearest that point,
  bounded by the campaign's: ``search/gp.py``) as a share of the parameter's
  range: short means the robustness changes fast along it;
- the **local effect**: the spread (max − min) of the local GP's mean along
  the parameter's whole range through the worst point, the others held
  there [-], a one-at-a-time sensitivity of the model.

Parameters are ranked by local effect; the slices of the report are drawn
for every pair of the :data:`SLICED` highest ranked.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..search.falsifier import Falsifier

#: Points along each parameter for its local effect.
SWEEP_POINTS = 41
#: Parameters whose pairs are sliced in the report (6 pairs of 4).
SLICED = 4


@dataclass(frozen=True)
class Sensitivity:
    """One parameter's ``length_scale`` [its unit], its ``relative`` share of the
    range, and its ``effect`` [-] near the worst point."""

    parameter: str
    unit: str
    length_scale: float
    relative: float
    effect: float

    def to_dict(self) -> dict[str, object]:
        return {"parameter": self.parameter, "unit": self.unit,
                "length_scale": self.length_scale, "relative_length_scale": self.relative,
                "effect": self.effect}


def sensitivities(verifier: Falsifier, through: Mapping[str, float]) -> list[Sensitivity]:
    """Every swept parameter's :class:`Sensitivity` at ``through``, highest effect first
    (ties in parameter order)."""
    case = verifier.case
    row = np.array([float(through[name]) for name in case.names])
    scales = verifier.length_scales()
    found = []
    for axis, parameter in enumerate(case.parameters):
        points = np.tile(row, (SWEEP_POINTS, 1))
        points[:, axis] = np.linspace(parameter.low, parameter.high, SWEEP_POINTS)
        mean, _ = verifier.local_posterior(through, points)
        found.append(Sensitivity(parameter.name, parameter.unit, scales[axis],
                                 scales[axis] / (parameter.high - parameter.low),
                                 float(mean.max() - mean.min())))
    order = sorted(range(len(found)), key=lambda i: (-found[i].effect, i))
    return [found[i] for i in order]


def sliced_pairs(ranked: list[Sensitivity], names: tuple[str, ...]) -> list[tuple[int, int]]:
    """The axis pairs (in parameter order) of the :data:`SLICED` highest ranked."""
    axes = sorted(names.index(s.parameter) for s in ranked[:SLICED])
    return [(i, j) for n, i in enumerate(axes) for j in axes[n + 1:]]
