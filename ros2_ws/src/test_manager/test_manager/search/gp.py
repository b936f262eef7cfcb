"""Gaussian-process model of robustness over the case parameters.

The robustness f_ρ(p) of one requirement is modelled as a zero-mean GP
(paper eq. 18) with the ARD Matérn 5/2 kernel the paper uses
("Choice of hyper parameters")::

    k(p, q) = σ² (1 + √5 r + 5/3 r²) exp(-√5 r),   r = ‖(p - q) / ℓ‖

where ℓ holds one length scale per parameter, **in that parameter's own
unit** (deg, m/s; Table 4), so points are never rescaled. Observations are
ρ_obs = f_ρ(p) + ε with ε ~ N(0, σ_ε²) (eq. 13); the noise enters only as
``alpha = σ_ε²`` on the diagonal. The prior mean is 0 (``normalize_y=False``).
The hyperparameters are fixed by default, as in the paper and its reference
implementation. σ_ε is never fitted.

Learned hyperparameters (``fit_hyperparameters=True``)
-------------------------------------------------------
The kernel gains a constant term, k + σ_c² with σ_c the configured σ: a
constant prior mean m ~ N(0, σ_c²) integrated out, so the data set the level
the GP falls back to far from observations, and the uncertainty of that
level stays in the std (no plug-in over-confidence). Its posterior mean is
:attr:`GaussianProcess.prior_mean_`. σ and ℓ are the maximum a posteriori
values of log p(ρ_obs | P_obs, σ, ℓ) + log p(σ, ℓ) (eq. 23 plus a prior),
with

- bounds: ℓ_i ∈ [ℓ_c,i/10, ℓ_c,i] (never smoother than configured) and
  σ ∈ [σ_c/10, 2σ_c] (:data:`FIT_SIGMA_BOUNDS`, :data:`FIT_SCALE_FLOOR`);
- a regularising prior: log σ ~ N(log σ_c, 0.5²) and log ℓ_i ~ N(log ℓ_c,i, 1)
  (:data:`FIT_LOG_SIGMA_PRIOR_STD`, :data:`FIT_LOG_SCALE_PRIOR_STD`), so a
  handful of similar observations cannot shrink σ to nothing (halving σ
  costs 0.96 nats, a tenth 10.6; three equal observations would otherwise
  take σ to a sixth), while a shorter ℓ, the conservative direction, is
  penalised less.

The optimiser (L-BFGS-B on the log hyperparameters, scikit-learn's objective
and gradient plus the prior's) always starts from the configured values, so a
fit is a deterministic function of the observations alone.

A bounded scale (``scale_level=q``)
-----------------------------------
The configured σ is a guess; the observations measure it. With a scale level
q, the model is ρ_obs = s·(m + f + ε): a constant mean m ~ N(0, σ²), f the
σ²·Matérn GP and ε ~ N(0, σ_ε²), all times one unknown scale s > 0 (so the
kernel is σ² + σ²·Matérn, and σ_ε/σ stays as configured). Under that model
ρ_obsᵀ A⁻¹ ρ_obs / s² ~ χ²_n for n observations, A the unscaled covariance,
also when each point was chosen from the earlier observations (it is the sum
of the n squared normalised one-step prediction errors, each N(0, 1) given
the past). So

    s_U = √(ρ_obsᵀ A⁻¹ ρ_obs / χ²_n⁻¹(q))                (:func:`scale_bound`)

is an upper confidence bound: P(s > s_U) = q. The posterior mean does not
depend on s; every std is the unscaled one times s_U (σ_ε included), and so
are the leave-one-out std and errors (errors ÷ s_U). The verifier uses
q = (δ/2)/budget, a union bound over the at most ``budget`` checks of a
search, so the bound holds at every check at once with probability ≥ 1 − δ/2
(``test_manager.search.certificate``, docs/verification.md). With no
observation s_U = 1 (the prior as configured).

The variance question
---------------------
Eq. 19-21 use the *latent* posterior variance var(ρ(p)) = diag(K - K_c A⁻¹ K_cᵀ),
A = K_obs + σ_ε² I. The MATLAB reference implementation instead takes the
prediction interval of a *new observation*, var(ρ(p)) + σ_ε². That keeps
every std ≥ σ_ε, so verification there needs every observed robustness above
about n_conf·σ_ε. Both are offered:

- ``variance="latent"`` (default): the paper's equations.
- ``variance="observation"``: latent + σ_ε², for parity with the reference.

The chosen std is used consistently for verification (eq. 20), acquisition
(eq. 21) and validation (eq. 24).

Two implementations
-------------------
:class:`GaussianProcess` wraps scikit-learn's ``GaussianProcessRegressor``:
hyperparameter fitting, predictions at arbitrary points and eq. 23.
:class:`GridPosterior` is the search's hot path: the posterior on the fixed
candidate grid P, updated per observation with a block Cholesky update, so a
new observation costs O(n_obs·n_grid) instead of a full refit and predict
(``bench/gp_bench.py``, 300 observations on the 2501-point Case-2 grid:
about 1 ms per ask+tell against 40-90 ms for a scikit-learn refit + predict,
and 0.7 s for the latter with multi-threaded BLAS on a busy machine). It also
conditions the std on pending points (asked, not yet observed) for the
asynchronous search with several workers. Tests hold the two to each other
and to a direct numpy eq. 19.
"""
from __future__ import annotations

