"""Validation of the GP model by normalised errors (paper eq. 24).

If the GP's assumptions hold, the normalised error

    e_n(p) = (f_ρ(p) − mean(p)) / std(p)

is N(0, 1). A mean well below 0 says the GP over-estimates robustness; a std
above 1 says it is over-confident. Two sources of true values:

- :func:`reference_errors`: a reference set (e.g. a dense grid of
  simulations), against a GP fitted to the verifier's observations — the
  paper's validation of its case study.
- :func:`cross_validation_errors`: k-fold cross-validation from the
  observations alone (the paper's suggestion for users). Fold of the i-th
  observation = i mod k (round-robin in observation order, deterministic;
  the adaptive search visits regions in turn, so each fold spreads over
  the parameter space). Each fold is predicted by a fresh GP with the same
  settings trained on the other folds (hyperparameters refitted per fold
  when the model fits them).

The std is the model's own (latent or observation, see
:mod:`test_manager.search.gp`), so validation judges the std the verifier used.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from .gp import GaussianProcess


class ValidationError(ValueError):
    """Bad input to a validation (shapes, non-finite values, k, zero std)."""


@dataclass(frozen=True)
class NormalizedErrors:
    """Normalised errors and the data for their histogram and probability plot.

    ``histogram_density`` over ``histogram_edges`` is normalised to unit
    area, ``normal_density`` is the N(0,1) pdf at the bin centres.
    ``probplot_quantiles`` (theoretical N(0,1) quantiles) against
    ``probplot_ordered`` (sorted errors) is the normal probability plot, and
    ``probplot_fit`` is (slope, intercept, r) of its least-squares line.
    """

    errors: np.ndarray
    mean: float
    std: float
    histogram_density: np.ndarray
    histogram_edges: np.ndarray
    normal_density: np.ndarray
    probplot_quantiles: np.ndarray
    probplot_ordered: np.ndarray
    probplot_fit: tuple[float, float, float]


def normalized_errors(truth: np.ndarray, mean: np.ndarray, std: np.ndarray, *,
                      bins: int | str = "auto") -> NormalizedErrors:
    """e_n = (truth − mean)/std (eq. 24) and its summary. ``std`` is the
    sample standard deviation (ddof = 1)."""
    truth, mean, std = (np.asarray(a, dtype=float).ravel() for a in (truth, mean, std))
    if not truth.size == mean.size == std.size or truth.size < 2:
        raise ValidationError(f"truth, mean and std must have one equal length >= 2, "
                              f"got {truth.size}, {mean.size}, {std.size}")
    for name, array in (("truth", truth), ("mean", mean), ("std", std)):
        if not np.all(np.isfinite(array)):
            raise ValidationError(f"{name}[{int(np.flatnonzero(~np.isfinite(array))[0])}] is not finite")
    if np.any(std <= 0):
        raise ValidationError(f"std[{int(np.flatnonzero(std <= 0)[0])}] is {std[std <= 0][0]}; "
                              f"every std must be > 0 to normalise")
    errors = (truth - mean) / std
    density, edges = np.histogram(errors, bins=bins, density=True)
    (quantiles, ordered), (slope, intercept, r) = stats.probplot(errors, dist="norm")
    return NormalizedErrors(
        errors=errors, mean=float(np.mean(errors)), std=float(np.std(errors, ddof=1)),
        histogram_density=density, histogram_edges=edges,
        normal_density=stats.norm.pdf(0.5 * (edges[:-1] + edges[1:])),
        probplot_quantiles=quantiles, probplot_ordered=ordered,
        probplot_fit=(float(slope), float(intercept), float(r)))


def reference_errors(model: GaussianProcess, points: np.ndarray, truth: np.ndarray, *,
                     bins: int | str = "auto") -> NormalizedErrors:
    """Normalised errors of a fitted ``model`` against true robustness
    ``truth`` (n,) [-] at reference ``points`` (n, k) [units]."""
    mean, std = model.posterior(points)
    return normalized_errors(truth, mean, std, bins=bins)


def cross_validation_errors(model: GaussianProcess, points: np.ndarray,
                            robustness: np.ndarray, *, k: int = 5,
                            bins: int | str = "auto") -> NormalizedErrors:
    """k-fold cross-validated normalised errors of the observations.

    ``model`` supplies the settings (it is cloned per fold, never refitted
    itself); ``points`` (n, k) [units] and ``robustness`` (n,) [-] are the
    observations; the i-th observation is in fold i mod k.
    """
    points = np.asarray(points, dtype=float)
    robustness = np.asarray(robustness, dtype=float)
    n = robustness.size
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 2 <= k <= n:
        raise ValidationError(f"k must be an integer in [2, {n}] (the number of "
                              f"observations), got {k!r}")
    if points.shape[0] != n:
        raise ValidationError(f"points has {points.shape[0]} rows but robustness has {n} values")
    folds = np.arange(n) % k
    mean, std = np.empty(n), np.empty(n)
    for fold in range(k):
        held_out = folds == fold
        fold_model = model.clone().fit(points[~held_out], robustness[~held_out])
        mean[held_out], std[held_out] = fold_model.posterior(points[held_out])
    return normalized_errors(robustness, mean, std, bins=bins)
