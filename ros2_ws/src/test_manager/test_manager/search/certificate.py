"""What a Verified verdict may claim: the grid-wide multiplier and the surrogate check.

Stated confidence (``gp.confidence.delta``)
-------------------------------------------
Under the GP model, the latent robustness at a grid point p is
N(mean(p), std(p)²) given the observations, so P(f(p) < mean(p) − c·std(p))
= Φ(−c) at each point, and by the union bound over the grid P

    P(some p in P has f(p) < mean(p) − c·std(p)) ≤ |P|·Φ(−c) = δ
    for c = Φ⁻¹(1 − δ/|P|)                        (:func:`confidence_multiplier`).

So "min over P of mean − c·std > 0" (eq. 20 with n_conf = c) means: under
the model, every grid point satisfies the requirement, except with
probability at most δ.

With ``gp.calibrate_sigma`` the model's scale is not taken as configured but
bounded from the observations (``test_manager.search.gp``, "A bounded
scale"). δ is then split: :data:`SCALE_SHARE` (δ/2) for the scale bound,
whose level per check is (δ/2)/budget, a union bound over the at most
``budget`` checks of a search, and the rest for the grid
(c = Φ⁻¹(1 − δ/(2|P|))). Both fail together with probability ≤ δ. Which part
spends what is in ``test_manager.search.claims``.

The claim covers the grid points, not the points between them, and it is
only as good as the model (kernel, hyperparameters): :func:`surrogate_check`
tests the model against its own observations, and the resolution
(``test_manager.studies.resolution``) says how narrow a failure region the
campaign's settings can miss; with ``gp.cover_resolution`` the verifier
makes sure every box of the resolution holds a run (:func:`uncovered`), so
no failure that wide can be missed. ``docs/verification.md`` states all of
it for users.

Surrogate check (``gp.validation_gate``)
----------------------------------------
Before a Verified, the GP is checked against the observations themselves by
leave-one-out normalised errors e_i (:meth:`GridPosterior.leave_one_out`),
which are about N(0, 1) when the model holds. The model is called
over-confident when

- their std exceeds 1 + 3/√(2(n − 1)) (three standard errors of a sample std
  of n N(0, 1) values above 1), or
- one |e_i| exceeds Φ⁻¹(1 − α/(2n)) with α = :data:`OUTLIER_LEVEL`: under the
  model all n errors stay inside that band with probability ≥ 1 − α
  (Bonferroni), so an observation outside it is a surprise at level α, or
- the log marginal likelihood (eq. 23) rises by more than
  :data:`LIKELIHOOD_GAIN` (a Bayes factor of 20, "strong" evidence) when
  every length scale is multiplied by :data:`SHORTEN`: the observations
  themselves prefer a rougher model.

The thresholds and the response (shorten the length scales by
:data:`SHORTEN`, at most :data:`MAX_SHORTENINGS` times, and search on) are
chosen by the study in ``docs/RESULTS.md`` ("Defaults").
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage, stats

from .case import CaseDefinition, ParameterRange, check_int, check_number

#: Family-wise level of the outlier test on the leave-one-out errors.
OUTLIER_LEVEL = 0.01
#: log-likelihood gain (nats) of the shortened model that calls the model over-smooth.
LIKELIHOOD_GAIN = math.log(20.0)
#: Factor on every length scale when the check fails.
SHORTEN = 0.7
#: Shortenings at most; after that a failed check only withholds the Verified.
MAX_SHORTENINGS = 4


def confidence_multiplier(delta: float, n_points: int) -> float:
    """c = Φ⁻¹(1 − δ/|P|): the std multiple of eq. 20 that bounds, by the union
    bound, the probability of any of ``n_points`` grid points below its
    mean − c·std by ``delta`` (0 < δ < 1)."""
    delta = check_number(delta, "delta", minimum=0.0, strict=True)
    if delta >= 1.0:
        raise ValueError(f"delta must be < 1, got {delta:g}")
    n_points = check_int(n_points, "n_points", minimum=1)
    return float(stats.norm.isf(delta / n_points))


#: The share of δ spent on the scale bound when the scale is calibrated.
SCALE_SHARE = 0.5


def union_bound_delta(multiplier: float, n_points: int) -> float:
    """|P|·Φ(−c), capped at 1: the δ a fixed multiplier c (e.g. n_conf = 3) implies."""
    return float(min(1.0, n_points * stats.norm.sf(multiplier)))


def std_limit(n: int) -> float:
    """Largest leave-one-out error std not called over-confident, for n errors."""
    return 1.0 + 3.0 / math.sqrt(2.0 * max(n - 1, 1))


def outlier_limit(n: int) -> float:
    """Largest |leave-one-out error| not called a surprise, for n errors."""
    return float(stats.norm.isf(OUTLIER_LEVEL / (2.0 * n)))


@dataclass(frozen=True)
class SurrogateCheck:
    """The surrogate check of one GP against its ``n`` observations.

    ``loo_mean``/``loo_std``/``loo_max`` summarise the leave-one-out
    normalised errors (max of |e_i|, at observation number ``worst``, 0-based
    in observation order); ``std_limit``/``max_limit`` their thresholds;
    ``lml`` the log marginal likelihood, ``lml_shortened`` that with every
    length scale times :data:`SHORTEN`; ``reasons`` why the model is called
    over-confident (empty: it passed).
    """

    n: int
    loo_mean: float
    loo_std: float
    loo_max: float
    worst: int
    std_limit: float
    max_limit: float
    lml: float
    lml_shortened: float
    reasons: tuple[str, ...]

    @property
    def passed(self) -> bool:
        """True when no criterion calls the model over-confident."""
        return not self.reasons

    def describe(self) -> str:
        """One line: the statistics against their limits, and the outcome."""
        outcome = "passed" if self.passed else "over-confident: " + "; ".join(self.reasons)
        return (f"leave-one-out errors of {self.n} observations: mean {self.loo_mean:+.2f}, "
                f"std {self.loo_std:.2f} (limit {self.std_limit:.2f}), max |e| "
                f"{self.loo_max:.2f} (limit {self.max_limit:.2f}); log marginal likelihood "
                f"{self.lml:.1f}, {self.lml_shortened - self.lml:+.1f} with length scales x "
                f"{SHORTEN:g} (limit +{LIKELIHOOD_GAIN:.1f}); {outcome}")


def surrogate_check(errors: np.ndarray, lml: float, lml_shortened: float) -> SurrogateCheck:
    """Judge leave-one-out normalised ``errors`` (n,) and the log marginal
    likelihoods of the model and of its shortened twin (see the module docstring)."""
    errors = np.asarray(errors, dtype=float)
    n = errors.size
    if n < 2 or not np.all(np.isfinite(errors)):
        raise ValueError(f"the surrogate check needs >= 2 finite errors, got {errors!r}")
    magnitude = np.abs(errors)
    check = dict(n=n, loo_mean=float(errors.mean()), loo_std=float(errors.std(ddof=1)),
                 loo_max=float(magnitude.max()), worst=int(np.argmax(magnitude)),
                 std_limit=std_limit(n), max_limit=outlier_limit(n), lml=float(lml),
                 lml_shortened=float(lml_shortened))
    reasons = []
    if check["loo_std"] > check["std_limit"]:
        reasons.append(f"error std {check['loo_std']:.2f} > {check['std_limit']:.2f}")
    if check["loo_max"] > check["max_limit"]:
        reasons.append(f"observation {check['worst'] + 1} is {check['loo_max']:.1f} std from "
                       f"its prediction (> {check['max_limit']:.2f})")
    if lml_shortened - lml > LIKELIHOOD_GAIN:
        reasons.append(f"length scales x {SHORTEN:g} raise the log likelihood by "
                       f"{lml_shortened - lml:.1f} > {LIKELIHOOD_GAIN:.1f}")
    return SurrogateCheck(**check, reasons=tuple(reasons))


#: The resolution of a claim in length scales: Algorithm 1 found every failure box
#: RESOLUTION_RATIO·ℓ_i wide (on every axis i) in every trial on the spike landscapes of
#: ``test_manager.studies.resolution`` (Case 1 and Case 2 grids, Table 4 and δ = 0.01
#: settings; docs/verification.md, "Resolution"), and the boxes a covered resolution
#: fills. Planning rule: a requested resolution r [unit] asks for the length scale
#: r / RESOLUTION_RATIO. Which settings state which ratio: ``test_manager.search.claims``.
RESOLUTION_RATIO = 1.5
#: The same with ``gp.calibrate_sigma`` (docs/verification.md, "Resolution"): a
#: calibrated scale verifies the flat landscapes around a spike with fewer runs.
CALIBRATED_RESOLUTION_RATIO = 3.0


def length_scale_for(resolution: float, ratio: float = RESOLUTION_RATIO) -> float:
    """The length scale [unit] the bench plans for a requested ``resolution`` [unit],
    with settings whose resolution is ``ratio`` length scales
    (:meth:`~test_manager.search.verifier.GPSettings.resolution_ratio`)."""
    return float(resolution) / ratio


def box_points(case: CaseDefinition, ratio: float) -> tuple[int, ...]:
    """Grid points per axis of a failure box ``ratio`` length scales wide: the points
    within ratio·ℓ_i/2 of its centre on every axis i, or the whole axis where it is
    shorter (so that a box always fits, and a small grid still needs a run)."""
    return tuple(box_points_of(p, ratio) for p in case.parameters)


def box_centres(mask: np.ndarray, case: CaseDefinition, ratio: float) -> np.ndarray:
    """Flat boolean mask of the grid points c whose box ``ratio`` length scales wide
    around c, clipped to the grid, lies inside ``mask`` (flat, boolean). A box at the
    grid's edge is clipped, not dropped: a failure there is as wide as one inside."""
    box = np.ones(box_points(case, ratio), dtype=bool)
    return ndimage.binary_erosion(np.asarray(mask, dtype=bool).reshape(case.shape),
                                  structure=box, border_value=1).ravel()


