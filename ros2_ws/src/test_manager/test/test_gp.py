"""GP model: eq. 19 and eq. 23 against direct numpy, the incremental grid
posterior against scikit-learn, kernel units, variance modes, bad input."""
import math

import numpy as np
import pytest
from scipy import stats

from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern
from test_manager.search.gp import (FIT_SCALE_FLOOR, FIT_SIGMA_BOUNDS, GaussianProcess, GPError,
                                    GridPosterior, fixed_kernel, matern52_kernel, scale_bound)

SIGMA, SIGMA_N = 0.5, 0.02
SCALES = (6.0, 2.0)  # Case 2: deg, m/s


def matern52(A: np.ndarray, B: np.ndarray, sigma: float, scales) -> np.ndarray:
    """Matérn 5/2 written out by hand (independent of scikit-learn)."""
    diff = (A[:, None, :] - B[None, :, :]) / np.asarray(scales)
    r = np.sqrt(np.sum(diff**2, axis=2))
    return sigma**2 * (1 + math.sqrt(5) * r + 5.0 / 3.0 * r**2) * np.exp(-math.sqrt(5) * r)


def eq19(X, y, P, sigma=SIGMA, sigma_n=SIGMA_N, scales=SCALES):
    """Posterior mean and latent variance by eq. 19 with explicit matrices."""
    A = matern52(X, X, sigma, scales) + sigma_n**2 * np.eye(len(X))
    K_cross = matern52(P, X, sigma, scales)
    mean = K_cross @ np.linalg.solve(A, y)
    cov = matern52(P, P, sigma, scales) - K_cross @ np.linalg.solve(A, K_cross.T)
    return mean, np.diag(cov)


def random_data(seed: int, n_obs: int = 40, n_test: int = 60):
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.uniform(-60, 60, n_obs), rng.uniform(0, 20, n_obs)])
    y = rng.uniform(-1, 1, n_obs)
    P = np.column_stack([rng.uniform(-60, 60, n_test), rng.uniform(0, 20, n_test)])
    return X, y, P


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sklearn_posterior_equals_eq19(seed):
    X, y, P = random_data(seed)
    mean, std = GaussianProcess(SCALES, sigma=SIGMA, sigma_n=SIGMA_N).fit(X, y).posterior(P)
    expected_mean, expected_var = eq19(X, y, P)
    np.testing.assert_allclose(mean, expected_mean, rtol=0, atol=1e-9)
    np.testing.assert_allclose(std**2, expected_var, rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_incremental_grid_posterior_equals_eq19_and_sklearn(seed):
    X, y, P = random_data(seed)
    gp = GaussianProcess(SCALES, sigma=SIGMA, sigma_n=SIGMA_N)
    incremental = gp.grid_posterior(P)
    for i in range(len(X)):  # one observation at a time, as the verifier does
        incremental.extend(X[i:i + 1], y[i:i + 1])
    blocks = gp.grid_posterior(P)
    blocks.extend(X[:7], y[:7])  # uneven blocks exercise the block update
    blocks.extend(X[7:], y[7:])
    expected_mean, expected_var = eq19(X, y, P)
    sk_mean, sk_std = gp.fit(X, y).posterior(P)
    for posterior in (incremental, blocks):
        assert posterior.n_obs == len(X)
        np.testing.assert_allclose(posterior.mean, expected_mean, rtol=0, atol=1e-9)
        np.testing.assert_allclose(posterior.latent_var, expected_var, rtol=0, atol=1e-9)
        np.testing.assert_allclose(posterior.mean, sk_mean, rtol=0, atol=1e-9)
        np.testing.assert_allclose(posterior.std, sk_std, rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1])
def test_pending_points_condition_only_the_pending_std_exactly(seed):
    X, y, P = random_data(seed, n_obs=30)
    observed, pending = slice(0, 22), slice(22, 30)
    posterior = GridPosterior(matern52_kernel(SIGMA, SCALES), SIGMA_N, P, capacity=4)
    posterior.extend(X[observed], y[observed])
    posterior.set_pending(X[pending])
    assert posterior.n_obs == 22 and posterior.n_pending == 8
    mean, var = eq19(X[observed], y[observed], P)
    # Mean and std stay those of the observations alone (the Verified check uses them) ...
    np.testing.assert_allclose(posterior.mean, mean, rtol=0, atol=1e-9)
    np.testing.assert_allclose(posterior.std, np.sqrt(np.maximum(var, 0)), rtol=0, atol=1e-9)
    # ... and the pending std is that of observations at the pending points, whatever
    # their values (GP-BUCB; the kriging believer's fake values change nothing here).
    for fake in (np.zeros(8), np.full(8, 0.7)):
        _, believed = eq19(X[:30], np.concatenate([y[observed], fake]), P)
        np.testing.assert_allclose(posterior.pending_std, np.sqrt(np.maximum(believed, 0)),
                                   rtol=0, atol=1e-9)