import contextlib
import functools
import math
import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import Literal

import numpy as np
from scipy.linalg import LinAlgError, cholesky, solve_triangular
from scipy import stats
from scipy.optimize import minimize
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Kernel, Matern, Sum
from threadpoolctl import ThreadpoolController

Variance = Literal["latent", "observation"]
VARIANCES: tuple[str, ...] = ("latent", "observation")

#: Fitted length scales lie in [ℓ/FIT_SCALE_FLOOR, ℓ] of the configured ℓ.
FIT_SCALE_FLOOR = 10.0
#: Fitted σ lies in [σ/10, 2σ] of the configured σ.
FIT_SIGMA_BOUNDS = (0.1, 2.0)
#: Std of the Gaussian priors on log σ and on every log ℓ_i.
FIT_LOG_SIGMA_PRIOR_STD = 0.5
FIT_LOG_SCALE_PRIOR_STD = 1.0

_threadpools: ThreadpoolController | None = None


class GPError(ValueError):
    """Bad input to the GP (shapes, non-finite values, unknown options)."""


@contextlib.contextmanager
def _single_thread_blas() -> Iterator[None]:
    """Run BLAS on one thread: the matrices here are small, so threads only
    contend (measured 8x slower on a loaded 2-core machine), and results do
    not depend on how many cores the machine has. The limit is process-wide
    while it lasts (threadpoolctl), and restored afterwards."""
    global _threadpools
    if _threadpools is None:
        _threadpools = ThreadpoolController()
    with _threadpools.limit(limits=1, user_api="blas"):
        yield


def _check_variance(variance: str) -> None:
    if variance not in VARIANCES:
        raise GPError(f"variance must be one of {', '.join(VARIANCES)}, got {variance!r}")