def uncovered(observed: np.ndarray, case: CaseDefinition, ratio: float) -> np.ndarray:
    """Flat boolean mask of the grid points that lie in some box ``ratio`` length scales
    wide (around a grid point, clipped to the grid) holding no observation
    (``observed``: flat, boolean). All False: every such box holds an observation,
    so a failure filling one cannot go unseen."""
    box = np.ones(box_points(case, ratio), dtype=bool)
    centres = box_centres(~np.asarray(observed, dtype=bool), case, ratio)
    return ndimage.binary_dilation(centres.reshape(case.shape), structure=box).ravel()


def simulation_floor(case: CaseDefinition, ratio: float) -> int:
    """The fewest simulations with which *any* search can claim a resolution of
    ``ratio`` length scales on ``case``'s grid: the number of disjoint failure boxes
    of that width that fit in it. Each must hold a simulated point, or a failure
    filling it goes unseen; so no method, GP or not, verifies with fewer. A
    continuous axis of span s holds floor(s / (ratio·ℓ)) such boxes (at least one);
    the product over the axes can exceed any budget (it is a Python int)."""
    floor = 1
    for parameter in case.parameters:
        if parameter.continuous:
            width = ratio * parameter.length_scale
            floor *= max(1, int(math.floor((parameter.high - parameter.low) / width + 1e-9)))
        else:
            floor *= parameter.count // box_points_of(parameter, ratio)
    return floor


def box_points_of(parameter: ParameterRange, ratio: float) -> int:
    """Grid points of a stepped ``parameter`` in a box ``ratio`` length scales wide
    (:func:`box_points` for one axis)."""
    return min(2 * int(math.floor(ratio * parameter.length_scale / 2 / parameter.step + 1e-9))
               + 1, parameter.count)