def test_observing_pending_points_in_any_order_equals_a_fresh_posterior():
    X, y, P = random_data(4, n_obs=30)
    posterior = GridPosterior(matern52_kernel(SIGMA, SCALES), SIGMA_N, P, capacity=4)
    posterior.extend(X[:20], y[:20])
    posterior.set_pending(X[20:28])
    posterior.extend(X[20:22], y[20:22])  # the oldest pending first: their rows are promoted
    assert posterior.n_pending == 6
    np.testing.assert_array_equal(posterior.pending, X[22:28])
    posterior.extend(X[25:26], y[25:26])  # out of order: the pending rows are rebuilt
    np.testing.assert_array_equal(posterior.pending, X[[22, 23, 24, 26, 27]])
    posterior.set_pending(X[[22, 23, 29]])  # keeps the common prefix, replaces the rest
    order = [*range(22), 25]
    mean, var = eq19(X[order], y[order], P)
    _, believed = eq19(X[[*order, 22, 23, 29]], np.zeros(26), P)
    np.testing.assert_allclose(posterior.mean, mean, rtol=0, atol=1e-9)
    np.testing.assert_allclose(posterior.latent_var, np.maximum(var, 0), rtol=0, atol=1e-9)
    np.testing.assert_allclose(posterior.pending_std, np.sqrt(np.maximum(believed, 0)),
                               rtol=0, atol=1e-9)


def test_grid_posterior_grows_past_its_capacity():
    X, y, P = random_data(3, n_obs=40)
    posterior = GridPosterior(matern52_kernel(SIGMA, SCALES), SIGMA_N, P, capacity=3)
    for i in range(len(X)):
        posterior.extend(X[i:i + 1], y[i:i + 1])
    expected_mean, expected_var = eq19(X, y, P)
    np.testing.assert_allclose(posterior.mean, expected_mean, rtol=0, atol=1e-9)
    np.testing.assert_allclose(posterior.latent_var, expected_var, rtol=0, atol=1e-9)


def test_length_scales_are_in_parameter_units():
    # At a distance of exactly one length scale along any axis, r = 1.
    expected = SIGMA**2 * (1 + math.sqrt(5) + 5.0 / 3.0) * math.exp(-math.sqrt(5))
    assert expected == pytest.approx(0.13100, abs=1e-5)  # 0.25 * 4.90273 * 0.106878
    kernel = GaussianProcess(SCALES, sigma=SIGMA).kernel_
    origin = np.array([[10.0, 5.0]])
    along_theta = np.array([[16.0, 5.0]])   # +6 deg
    along_speed = np.array([[10.0, 7.0]])   # +2 m/s
    assert kernel(origin, along_theta)[0, 0] == pytest.approx(expected, abs=1e-15)
    assert kernel(origin, along_speed)[0, 0] == pytest.approx(expected, abs=1e-15)
    assert kernel(origin, origin)[0, 0] == pytest.approx(SIGMA**2, abs=1e-15)
    diagonal = np.array([[16.0, 7.0]])      # r = sqrt(2)
    r = math.sqrt(2)
    assert kernel(origin, diagonal)[0, 0] == pytest.approx(
        SIGMA**2 * (1 + math.sqrt(5) * r + 5 / 3 * r**2) * math.exp(-math.sqrt(5) * r), abs=1e-15)


@pytest.mark.parametrize("seed", [0, 1])
def test_log_marginal_likelihood_equals_eq23(seed):
    X, y, _ = random_data(seed)
    A = matern52(X, X, SIGMA, SCALES) + SIGMA_N**2 * np.eye(len(X))
    _, logdet = np.linalg.slogdet(A)
    expected = -0.5 * y @ np.linalg.solve(A, y) - 0.5 * logdet - len(X) / 2 * math.log(2 * math.pi)
    gp = GaussianProcess(SCALES, sigma=SIGMA, sigma_n=SIGMA_N).fit(X, y)
    assert gp.log_marginal_likelihood() == pytest.approx(expected, rel=1e-10)


