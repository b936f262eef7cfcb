"""Candidate points for a search without a grid: the unit cube of a case, uniform
draws and scrambled Sobol points in a trust region.

A case whose grid does not fit (continuous ranges, or too many grid points;
:meth:`~test_manager.search.case.CaseDefinition.grid_fits`) is searched on
candidates drawn afresh for every ask (``search/falsifier.py``). Everything
here works in the case's unit cube u ∈ [0, 1]^k, u_i = (x_i − low_i) /
(high_i − low_i), and maps back to parameter values [their units]; a stepped
axis is snapped to its grid values (so a huge grid is searched on its own
points), a continuous one is not.

Random numbers come only from the ``numpy.random.Generator`` passed in, and
Sobol points from ``scipy.stats.qmc.Sobol`` scrambled with it: a candidate
set is a deterministic function of its seed.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.stats import qmc

from .case import CaseDefinition

#: TuRBO's rule (Eriksson et al. 2019): perturb each coordinate of the centre with
#: probability min(1, PERTURBED_COORDINATES / k), at least one, so that in many
#: dimensions a candidate stays close to the centre on most axes.
PERTURBED_COORDINATES = 20


class UnitCube:
    """The swept parameters of ``case`` as the unit cube [0, 1]^k.

    ``lows``, ``spans`` [units]; ``stepped`` marks the axes with a step, whose
    values snap to their grid (``counts`` values each; 0 on continuous axes).
    """

    def __init__(self, case: CaseDefinition) -> None:
        self.case = case
        self.names = case.names
        self.lows = np.array([p.low for p in case.parameters])
        self.spans = np.array([p.high - p.low for p in case.parameters])
        self.stepped = np.array([not p.continuous for p in case.parameters])
        self.counts = np.array([0 if p.continuous else p.count for p in case.parameters])
        # A one-point axis has span 0: it maps to u = 0.
        self._divisor = np.where(self.spans > 0, self.spans, 1.0)

    @property
    def dims(self) -> int:
        """Number of swept parameters k."""
        return len(self.names)

    def length_scales(self) -> np.ndarray:
        """The case's length scales in unit-cube coordinates (ℓ_i / span_i)."""
        return self.case.length_scales / self._divisor

    def to_unit(self, points: np.ndarray) -> np.ndarray:
        """(n, k) parameter values [units] -> (n, k) unit-cube coordinates."""
        return (np.atleast_2d(points) - self.lows) / self._divisor

    def from_unit(self, units: np.ndarray) -> np.ndarray:
        """(n, k) unit-cube coordinates -> parameter values [units], clipped to the
        box; a stepped axis snaps to its nearest grid value."""
        units = np.clip(np.atleast_2d(units), 0.0, 1.0)
        snapped = np.where(self.stepped & (self.counts > 1),
                           np.rint(units * np.maximum(self.counts - 1, 1))
                           / np.maximum(self.counts - 1, 1), units)
        return self.lows + snapped * self.spans

    def as_point(self, values: np.ndarray) -> dict[str, float]:
        """One row of parameter values as {name: value}, exactly as the case asks it."""
        return self.case.canonical(dict(zip(self.names, (float(v) for v in values))))

    def as_row(self, point: Mapping[str, float]) -> np.ndarray:
        """{name: value} -> one row of parameter values (k,) [units]."""
        return np.array([float(point[name]) for name in self.names])

    def uniform(self, rng: np.random.Generator, n: int = 1) -> np.ndarray:
        """``n`` independent uniform draws from the parameter space, (n, k) [units]:
        uniform on every continuous range, uniform over the values of a stepped one
        (each grid value equally likely, the ends included)."""
        units = rng.random((n, self.dims))
        steps = np.maximum(self.counts - 1, 1)
        on_grid = np.minimum(np.floor(units * self.counts), self.counts - 1) / steps
        return self.lows + np.where(self.stepped, on_grid, units) * self.spans


def sobol(n: int, dims: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` scrambled Sobol points in [0, 1]^dims (Owen scrambling seeded by ``rng``;
    ``n`` a power of two keeps the sequence balanced)."""
    return qmc.Sobol(dims, scramble=True, seed=rng).random(n)


def trust_region(centre: np.ndarray, length: float, weights: np.ndarray, n: int,
                 rng: np.random.Generator) -> np.ndarray:
    """``n`` TuRBO candidates in the trust region around ``centre`` (unit cube):
    the box of side ``length``·weights_i centred there (clipped to the cube), filled
    with scrambled Sobol points, each of which keeps the centre's value on the
    coordinates it does not perturb (:data:`PERTURBED_COORDINATES`)."""
    dims = centre.size
    lower = np.clip(centre - weights * length / 2.0, 0.0, 1.0)
    upper = np.clip(centre + weights * length / 2.0, 0.0, 1.0)
    filled = lower + (upper - lower) * sobol(n, dims, rng)
    mask = rng.random((n, dims)) <= min(1.0, PERTURBED_COORDINATES / dims)
    lonely = ~mask.any(axis=1)
    mask[np.flatnonzero(lonely), rng.integers(0, dims, size=int(lonely.sum()))] = True
    return np.where(mask, filled, centre)


def region_weights(length_scales: np.ndarray) -> np.ndarray:
    """TuRBO's per-axis shape of the trust region from length scales (unit cube):
    proportional to ℓ_i, with geometric mean 1."""
    scales = np.asarray(length_scales, dtype=float)
    return scales / np.exp(np.mean(np.log(scales)))
