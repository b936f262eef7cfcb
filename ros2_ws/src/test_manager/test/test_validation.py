"""Normalised errors (eq. 24): exact on hand examples, N(0,1) on functions
drawn from the GP prior itself, and clearly not N(0,1) for a wrong model."""
import functools

import numpy as np
import pytest
from scipy import stats

from test_manager.search.gp import GaussianProcess
from test_manager.search.validation import (ValidationError, cross_validation_errors,
                                          normalized_errors, reference_errors)

GRID = np.linspace(-160.0, 160.0, 321)[:, None]  # Case 1, deg
SIGMA_N = 0.02
DRAWS = 20  # prior functions pooled per test; errors within one draw are correlated


@functools.cache
def prior_factor() -> np.ndarray:
    K = GaussianProcess([10.0]).kernel_(GRID)
    return np.linalg.cholesky(K + 1e-10 * np.eye(len(GRID)))


def prior_draw(rng: np.random.Generator):
    """A function on GRID drawn from the GP prior (σ = 0.5, ℓ = 10 deg)."""
    return prior_factor() @ rng.standard_normal(len(GRID))


def observe(rng, f, n_obs):
    """Noisy observations (eq. 13) of f at distinct random grid points."""
    index = rng.choice(len(GRID), n_obs, replace=False)
    return index, f[index] + SIGMA_N * rng.standard_normal(n_obs)


def pooled_reference_errors(seed, variance, length_scale=10.0):
    errors = []
    for draw in range(DRAWS):
        rng = np.random.default_rng([seed, draw])
        f = prior_draw(rng)
        index, y = observe(rng, f, 40)
        model = GaussianProcess([length_scale], variance=variance).fit(GRID[index], y)
        rest = np.setdiff1d(np.arange(len(GRID)), index)
        # Latent std predicts f itself; observation std predicts a new noisy observation.
        truth = f[rest] if variance == "latent" else f[rest] + SIGMA_N * rng.standard_normal(rest.size)
        errors.append(reference_errors(model, GRID[rest], truth).errors)
    return normalized_errors(np.concatenate(errors), np.zeros(sum(map(len, errors))),
                             np.ones(sum(map(len, errors))))


@pytest.mark.parametrize("variance", ["latent", "observation"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_reference_errors_of_prior_functions_are_standard_normal(seed, variance):
    summary = pooled_reference_errors(seed, variance)
    assert abs(summary.mean) < 0.2
    assert abs(summary.std - 1.0) < 0.2


def test_too_long_length_scale_shows_as_overconfidence():
    # The paper: a length scale chosen too large gives a std of e_n above 1.
    summary = pooled_reference_errors(1, "latent", length_scale=30.0)
    assert summary.std > 2.0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_cross_validation_errors_of_prior_functions_are_standard_normal(seed):
    errors = []
    for draw in range(DRAWS):
        rng = np.random.default_rng([seed, draw])
        f = prior_draw(rng)
        index, y = observe(rng, f, 60)
        errors.append(cross_validation_errors(GaussianProcess([10.0], variance="observation"),
                                              GRID[index], y, k=5).errors)
    pooled = np.concatenate(errors)
    assert abs(pooled.mean()) < 0.2
    assert abs(pooled.std(ddof=1) - 1.0) < 0.2


def test_normalized_errors_by_hand():
    summary = normalized_errors([1.0, 2.0, -3.0, 0.5], [0.0, 0.0, 0.0, 0.5], [1.0, 2.0, 3.0, 0.25],
                                bins=4)
    np.testing.assert_array_equal(summary.errors, [1.0, 1.0, -1.0, 0.0])
    assert summary.mean == pytest.approx(0.25)
    assert summary.std == pytest.approx(np.sqrt(np.sum((np.array([1, 1, -1, 0]) - 0.25) ** 2) / 3))
    np.testing.assert_array_equal(summary.probplot_ordered, [-1.0, 0.0, 1.0, 1.0])
    assert np.all(np.diff(summary.probplot_quantiles) > 0)
    assert np.sum(summary.histogram_density * np.diff(summary.histogram_edges)) == pytest.approx(1.0)
    centres = 0.5 * (summary.histogram_edges[1:] + summary.histogram_edges[:-1])
    np.testing.assert_allclose(summary.normal_density, stats.norm.pdf(centres))


def test_cross_validation_folds_are_round_robin_and_deterministic():
    rng = np.random.default_rng(0)
    index, y = observe(rng, prior_draw(rng), 12)
    model = GaussianProcess([10.0])
    first = cross_validation_errors(model, GRID[index], y, k=3)
    assert np.array_equal(first.errors, cross_validation_errors(model, GRID[index], y, k=3).errors)
    # Fold 0 holds observations 0, 3, 6, 9: a GP on the others predicts them.
    held = np.arange(12) % 3 == 0
    mean, std = GaussianProcess([10.0]).fit(GRID[index][~held], y[~held]).posterior(GRID[index][held])
    np.testing.assert_allclose(first.errors[held], (y[held] - mean) / std, rtol=1e-12)
    assert model.n_obs == 0  # the settings model is never fitted itself


@pytest.mark.parametrize("call, message", [
    (lambda: normalized_errors([1.0, 2.0], [0.0, 0.0], [1.0, 0.0]), r"std\[1\] is 0.0"),
    (lambda: normalized_errors([1.0, 2.0], [0.0], [1.0, 1.0]), "one equal length"),
    (lambda: normalized_errors([1.0, np.nan], [0.0, 0.0], [1.0, 1.0]), r"truth\[1\] is not finite"),
    (lambda: cross_validation_errors(GaussianProcess([10.0]), GRID[:4], np.zeros(4), k=1), r"k must be an integer in \[2, 4\]"),
    (lambda: cross_validation_errors(GaussianProcess([10.0]), GRID[:4], np.zeros(4), k=5), r"got 5"),
    (lambda: cross_validation_errors(GaussianProcess([10.0]), GRID[:3], np.zeros(4), k=2), "3 rows"),
])
def test_bad_input_is_refused(call, message):
    with pytest.raises(ValidationError, match=message):
        call()