def test_no_observations_is_the_prior():
    gp = GaussianProcess(SCALES, sigma=SIGMA, sigma_n=SIGMA_N)
    mean, std = gp.fit(np.empty((0, 2)), np.empty(0)).posterior(np.array([[0.0, 1.0], [5.0, 2.0]]))
    np.testing.assert_array_equal(mean, [0.0, 0.0])
    np.testing.assert_allclose(std, [SIGMA, SIGMA])
    assert gp.log_marginal_likelihood() == 0.0


def test_observation_variance_adds_the_noise():
    X, y, P = random_data(4)
    P = np.vstack([P, X[:5]])  # include observed points
    latent = GaussianProcess(SCALES, variance="latent").fit(X, y)
    observation = GaussianProcess(SCALES, variance="observation").fit(X, y)
    _, std_latent = latent.posterior(P)
    _, std_observation = observation.posterior(P)
    np.testing.assert_allclose(std_observation**2, std_latent**2 + SIGMA_N**2, rtol=1e-12)
    assert np.all(std_observation >= SIGMA_N)
    # At observed points the latent std drops below the noise std.
    assert np.all(std_latent[-5:] < SIGMA_N)
    grid = observation.grid_posterior(P)
    np.testing.assert_allclose(grid.std, std_observation, rtol=0, atol=1e-9)


def _prior_draw(seed: int, scales, n: int = 150, sigma: float = SIGMA, offset: float = 0.0):
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.uniform(-60, 60, n), rng.uniform(0, 20, n)])
    cov = matern52(X, X, sigma, scales) + SIGMA_N**2 * np.eye(n)
    return X, offset + np.linalg.cholesky(cov) @ rng.standard_normal(n)


def test_fit_moves_toward_shorter_true_length_scales_and_raises_the_likelihood():
    true_scales = (3.0, 1.0)  # half the configured ones: rougher than asked
    X, y = _prior_draw(5, true_scales)
    fixed = GaussianProcess(SCALES).fit(X, y)
    fitted = GaussianProcess(SCALES, fit_hyperparameters=True).fit(X, y)
    again = GaussianProcess(SCALES, fit_hyperparameters=True).fit(X, y)
    assert fitted.log_marginal_likelihood() > fixed.log_marginal_likelihood() + 1.0
    sigma, scales = fitted.hyperparameters_
    assert SIGMA * FIT_SIGMA_BOUNDS[0] <= sigma <= SIGMA * FIT_SIGMA_BOUNDS[1]
    assert all(s0 / FIT_SCALE_FLOOR <= s <= s0 for s, s0 in zip(scales, SCALES))
    assert all(abs(math.log(s / t)) < abs(math.log(s0 / t))
               for s, s0, t in zip(scales, SCALES, true_scales))
    assert fitted.hyperparameters_ == again.hyperparameters_  # deterministic
    assert fixed.hyperparameters_ == (pytest.approx(SIGMA), SCALES)


def test_fit_is_never_smoother_than_configured():
    X, y = _prior_draw(6, (24.0, 8.0))  # four times smoother than configured
    sigma, scales = GaussianProcess(SCALES, fit_hyperparameters=True).fit(X, y).hyperparameters_
    assert scales == pytest.approx(SCALES)  # held at the upper bound
    assert all(s <= s0 for s, s0 in zip(scales, SCALES))


def test_fit_learns_a_constant_mean_and_a_smaller_prior_std():
    X, y = _prior_draw(7, SCALES, sigma=0.15, offset=0.6)
    fitted = GaussianProcess(SCALES, fit_hyperparameters=True).fit(X, y)
    sigma, _ = fitted.hyperparameters_
    assert fitted.prior_mean_ == pytest.approx(np.mean(y), abs=0.1)
    assert 0.08 < sigma < 0.3
    assert GaussianProcess(SCALES).fit(X, y).prior_mean_ == 0.0