def _check_positive(value: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
            or not math.isfinite(value) or value <= 0:
        raise GPError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def matern52_kernel(sigma: float, length_scales: Sequence[float], *,
                    fit: bool = False) -> Kernel:
    """σ² · Matérn 5/2 with ARD ``length_scales`` (in parameter units).

    Fixed hyperparameters unless ``fit``; then the kernel is σ_c² + σ²·Matérn
    (a constant mean of prior std σ_c = ``sigma``, integrated out) with σ and
    ℓ free within the bounds of the module docstring.
    """
    sigma = _check_positive(sigma, "sigma")
    scales = np.array([_check_positive(s, f"length_scales[{i}]")
                       for i, s in enumerate(length_scales)], dtype=float)
    if scales.size == 0:
        raise GPError("length_scales must hold one length scale per parameter, got none")
    if not fit:
        return fixed_kernel(sigma, scales)
    low, high = FIT_SIGMA_BOUNDS
    return (ConstantKernel(constant_value=sigma**2, constant_value_bounds="fixed")
            + ConstantKernel(constant_value=sigma**2,
                             constant_value_bounds=((low * sigma) ** 2, (high * sigma) ** 2))
            * Matern(length_scale=scales, nu=2.5,
                     length_scale_bounds=[(s / FIT_SCALE_FLOOR, s) for s in scales]))


def fixed_kernel(sigma: float, length_scales: Sequence[float], mean_std: float = 0.0) -> Kernel:
    """σ²·Matérn 5/2 (ARD ``length_scales``), plus the constant ``mean_std``² when
    > 0, with every hyperparameter fixed."""
    kernel = (ConstantKernel(constant_value=sigma**2, constant_value_bounds="fixed")
              * Matern(length_scale=np.asarray(length_scales, dtype=float),
                       length_scale_bounds="fixed", nu=2.5))
    if mean_std > 0:
        kernel = ConstantKernel(constant_value=mean_std**2, constant_value_bounds="fixed") + kernel
    return kernel


def log_marginal_likelihood(kernel: Kernel, sigma_n: float, points: np.ndarray,
                            robustness: np.ndarray, *, scale_level: float | None = None) -> float:
    """log p(ρ_obs | P_obs) (eq. 23) of a zero-mean GP with ``kernel`` and noise std
    ``sigma_n`` for observations ``points`` (n, k) and ``robustness`` (n,); with
    ``scale_level``, of that GP scaled by its own bound :func:`scale_bound`."""
    X = np.asarray(points, dtype=float)
    y = np.asarray(robustness, dtype=float)
    with _single_thread_blas():
        L = cholesky(kernel(X) + sigma_n**2 * np.eye(y.size), lower=True, check_finite=False)
        z = solve_triangular(L, y, lower=True, check_finite=False)
    zz = float(z @ z)
    value = float(-0.5 * zz - np.sum(np.log(np.diag(L))) - 0.5 * y.size * math.log(2 * math.pi))
    if scale_level is None:
        return value
    return scaled_log_likelihood(value, zz, y.size, scale_bound(zz, y.size, scale_level))


def scale_bound(quadratic_form: float, n: int, level: float) -> float:
    """s_U = √(ρᵀA⁻¹ρ / χ²_n⁻¹(level)): the upper confidence bound (exceeded with
    probability ``level``) of the scale of ``n`` observations whose unscaled
    quadratic form ρᵀA⁻¹ρ is ``quadratic_form`` (module docstring); 1 for n = 0."""
    if n == 0:
        return 1.0
    return math.sqrt(max(quadratic_form, 0.0) / _chi2_quantile(level, n))


@functools.lru_cache(maxsize=4096)
def _chi2_quantile(level: float, n: int) -> float:
    # Asked for on every std of every tell, always for the same few (level, n).
    return float(stats.chi2.ppf(level, n))


def scaled_log_likelihood(unscaled: float, quadratic_form: float, n: int, scale: float) -> float:
    """log p(ρ_obs) with the covariance times scale², from its value ``unscaled``
    at scale 1 and the quadratic form ρᵀA⁻¹ρ of ``n`` observations."""
    return unscaled + 0.5 * quadratic_form * (1.0 - scale**-2) - n * math.log(scale)


def _check_level(level: float) -> float:
    if isinstance(level, bool) or not isinstance(level, (int, float, np.floating)) \
            or not 0.0 < level < 1.0:
        raise GPError(f"scale_level must be a probability in (0, 1), got {level!r}")
    return float(level)


def _kernel_parts(kernel: Kernel) -> tuple[float, tuple[float, ...], float]:
    """(σ, ℓ, σ_c) of a :func:`matern52_kernel`; σ_c = 0 without a mean term."""
    mean_std, product = 0.0, kernel
    if isinstance(kernel, Sum):
        mean_std, product = math.sqrt(kernel.k1.constant_value), kernel.k2
    scales = np.atleast_1d(product.k2.length_scale)
    return (math.sqrt(product.k1.constant_value), tuple(float(s) for s in scales), mean_std)


def _map_optimizer(prior_theta: np.ndarray) -> Callable:
    """scikit-learn ``optimizer``: L-BFGS-B on −(log marginal likelihood + log prior),
    the priors of the module docstring in scikit-learn's θ = (log σ², log ℓ_i)."""
    stds = np.full(prior_theta.size, FIT_LOG_SCALE_PRIOR_STD)
    stds[0] = 2.0 * FIT_LOG_SIGMA_PRIOR_STD  # θ_0 = log σ² = 2 log σ

    def optimizer(objective: Callable, initial_theta: np.ndarray,
                  bounds: np.ndarray) -> tuple[np.ndarray, float]:
        def posterior(theta: np.ndarray) -> tuple[float, np.ndarray]:
            value, gradient = objective(theta, eval_gradient=True)
            offset = (theta - prior_theta) / stds
            return value + 0.5 * float(offset @ offset), gradient + offset / stds

        result = minimize(posterior, prior_theta, jac=True, method="L-BFGS-B", bounds=bounds)
        return result.x, float(result.fun)

    return optimizer


def _as_points(points: np.ndarray, n_dims: int, name: str) -> np.ndarray:
    array = np.asarray(points, dtype=float)
    if array.ndim == 1 and n_dims == 1:
        array = array[:, None]
    if array.ndim != 2 or array.shape[1] != n_dims:
        raise GPError(f"{name} must have shape (n, {n_dims}), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise GPError(f"{name} must be finite")
    return array


def _as_values(values: np.ndarray, n: int, name: str) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.shape != (n,):
        raise GPError(f"{name} must have shape ({n},), got {array.shape}")
    if not np.all(np.isfinite(array)):
        bad = int(np.flatnonzero(~np.isfinite(array))[0])
        raise GPError(f"{name}[{bad}] must be finite, got {array[bad]}")
    return array


class GaussianProcess:
    """Zero-mean GP with a σ²·Matérn 5/2 ARD kernel (scikit-learn backed).

    Parameters are in the case parameters' units; ``sigma`` (prior std) and
    ``sigma_n`` (observation noise std, σ_ε) are in robustness units [-].
    """

    def __init__(self, length_scales: Sequence[float], *, sigma: float = 0.5,
                 sigma_n: float = 0.02, variance: Variance = "latent",
                 fit_hyperparameters: bool = False, scale_level: float | None = None) -> None:
        _check_variance(variance)
        if not isinstance(fit_hyperparameters, bool):
            raise GPError(f"fit_hyperparameters must be a bool, got {fit_hyperparameters!r}")
        self._prior_kernel = matern52_kernel(sigma, length_scales, fit=fit_hyperparameters)
        if scale_level is not None:
            if fit_hyperparameters:
                raise GPError("scale_level bounds the scale of fixed hyperparameters; it cannot "
                              "be combined with fit_hyperparameters")
            _check_level(scale_level)
            self._prior_kernel = fixed_kernel(sigma, length_scales, sigma)  # a constant mean
        self.scale_level = scale_level
        self.length_scales = tuple(float(s) for s in length_scales)
        self.sigma = float(sigma)
        self.sigma_n = _check_positive(sigma_n, "sigma_n")
        self.variance: Variance = variance
        self.fit_hyperparameters = fit_hyperparameters
        self._regressor: GaussianProcessRegressor | None = None
        self._X = np.empty((0, len(self.length_scales)))
        self._y = np.empty(0)

    @property
    def n_dims(self) -> int:
        """Number of parameters (input dimensions)."""
        return len(self.length_scales)

    def clone(self) -> "GaussianProcess":
        """A new, unfitted GP with the same settings."""
        return GaussianProcess(self.length_scales, sigma=self.sigma, sigma_n=self.sigma_n,
                               variance=self.variance,
                               fit_hyperparameters=self.fit_hyperparameters,
                               scale_level=self.scale_level)

    def fit(self, points: np.ndarray, robustness: np.ndarray) -> "GaussianProcess":
        """Condition on observations (``points`` (n, k), ``robustness`` (n,)).

        Replaces any earlier observations. Fits σ and ℓ first when
        ``fit_hyperparameters``. With n = 0 the GP is the prior.
        """
        X = _as_points(points, self.n_dims, "points")
        y = _as_values(robustness, X.shape[0], "robustness")
        self._X, self._y = X.copy(), y.copy()
        if X.shape[0] == 0:
            self._regressor = None
            return self
        optimizer = (_map_optimizer(self._prior_kernel.theta.copy())
                     if self.fit_hyperparameters else None)
        regressor = GaussianProcessRegressor(
            kernel=self._prior_kernel, alpha=self.sigma_n**2, optimizer=optimizer,
            n_restarts_optimizer=0, normalize_y=False)
        with _single_thread_blas(), warnings.catch_warnings():
            # A length scale at its upper bound is by design (never smoother than configured).
            warnings.simplefilter("ignore", ConvergenceWarning)
            regressor.fit(X, y)
        self._regressor = regressor
        return self

    @property
    def n_obs(self) -> int:
        """Number of observations conditioned on."""
        return int(self._y.size)

    @property
    def kernel_(self) -> Kernel:
        """The kernel in use: fitted if observations are present, else the prior."""
        return self._prior_kernel if self._regressor is None else self._regressor.kernel_

    @property
    def hyperparameters_(self) -> tuple[float, tuple[float, ...]]:
        """(σ, ℓ) of :attr:`kernel_`; ℓ in parameter units."""
        sigma, scales, _ = _kernel_parts(self.kernel_)
        return sigma, scales

    def kernel_parts(self) -> tuple[float, tuple[float, ...], float]:
        """(σ, ℓ, σ_c) of :attr:`kernel_`: σ_c the prior std of the constant mean
        (0 without one, i.e. with fixed hyperparameters)."""
        return _kernel_parts(self.kernel_)

    @property
    def scale_(self) -> float:
        """The bounded scale s_U of the observations (module docstring); 1 without
        ``scale_level`` or observations. Every std is the unscaled one times it."""
        if self.scale_level is None or self._regressor is None:
            return 1.0
        return scale_bound(float(self._y @ self._regressor.alpha_), self.n_obs, self.scale_level)

    @property
    def prior_mean_(self) -> float:
        """Posterior mean of the constant prior mean [-]: 0 unless hyperparameters
        are fitted (then σ_c² · 1ᵀ A⁻¹ ρ_obs, A the observations' covariance)."""
        mean_std = _kernel_parts(self.kernel_)[2]
        if self._regressor is None or mean_std == 0.0:
            return 0.0
        return float(mean_std**2 * np.sum(self._regressor.alpha_))

    def posterior(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean and std of robustness at ``points`` (n, k) [-].

        The std is latent or of a new observation per :attr:`variance`.
        """
        X = _as_points(points, self.n_dims, "points")
        if self._regressor is None:
            mean = np.zeros(X.shape[0])
            latent_var = self._prior_kernel.diag(X)
        else:
            with _single_thread_blas():
                mean, latent_std = self._regressor.predict(X, return_std=True)
            latent_var = latent_std**2
        return mean, self.scale_ * _std(latent_var, self.sigma_n, self.variance)

    def log_marginal_likelihood(self) -> float:
        """log p(ρ_obs | P_obs) of the observations (eq. 23); 0 with none."""
        if self._regressor is None:
            return 0.0
        if self.scale_level is not None:
            return scaled_log_likelihood(float(self._regressor.log_marginal_likelihood_value_),
                                         float(self._y @ self._regressor.alpha_), self.n_obs,
                                         self.scale_)
        if not self.fit_hyperparameters:
            return float(self._regressor.log_marginal_likelihood_value_)
        # With a fit, scikit-learn's stored value is the optimiser's objective (prior included).
        with _single_thread_blas():
            return float(self._regressor.log_marginal_likelihood(self._regressor.kernel_.theta))

    def grid_posterior(self, grid: np.ndarray, *, capacity: int = 16) -> "GridPosterior":
        """A :class:`GridPosterior` on ``grid`` holding this GP's kernel and observations."""
        posterior = GridPosterior(self.kernel_, self.sigma_n, grid, self.variance,
                                  capacity=max(capacity, self.n_obs),
                                  scale_level=self.scale_level)
        if self.n_obs:
            posterior.extend(self._X, self._y)
        return posterior


def _std(latent_var: np.ndarray, sigma_n: float, variance: Variance) -> np.ndarray:
    # Rounding can leave a tiny negative latent variance at observed points.
    latent_var = np.maximum(latent_var, 0.0)
    return np.sqrt(latent_var + sigma_n**2 if variance == "observation" else latent_var)


class GridPosterior:
    """Posterior of a zero-mean GP on a fixed grid, updated incrementally.

    Keeps the Cholesky factor L of A = K_obs + σ_ε² I, z = L⁻¹ ρ_obs and
    V = L⁻¹ K_obs,grid, so that (eq. 19)

        mean = Vᵀ z,   latent var = diag(K_grid) - Σ_rows V².

    :meth:`extend` appends observations with a block Cholesky update and
    adds their rows of V, so the cost per new observation is
    O(n_obs·n_grid + n_obs²). Memory is one float64 row of V per observation.

    Pending points (asked, not yet observed; GP-BUCB): :meth:`set_pending`
    appends their rows to the same factor after the observations' rows. The
    variance does not depend on the values, so :attr:`pending_std`, the std
    conditioned on the observations *and* the pending points, is exact
    without them, and :attr:`mean` and :attr:`std` stay those of the
    observations alone. When the oldest pending points are then observed
    (the usual, first-asked-first-told order), :meth:`extend` only promotes
    their rows, which already are the rows an observation would add, and
    computes their part of z: a rank-k update costs O(n_obs·n_grid) per
    pending point once, and O(n_grid) per observation after. Any other
    order rebuilds the pending rows.
    """

    def __init__(self, kernel: Kernel, sigma_n: float, grid: np.ndarray,
                 variance: Variance = "latent", *, capacity: int = 16,
                 scale_level: float | None = None) -> None:
        _check_variance(variance)
        self.kernel = kernel
        self.scale_level = None if scale_level is None else _check_level(scale_level)
        self.sigma_n = _check_positive(sigma_n, "sigma_n")
        self.variance: Variance = variance
        grid = np.asarray(grid, dtype=float)
        if grid.ndim != 2 or grid.shape[0] == 0 or not np.all(np.isfinite(grid)):
            raise GPError(f"grid must be a finite (n, k) array with n >= 1, got shape {grid.shape}")
        self.grid = grid
        self._n = 0  # observations: rows [0, n) of the buffers
        self._k = 0  # pending points: rows [n, n + k)
        # Buffers are allocated for `capacity` rows up front (zeroed pages
        # cost nothing until touched) and double when exceeded.
        capacity = max(1, int(capacity))
        self._L = np.zeros((capacity, capacity))
        self._V = np.zeros((capacity, grid.shape[0]))
        self._z = np.zeros(capacity)
        self._X = np.zeros((capacity, grid.shape[1]))
        self._mean = np.zeros(grid.shape[0])
        self._latent_var = np.array(kernel.diag(grid), dtype=float)

    @property
    def n_obs(self) -> int:
        """Number of observations conditioned on."""
        return self._n

    @property
    def n_pending(self) -> int:
        """Number of pending points conditioned on (for :attr:`pending_std` only)."""
        return self._k

    @property
    def mean(self) -> np.ndarray:
        """Posterior mean on the grid, from the observations only [-] (a copy)."""
        return self._mean.copy()

    @property
    def latent_var(self) -> np.ndarray:
        """Latent posterior variance on the grid (eq. 19) given the observations,
        clipped at 0 (a copy)."""
        return np.maximum(self._latent_var, 0.0)

    @property
    def scale(self) -> float:
        """The bounded scale s_U of the observations (module docstring): 1 without
        ``scale_level`` or observations. :attr:`std` and :attr:`pending_std` include it."""
        if self.scale_level is None:
            return 1.0
        z = self._z[:self._n]
        return scale_bound(float(z @ z), self._n, self.scale_level)

    @property
    def std(self) -> np.ndarray:
        """Posterior std on the grid given the observations, per :attr:`variance` [-]."""
        return self.scale * _std(self._latent_var, self.sigma_n, self.variance)

    @property
    def pending_std(self) -> np.ndarray:
        """Posterior std on the grid given the observations and the pending points [-]."""
        rows = self._V[self._n:self._n + self._k]
        return self.scale * _std(self._latent_var - np.einsum("ij,ij->j", rows, rows),
                                 self.sigma_n, self.variance)

    @property
    def pending(self) -> np.ndarray:
        """The pending points (k, n_dims), in the order they were set (a copy)."""
        return self._X[self._n:self._n + self._k].copy()

    def leave_one_out(self) -> tuple[np.ndarray, np.ndarray]:
        """Leave-one-out normalised errors of the observations, and their LOO std [-].

        e_i = (ρ_i − mean_−i)/std_−i, where mean_−i and std_−i predict
        observation i (latent + σ_ε², whatever :attr:`variance`; times
        :attr:`scale`) from all the others with the same hyperparameters.
        Closed form from the cached
        factor (Rasmussen & Williams 2006, eq. 5.12): with α = A⁻¹ρ,
        e_i = α_i / √(A⁻¹)_ii and std_−i = 1/√(A⁻¹)_ii; O(n³/3) for n observations.
        """
        n = self._n
        if n < 2:
            raise GPError(f"leave-one-out needs at least 2 observations, got {n}")
        L = self._L[:n, :n]
        with _single_thread_blas():
            inverse = solve_triangular(L, np.eye(n), lower=True, check_finite=False)
            alpha = solve_triangular(L, self._z[:n], lower=True, trans="T", check_finite=False)
        precision = np.einsum("ij,ij->j", inverse, inverse)  # diag(A⁻¹) = diag(L⁻ᵀ L⁻¹)
        scale = self.scale
        return alpha / np.sqrt(precision) / scale, scale / np.sqrt(precision)

    def log_marginal_likelihood(self) -> float:
        """log p(ρ_obs | P_obs) of the observations (eq. 23) from the cached factor, at
        :attr:`scale`; 0 with none."""
        n = self._n
        if n == 0:
            return 0.0
        z = self._z[:n]
        value = float(-0.5 * z @ z - np.sum(np.log(np.diag(self._L[:n, :n])))
                      - 0.5 * n * math.log(2.0 * math.pi))
        if self.scale_level is None:
            return value
        return scaled_log_likelihood(value, float(z @ z), n, self.scale)

    def set_pending(self, points: np.ndarray) -> None:
        """Condition :attr:`pending_std` on exactly ``points`` (k, n_dims), in this order.

        Rows of a common prefix with the current pending points are kept.
        """
        X = _as_points(points, self.grid.shape[1], "points")
        n, k = self._n, self._k
        keep = 0
        while keep < min(k, X.shape[0]) and np.array_equal(self._X[n + keep], X[keep]):
            keep += 1
        self._k = keep
        if X.shape[0] > keep:
            self._reserve(n + X.shape[0])
            with _single_thread_blas():
                self._factor_rows(X[keep:], n + keep)
            self._k = X.shape[0]

    def extend(self, points: np.ndarray, robustness: np.ndarray) -> None:
        """Condition additionally on observations ``points`` (m, k), ``robustness`` (m,).

        Pending points among ``points`` stop being pending; the others stay.
        """
        X_new = _as_points(points, self.grid.shape[1], "points")
        y_new = _as_values(robustness, X_new.shape[0], "robustness")
        m, n, k = X_new.shape[0], self._n, self._k
        if m == 0:
            return
        pending = self._X[n:n + k]
        if m <= k and np.array_equal(pending[:m], X_new):
            with _single_thread_blas():
                self._observe_rows(self._L[n:n + m, :n] if n else None,
                                   self._L[n:n + m, n:n + m], self._V[n:n + m], y_new)
            self._k = k - m
            return
        still_pending = np.array([x for x in pending
                                  if not any(np.array_equal(x, new) for new in X_new)])
        self._k = 0
        self._reserve(n + m)
        with _single_thread_blas():
            self._observe_rows(*self._factor_rows(X_new, n), y_new)
        if still_pending.size:
            self.set_pending(still_pending)

    def _factor_rows(self, X_new: np.ndarray, n: int
                     ) -> tuple[np.ndarray | None, np.ndarray, np.ndarray]:
        """Write the rows of L, V and X for points ``X_new`` after the first ``n``
        rows (a block Cholesky update); returns their blocks L21 (None if n = 0)
        and L22 of L, and their rows V2 of V."""
        m = X_new.shape[0]
        K_new = self.kernel(X_new) + self.sigma_n**2 * np.eye(m)
        K_new_grid = self.kernel(X_new, self.grid)
        L21 = None
        if n:
            L11 = self._L[:n, :n]
            L21 = solve_triangular(L11, self.kernel(self._X[:n], X_new), lower=True,
                                   check_finite=False).T
            K_new = K_new - L21 @ L21.T
            K_new_grid = K_new_grid - L21 @ self._V[:n]
            self._L[n:n + m, :n] = L21
        try:
            L22 = cholesky(K_new, lower=True, check_finite=False)
        except LinAlgError as error:
            raise GPError(f"the covariance of observations at {X_new.tolist()} is not "
                          f"positive definite; sigma_n = {self.sigma_n} is too small") from error
        V2 = solve_triangular(L22, K_new_grid, lower=True, check_finite=False)
        self._L[n:n + m, n:n + m] = L22
        self._V[n:n + m] = V2
        self._X[n:n + m] = X_new
        return L21, L22, V2

    def _observe_rows(self, L21: np.ndarray | None, L22: np.ndarray, V2: np.ndarray,
                      y_new: np.ndarray) -> None:
        """Turn the factored rows (blocks L21, L22, V2) after the observations into
        observations valued ``y_new``."""
        n, m = self._n, y_new.shape[0]
        y_rest = y_new if L21 is None else y_new - L21 @ self._z[:n]
        z2 = solve_triangular(L22, y_rest, lower=True, check_finite=False)
        self._mean += z2 @ V2
        self._latent_var -= np.einsum("ij,ij->j", V2, V2)
        self._z[n:n + m] = z2
        self._n = n + m

    def _reserve(self, size: int) -> None:
        """Grow the buffers (doubling) to hold ``size`` rows (the pending ones kept)."""
        capacity = self._z.size
        if size <= capacity:
            return
        while capacity < size:
            capacity *= 2
        rows = self._n + self._k
        L = np.zeros((capacity, capacity))
        L[:rows, :rows] = self._L[:rows, :rows]
        V = np.zeros((capacity, self.grid.shape[0]))
        V[:rows] = self._V[:rows]
        z = np.zeros(capacity)
        z[:rows] = self._z[:rows]
        X = np.zeros((capacity, self.grid.shape[1]))
        X[:rows] = self._X[:rows]
        self._L, self._V, self._z, self._X = L, V, z, X