def test_a_handful_of_similar_points_cannot_give_an_absurd_model():
    X = np.array([[-40.0, 5.0], [0.0, 10.0], [40.0, 15.0]])
    y = np.array([0.50, 0.51, 0.50])  # no evidence of either scale
    sigma, scales = GaussianProcess(SCALES, fit_hyperparameters=True).fit(X, y).hyperparameters_
    # The log-normal prior holds σ and ℓ near the configured values (no σ → 0, no ℓ → floor).
    assert sigma > SIGMA / 4
    assert all(s > s0 / 3 for s, s0 in zip(scales, SCALES))


def test_a_fitted_gp_equals_scikit_learn_with_the_same_kernel_fixed():
    X, y = _prior_draw(8, (4.0, 1.5), n=80, offset=0.4)
    P = random_data(8)[2]
    fitted = GaussianProcess(SCALES, fit_hyperparameters=True).fit(X, y)
    sigma, scales, mean_std = fitted.kernel_parts()
    assert mean_std == SIGMA and scales != SCALES
    reference = GaussianProcessRegressor(
        kernel=ConstantKernel(mean_std**2, "fixed")
        + ConstantKernel(sigma**2, "fixed") * Matern(np.array(scales), "fixed", nu=2.5),
        alpha=SIGMA_N**2, optimizer=None).fit(X, y)
    expected_mean, expected_std = reference.predict(P, return_std=True)
    for mean, std in (fitted.posterior(P), _grid(fitted, P)):
        np.testing.assert_allclose(mean, expected_mean, rtol=0, atol=1e-9)
        np.testing.assert_allclose(std, expected_std, rtol=0, atol=1e-9)
    assert fitted.log_marginal_likelihood() == pytest.approx(
        reference.log_marginal_likelihood_value_, abs=1e-8)
    assert fitted.grid_posterior(P).log_marginal_likelihood() == pytest.approx(
        reference.log_marginal_likelihood_value_, abs=1e-8)


def _grid(model: GaussianProcess, P: np.ndarray):
    posterior = model.grid_posterior(P)
    return posterior.mean, posterior.std


def test_leave_one_out_errors_equal_refitting_without_each_observation():
    X, y, _ = random_data(9, n_obs=25)
    posterior = GaussianProcess(SCALES).grid_posterior(X[:1])
    posterior.extend(X[:10], y[:10])
    posterior.extend(X[10:], y[10:])
    errors, std = posterior.leave_one_out()
    for i in range(len(X)):
        rest = np.arange(len(X)) != i
        mean_i, var_i = eq19(X[rest], y[rest], X[i:i + 1])
        predictive = math.sqrt(var_i[0] + SIGMA_N**2)  # of the observation, noise included
        assert std[i] == pytest.approx(predictive, rel=1e-7)
        assert errors[i] == pytest.approx((y[i] - mean_i[0]) / predictive, rel=1e-6, abs=1e-9)


def test_grid_posterior_is_bit_identical_for_identical_input():
    X, y, P = random_data(6)
    results = []
    for _ in range(2):
        posterior = GaussianProcess(SCALES).grid_posterior(P)
        for i in range(len(X)):
            posterior.extend(X[i:i + 1], y[i:i + 1])
        results.append((posterior.mean, posterior.std))
    assert np.array_equal(results[0][0], results[1][0])
    assert np.array_equal(results[0][1], results[1][1])


def _bounded_scale_factor(X: np.ndarray) -> np.ndarray:
    """Cholesky factor of the bounded-scale model's covariance at scale 1 (constant
    mean + Matérn + noise) at ``X``: L @ N(0, I) draws a landscape from it."""
    return np.linalg.cholesky(fixed_kernel(SIGMA, SCALES, SIGMA)(X) + SIGMA_N**2 * np.eye(len(X)))


def test_the_scale_bound_is_exceeded_at_its_level_under_the_model():
    # The true scale 0.3 must exceed the bound in about `level` of the draws (a bound
    # built from the wrong χ² tail is exceeded almost always or never).
    level, draws, rng = 0.1, 1000, np.random.default_rng(3)
    X = np.column_stack([np.linspace(-60, 60, 12), np.full(12, 10.0)])
    L = _bounded_scale_factor(X)
    exceeded = 0
    for _ in range(draws):
        y = 0.3 * L @ rng.standard_normal(len(X))
        exceeded += 0.3 > GaussianProcess(SCALES, scale_level=level).fit(X, y).scale_
    assert abs(exceeded / draws - level) < 4 * math.sqrt(level * (1 - level) / draws)


def test_the_scale_bound_holds_at_its_level_when_points_are_chosen_from_the_data():
    # Points picked one at a time by the lower confidence bound, as the verifier does:
    # the bound at each step is still exceeded in about `level` of the draws.
    level, draws, steps, rng = 0.1, 300, 8, np.random.default_rng(4)
    grid = np.column_stack([np.linspace(-60, 60, 41), np.full(41, 10.0)])
    L = _bounded_scale_factor(grid)
    exceeded = np.zeros(steps)
    for _ in range(draws):
        landscape = 0.3 * L @ rng.standard_normal(len(grid))
        posterior = GaussianProcess(SCALES, scale_level=level).grid_posterior(grid)
        observed = np.zeros(len(grid), dtype=bool)
        for step in range(steps):
            index = int(np.argmin(np.where(observed, np.inf,
                                           posterior.mean - 2.0 * posterior.std)))
            observed[index] = True
            posterior.extend(grid[index][None, :], landscape[index:index + 1])
            exceeded[step] += 0.3 > posterior.scale
    assert np.all(np.abs(exceeded / draws - level) < 4 * math.sqrt(level * (1 - level) / draws))


def test_a_bounded_scale_multiplies_every_std_and_keeps_the_mean():
    X, y, P = random_data(5, n_obs=20)
    scaled = GaussianProcess(SCALES, scale_level=0.01).fit(X, y)
    plain = GaussianProcess(SCALES)
    plain._prior_kernel = fixed_kernel(SIGMA, SCALES, SIGMA)  # the same model at scale 1
    plain.fit(X, y)
    s = scaled.scale_
    A = fixed_kernel(SIGMA, SCALES, SIGMA)(X) + SIGMA_N**2 * np.eye(len(X))
    assert s == pytest.approx(math.sqrt(y @ np.linalg.solve(A, y)
                                        / stats.chi2.ppf(0.01, len(X))), rel=1e-9)
    mean, std = scaled.posterior(P)
    plain_mean, plain_std = plain.posterior(P)
    assert np.allclose(mean, plain_mean, atol=1e-12) and np.allclose(std, s * plain_std)
    grid = scaled.grid_posterior(P)  # the incremental posterior agrees with scikit-learn
    assert grid.scale == pytest.approx(s, rel=1e-9)
    assert np.allclose(grid.mean, mean, atol=1e-9) and np.allclose(grid.std, std, rtol=1e-7)
    on_x = plain.grid_posterior(X)
    errors, loo_std = scaled.grid_posterior(X).leave_one_out()
    plain_errors, plain_loo_std = on_x.leave_one_out()
    assert np.allclose(errors, plain_errors / s) and np.allclose(loo_std, plain_loo_std * s)
    assert scale_bound(0.0, 0, 0.01) == 1.0  # no observation: the prior as configured


@pytest.mark.parametrize("make, message", [
    (lambda: GaussianProcess(SCALES, scale_level=1.5), r"scale_level must be a probability in \(0, 1\)"),
    (lambda: GaussianProcess(SCALES, scale_level=0.01, fit_hyperparameters=True),
     "cannot be combined with fit_hyperparameters"),
    (lambda: GaussianProcess(SCALES, variance="predictive"), "variance must be one of latent, observation"),
    (lambda: GaussianProcess(SCALES, sigma_n=0.0), "sigma_n must be a finite number > 0"),
    (lambda: GaussianProcess(SCALES, sigma=-1.0), "sigma must be a finite number > 0"),
    (lambda: GaussianProcess((6.0, float("nan"))), r"length_scales\[1\] must be a finite number > 0"),
    (lambda: GaussianProcess(()), "one length scale per parameter"),
    (lambda: GaussianProcess(SCALES).fit(np.zeros((3, 3)), np.zeros(3)), r"points must have shape \(n, 2\)"),
    (lambda: GaussianProcess(SCALES).fit(np.zeros((3, 2)), np.zeros(2)), r"robustness must have shape \(3,\)"),
    (lambda: GaussianProcess(SCALES).fit(np.zeros((2, 2)), [0.1, float("nan")]), r"robustness\[1\] must be finite"),
    (lambda: GaussianProcess(SCALES, fit_hyperparameters=1), "fit_hyperparameters must be a bool"),
])
def test_bad_input_is_refused(make, message):
    with pytest.raises(GPError, match=message):
        make()
