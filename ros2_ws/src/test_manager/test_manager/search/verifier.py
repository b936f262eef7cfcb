"""Algorithm 1 (automatic simulation-based testing) as ask/tell objects.

:class:`Verifier` runs Algorithm 1 of the paper for one case and one
requirement, without knowing anything about simulators or ROS:

1. ``n_seed`` Latin-hypercube seed points, drawn in the continuous parameter
   box with a seeded ``numpy.random.Generator`` and snapped to the nearest
   grid point (reference implementation). A seed that snaps onto an already
   chosen point is replaced by the nearest unchosen grid point (distance in
   length-scale units, ties to the lowest flat index), so there are always
   ``n_seed`` distinct seeds.
2. Then ``next = argmin`` over the grid points **not yet observed (nor
   excluded, nor pending)** of mean − κ·std (eq. 21); ties go to the lowest
   flat index.

Asynchronous acquisition (several simulations at once): :meth:`Verifier.ask`
may be called again while earlier asks are *pending* (asked, not yet told).
The mean of eq. 21 is that of the completed observations only; the std is
conditioned on the completed observations **and** the pending points. The
posterior variance does not depend on the observed values, so this is exact
(GP-BUCB, Desautels et al. 2014; with fixed hyperparameters the same as the
kriging believer): the next point goes where even the running simulations
will leave the GP unsure. With no point pending it is eq. 21 unchanged.
Pending seeds are skipped in favour of the next seed.

After every observation the verdict is updated, in this order:

- FALSIFIED as soon as an observed robustness is < 0 (a seed too). The
  counterexample is that point. A robustness of exactly 0 does not falsify
  (the paper's test is ρ < 0), and it can never verify either.
- VERIFIED when the seeds are done and min over the whole grid P of
  mean − c·std > 0 (eq. 20), with the mean and std of the completed
  observations only, never the pending-conditioned std (it is over-confident
  for a claim: the pending runs have not happened). Excluded points stay in
  that minimum: the claim covers all of P. Deviation from Algorithm 1: the
  check also runs after the last simulation of the budget, whose evidence
  Algorithm 1 drops. The multiplier c is ``n_conf`` (default 3, Table 4) or,
  with ``delta``, Φ⁻¹(1 − δ/|P|) for this case's grid
  (:mod:`test_manager.search.certificate`). With ``calibrate_sigma`` every
  std is scaled by the upper confidence bound of the observations' scale,
  recomputed after each tell (:mod:`test_manager.search.gp`, "A bounded
  scale"), and the grid gets δ/2: c = Φ⁻¹(1 − δ/(2|P|)).
- With ``cover_resolution``, a passed test (and gate) is a Verified only once
  every box RESOLUTION_RATIO·ℓ_i wide on every axis (configured ℓ) holds an
  observation or an excluded point
  (:func:`~test_manager.search.certificate.uncovered`): a failure region that
  wide cannot then go unseen, so the resolution is guaranteed, not measured.
  Until then the next asks go to the points of the uncovered boxes (the
  argmin of eq. 21 among them), and the check runs again after each tell.
- With ``validation_gate``, a passed eq. 20 test first runs the surrogate
  check (:func:`~test_manager.search.certificate.surrogate_check`: the
  GP's leave-one-out errors and marginal likelihood on its own
  observations). If it calls the model over-confident, there is no
  Verified: every length scale (the fitted ones when fitting) is multiplied
  by ``SHORTEN``, at most ``MAX_SHORTENINGS`` times, the posterior is rebuilt
  from all observations, and the search goes on; each such event is kept in
  :attr:`VerifierState.gate`, and the check behind a Verified in
  :attr:`VerifierState.validation`. The check is skipped once every grid
  point is observed (the claim then rests on observations alone). It is a
  deterministic function of the observations, so a replayed journal
  reproduces it.
- VERIFIED, exhaustively, when every grid point is observed (none excluded)
  with robustness > 0, whatever mean − c·std says: the simulations are
  deterministic, so on the grid the claim is then certain, as a brute-force
  search's (:attr:`VerifierState.exhaustive`). Deviation from Algorithm 1,
  which would run on to its budget and say INCONCLUSIVE.
- INCONCLUSIVE when ``budget`` observations are used, or when every grid
  point is observed or excluded (an excluded point, or a robustness of
  exactly 0, leaves the grid undecided).

A verdict, once reached, is final: the verifier accepts no more
observations, and its pending points are cancelled (their runs are of no
use to it any more). The std is latent or of a new observation per
``variance`` (see :mod:`test_manager.search.gp`). With
``fit_hyperparameters`` the GP's σ, constant mean and length scales are
refitted (bounded, regularised: :mod:`test_manager.search.gp`) and the
posterior rebuilt after every one of the first :data:`REFIT_ALWAYS`
observations, then whenever the observations have grown by
:data:`REFIT_GROWTH` since the last fit (in between, the new observation
extends the posterior under the last fit's hyperparameters): a fit and a
rebuild cost O(n³ + n²·|P|), so refitting after every observation would
make the search quadratic in cost per step, while a few more observations
barely move a maximum-likelihood fit. The pending-conditioned std comes
from the current model (its pending rows are rebuilt on the next ask).

The budget counts *asked* runs: ``ask()`` asks nothing more (returns None)
while the valid observations plus the pending points fill it, and it
ends INCONCLUSIVE once ``budget`` valid observations are told. So with N
simulations at once no simulation is ever started that the budget cannot
use, a pending run that turns out invalid gives its place back (invalid runs
never count, as before), and an INCONCLUSIVE verdict rests on exactly
``budget`` observations whatever N, so verdict tables compare across N.
(Counting completed runs instead would let up to N − 1 runs start past the
budget and be thrown away.)

:class:`CampaignVerifier` holds one :class:`Verifier` per requirement of a
case, where one simulation scores every requirement, in one of two modes:

- ``shared``: every simulation's robustness feeds the GP of every undecided
  requirement (decided ones are frozen at their verdict). The next point is
  the proposal, among the undecided requirements, with the lowest
  normalised acquisition value (mean − κ·std)/σ at its own argmin — i.e.
  the point with the lowest lower confidence bound over all undecided
  requirements, in units of the prior std; seeds come first, and ties go
  to the requirement listed first. The budget counts the case's
  simulations, and the case is done when every requirement is decided.
  With pending runs the rule is the same, each requirement's std being
  conditioned on the pending runs, which are pending for every undecided
  requirement (each will be told their result). A requirement decided
  while a run is pending is not told that run (it is frozen); the run still
  feeds the others.
- ``separate``: the paper's protocol. Requirements are tested one at a
  time, in order, each with its own simulations and budget; other
  requirements' runs are not used. With pending runs, the asks all go to
  the first undecided requirement (pending-aware on its own GP); the next
  requirement is asked for only once it is decided, and its pending runs
  are then cancelled. So requirements never overlap, as in the paper, at
  the price of idle workers while a requirement waits for its last runs.

A run that cannot be simulated validly is told with
:meth:`CampaignVerifier.tell_invalid`. It is asked once more, as the very
next ask (its point stays pending meanwhile); if it is invalid twice, the
grid point is excluded for the requirements it was meant for.
:class:`CampaignSearch` runs the cases of a campaign in order: a case is
asked for only once the one before it is done (and its pending runs
cancelled). Everything is deterministic for a given seed and sequence of
asks and tells; ``test_manager.runs.schedule`` fixes that sequence for N
workers.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from enum import IntEnum
from types import MappingProxyType
from typing import Literal

import numpy as np

from . import certificate
from .case import CampaignError, CaseDefinition, check_bool, check_choice, check_int, check_number
from .gp import VARIANCES, GaussianProcess, Variance, fixed_kernel, log_marginal_likelihood

Mode = Literal["shared", "separate"]
MODES: tuple[str, ...] = ("shared", "separate")


class Verdict(IntEnum):
    """Outcome of Algorithm 1; values match ``CampaignStatus.msg`` VERDICT_*."""

    RUNNING = 0
    VERIFIED = 1
    FALSIFIED = 2
    INCONCLUSIVE = 3


class VerifierError(ValueError):
    """A verifier was used wrongly: a point off the grid or already observed,
    a tell without a matching ask, or any call after the verdict."""


#: The paper's n_conf (Table 4), used when neither n_conf nor delta is given.
TABLE4_N_CONF = 3.0
#: With fit_hyperparameters: refit after each of the first REFIT_ALWAYS observations,
#: then when n_obs >= REFIT_GROWTH x the observations of the last fit.
REFIT_ALWAYS = 50
REFIT_GROWTH = 1.1


@dataclass(frozen=True)
class GPSettings:
    """Hyperparameters of Algorithm 1 (paper, Table 4; defaults are its values).

    ``n_seed`` LHS seeds; ``n_conf`` std multiple of the verification bound
    (eq. 20; None: :data:`TABLE4_N_CONF` unless ``delta``); ``delta`` the
    stated confidence instead of ``n_conf`` (the bound then uses
    Φ⁻¹(1 − δ/|P|), :func:`~test_manager.search.certificate.confidence_multiplier`);
    ``kappa`` std of the acquisition bound (eq. 21); ``sigma`` prior std and
    ``sigma_n`` observation noise std σ_ε, both in robustness units [-];
    ``variance`` latent | observation; ``fit_hyperparameters`` fits σ, a
    constant mean and ℓ after every observation (bounded by the configured
    values, :mod:`test_manager.search.gp`); ``validation_gate`` checks the
    GP against its observations before any Verified (module docstring);
    ``calibrate_sigma`` (needs ``delta``) adds a constant mean and scales
    every std by the upper confidence bound of the observations' scale
    (:mod:`test_manager.search.gp`, "A bounded scale"), spending half of δ;
    ``cover_resolution`` withholds a Verified until every box of the stated
    resolution holds an observation (module docstring).
    """

    n_seed: int = 1
    n_conf: float | None = None
    kappa: float = 2.0
    sigma: float = 0.5
    sigma_n: float = 0.02
    variance: Variance = "latent"
    fit_hyperparameters: bool = False
    delta: float | None = None
    validation_gate: bool = False
    calibrate_sigma: bool = False
    cover_resolution: bool = False

    def __post_init__(self) -> None:
        if self.n_conf is not None and self.delta is not None:
            raise CampaignError("n_conf", "give either n_conf or confidence.delta, not both")
        if self.calibrate_sigma is True and self.delta is None:
            raise CampaignError("calibrate_sigma", "needs confidence.delta: the bound on the "
                                                   "scale spends half of it")
        if self.calibrate_sigma is True and self.fit_hyperparameters is True:
            raise CampaignError("calibrate_sigma", "bounds the scale of fixed hyperparameters; "
                                                   "it cannot be combined with fit_hyperparameters")
        values = {
            "n_seed": check_int(self.n_seed, "n_seed", minimum=1),
            "kappa": check_number(self.kappa, "kappa", minimum=0.0),
            "sigma": check_number(self.sigma, "sigma", minimum=0.0, strict=True),
            "sigma_n": check_number(self.sigma_n, "sigma_n", minimum=0.0, strict=True),
            "variance": check_choice(self.variance, "variance", VARIANCES),
            "fit_hyperparameters": check_bool(self.fit_hyperparameters, "fit_hyperparameters"),
            "validation_gate": check_bool(self.validation_gate, "validation_gate"),
            "calibrate_sigma": check_bool(self.calibrate_sigma, "calibrate_sigma"),
            "cover_resolution": check_bool(self.cover_resolution, "cover_resolution"),
        }
        if self.n_conf is not None:
            values["n_conf"] = check_number(self.n_conf, "n_conf", minimum=0.0, strict=True)
        if self.delta is not None:
            delta = check_number(self.delta, "confidence.delta", minimum=0.0, strict=True)
            if delta >= 1.0:
                raise CampaignError("confidence.delta", f"must be < 1, got {delta:g}")
            values["delta"] = delta
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def multiplier(self, n_points: int) -> float:
        """The std multiple c of eq. 20 on a grid of ``n_points`` points."""
        if self.delta is not None:
            grid_delta, _ = certificate.split_delta(self.delta, self.calibrate_sigma)
            return certificate.confidence_multiplier(grid_delta, n_points)
        return TABLE4_N_CONF if self.n_conf is None else self.n_conf

    def resolution_ratio(self) -> float:
        """The stated resolution in length scales (:func:`certificate.resolution_ratio`)."""
        return certificate.resolution_ratio(self.calibrate_sigma, self.cover_resolution)

    def scale_level(self, budget: int) -> float | None:
        """The scale bound's level per check for a search of ``budget`` simulations
        (None unless ``calibrate_sigma``)."""
        return certificate.scale_level(self.delta, budget) if self.calibrate_sigma else None

    def to_dict(self) -> dict[str, object]:
        """The settings for a fingerprint: ``n_conf`` filled in unless ``delta``
        is given; ``delta`` and the flags after it only when used, so
        campaigns written before they existed keep their fingerprint."""
        data = asdict(self)
        if self.delta is None:
            data["n_conf"] = self.multiplier(1)
            del data["delta"]
        else:
            del data["n_conf"]
        for flag in ("validation_gate", "calibrate_sigma", "cover_resolution"):
            if not data[flag]:
                del data[flag]
        return data


@dataclass(frozen=True)
class Observation:
    """One observed robustness at a grid point."""

    index: int
    point: Mapping[str, float]
    robustness: float


@dataclass(frozen=True)
class Exclusion:
    """A grid point removed from the search, and why."""

    index: int
    point: Mapping[str, float]
    reason: str


@dataclass(frozen=True)
class Proposal:
    """A verifier's next point and its normalised acquisition value.

    ``acquisition`` is (mean − κ·std)/σ at the point [-]; −inf for a seed.
    """

    index: int
    point: Mapping[str, float]
    acquisition: float


@dataclass(frozen=True)
class VerifierState:
    """Snapshot of one verifier (arrays are copies, on the grid's flat order).

    ``min_lcb`` is min over P of mean − n_conf·std (NaN before the first
    observation); ``decided_at`` is the number of observations when the
    verdict was reached (None while RUNNING).
    """

    case: str
    requirement: str
    verdict: Verdict
    detail: str
    n_obs: int
    budget: int
    decided_at: int | None
    min_lcb: float
    min_observed: Observation | None
    counterexample: Observation | None
    mean: np.ndarray
    std: np.ndarray
    observations: tuple[Observation, ...]
    excluded: tuple[Exclusion, ...]
    n_conf: float = TABLE4_N_CONF
    length_scales: tuple[float, ...] = ()
    gate: tuple["GateEvent", ...] = ()
    validation: certificate.SurrogateCheck | None = None

    @property
    def exhaustive(self) -> bool:
        """Every grid point was simulated (none excluded): a verdict on the grid
        that rests on observations alone."""
        return len(self.observations) == self.mean.size and not self.excluded


@dataclass(frozen=True)
class GateEvent:
    """The surrogate check withheld a Verified after ``n_obs`` observations:
    its ``check`` and the length scales ``before`` → ``after`` (parameter
    units; equal once shortened ``MAX_SHORTENINGS`` times)."""

    n_obs: int
    check: certificate.SurrogateCheck
    before: tuple[float, ...]
    after: tuple[float, ...]

    @property
    def action(self) -> str:
        """What the verifier did, in words."""
        if self.after == self.before:
            return (f"kept the length scales {_scales(self.before)} (shortened "
                    f"{certificate.MAX_SHORTENINGS} times already) and searched on")
        return (f"shortened the length scales {_scales(self.before)} -> "
                f"{_scales(self.after)} and searched on")


def _scales(scales: Sequence[float]) -> str:
    return "(" + ", ".join(f"{s:.3g}" for s in scales) + ")"


def latin_hypercube(n_samples: int, n_dims: int, rng: np.random.Generator) -> np.ndarray:
    """``n_samples`` Latin-hypercube points in the unit cube, (n_samples, n_dims).

    Each dimension is cut into ``n_samples`` equal slots; every slot is used
    once per dimension (a random permutation) at a uniform position inside it.
    """
    slots = np.stack([rng.permutation(n_samples) for _ in range(n_dims)], axis=1)
    return (slots + rng.random((n_samples, n_dims))) / n_samples


def latin_hypercube_seeds(case: CaseDefinition, n_seed: int,
                          rng: np.random.Generator) -> np.ndarray:
    """Flat grid indices of ``n_seed`` distinct LHS seed points.

    :func:`latin_hypercube` scaled to the parameter box, snapped to the
    nearest grid point; a duplicate is replaced by the nearest unchosen grid
    point (distance in length-scale units, ties to the lowest flat index).
    """
    n_seed = check_int(n_seed, "n_seed", minimum=1)
    if n_seed > case.n_points:
        raise CampaignError("n_seed", f"must be <= the {case.n_points} grid points of "
                                      f"case {case.name!r}, got {n_seed}")
    fractions = latin_hypercube(n_seed, len(case.parameters), rng)
    lows = np.array([p.low for p in case.parameters])
    highs = np.array([p.high for p in case.parameters])
    samples = lows + fractions * (highs - lows)
    snapped = case.snap(samples)
    chosen = np.zeros(case.n_points, dtype=bool)
    seeds = np.empty(n_seed, dtype=np.int64)
    for i, index in enumerate(snapped):
        if chosen[index]:
            distance = np.sum(((case.grid - samples[i]) / case.length_scales) ** 2, axis=1)
            distance[chosen] = np.inf
            index = int(np.argmin(distance))
        chosen[index] = True
        seeds[i] = index
    return seeds


class Verifier:
    """Algorithm 1 for one case and one requirement, as ask/tell.

    ``budget`` is the maximum number of observations (simulations); ``seed``
    seeds the LHS. The other keywords are :class:`GPSettings`.
    """

    def __init__(self, case: CaseDefinition, requirement: str, *, budget: int, seed: int,
                 n_seed: int = 1, n_conf: float | None = None, kappa: float = 2.0,
                 sigma: float = 0.5, sigma_n: float = 0.02,
                 variance: Variance = "latent", fit_hyperparameters: bool = False,
                 delta: float | None = None, validation_gate: bool = False,
                 calibrate_sigma: bool = False, cover_resolution: bool = False) -> None:
        if requirement not in case.requirements:
            raise VerifierError(f"requirement {requirement!r} is not one of case "
                                f"{case.name!r}'s requirements {list(case.requirements)}")
        self.case = case
        self.requirement = requirement
        self.settings = GPSettings(n_seed=n_seed, n_conf=n_conf, kappa=kappa, sigma=sigma,
                                   sigma_n=sigma_n, variance=variance,
                                   fit_hyperparameters=fit_hyperparameters, delta=delta,
                                   validation_gate=validation_gate,
                                   calibrate_sigma=calibrate_sigma,
                                   cover_resolution=cover_resolution)
        self.n_conf = self.settings.multiplier(case.n_points)
        self.budget = check_int(budget, "budget", minimum=1)
        self.seed = check_int(seed, "seed", minimum=0)
        if self.settings.n_seed > self.budget:
            raise CampaignError("n_seed", f"must be <= budget ({self.budget}), "
                                          f"got {self.settings.n_seed}")
        self._capacity = min(self.budget, case.n_points)
        case.check_memory(self._capacity)
        self._length_scales = tuple(case.length_scales)  # the gate may shorten them
        self._gate: list[GateEvent] = []
        self._validation: certificate.SurrogateCheck | None = None
        self._gaps: np.ndarray | None = None  # points of uncovered boxes, while filling them
        self._model = self._new_model()
        self._fitted_at = 0  # observations of the last hyperparameter fit
        self._posterior = self._model.grid_posterior(case.grid, capacity=self._capacity)
        self._seeds = latin_hypercube_seeds(case, self.settings.n_seed,
                                            np.random.default_rng(self.seed))
        self._observed = np.zeros(case.n_points, dtype=bool)
        self._excluded = np.zeros(case.n_points, dtype=bool)
        self._observations: list[Observation] = []
        self._exclusions: list[Exclusion] = []
        self._pending: list[int] = []  # asked, not yet told, in ask order
        self._proposal: Proposal | None = None
        self._proposed = False  # _proposal is up to date
        self._verdict = Verdict.RUNNING
        self._detail = "seeding"
        self._decided_at: int | None = None
        self._counterexample: Observation | None = None

    @property
    def verdict(self) -> Verdict:
        """The current verdict."""
        return self._verdict

    @property
    def n_obs(self) -> int:
        """Number of observations told so far."""
        return len(self._observations)

    @property
    def seeds(self) -> tuple[dict[str, float], ...]:
        """The LHS seed points, in the order they are asked."""
        return tuple(self.case.point(int(i)) for i in self._seeds)

    @property
    def pending(self) -> tuple[dict[str, float], ...]:
        """The points asked and not yet told, in ask order."""
        return tuple(self.case.point(i) for i in self._pending)

    def propose(self) -> Proposal | None:
        """The point :meth:`ask` would ask now and its normalised acquisition
        value, without asking it; None when nothing can be asked until a
        pending point is told (every grid point not observed or excluded is
        pending, or the observations and pending points fill the budget).

        Calling it again without another call in between returns the same
        proposal.
        """
        self._require_running("propose")
        if not self._proposed:
            self._proposal = self._next_proposal()
            self._proposed = True
        return self._proposal

    def ask(self, point: Mapping[str, float] | None = None) -> dict[str, float] | None:
        """Ask the next point to simulate: {parameter name: value} in its units.

        The point is pending until it is told. Each call asks another point
        (the std conditioned on the pending ones); None when nothing can be
        asked now (see :meth:`propose`). ``point`` asks that grid point
        instead of the proposal (e.g. a journaled run on resume); it must be
        neither observed, excluded nor pending, and fit in the budget.
        """
        self._require_running("ask")
        if point is None:
            proposal = self.propose()
            if proposal is None:
                return None
            index = proposal.index
        else:
            index = self._index(point)
            self._check_askable(index)
        self._pending.append(index)
        self._proposed = False
        return self.case.point(index)

    def tell(self, point: Mapping[str, float], robustness: float) -> None:
        """Record the robustness [-] observed at the grid point ``point``
        (pending or not: a point need not have been asked)."""
        self._require_running("tell")
        index = self._index(point)
        if isinstance(robustness, bool) or not isinstance(robustness, (int, float, np.floating)) \
                or not np.isfinite(robustness):
            raise VerifierError(f"robustness of {self.requirement!r} at {dict(point)} must be a "
                                f"finite number, got {robustness!r}")
        self._check_unused(index)
        observation = Observation(index, MappingProxyType(self.case.point(index)), float(robustness))
        self._observations.append(observation)
        self._observed[index] = True
        if index in self._pending:
            self._pending.remove(index)
        self._proposed = False
        self._update_posterior(observation)
        self._update_verdict(observation)

    def exclude(self, point: Mapping[str, float], reason: str) -> None:
        """Remove a grid point that cannot be simulated validly (pending or not);
        it is never asked again."""
        self._require_running("exclude")
        index = self._index(point)
        if self._observed[index] or self._excluded[index]:
            raise VerifierError(f"{self.case.point(index)} is already "
                                f"{'observed' if self._observed[index] else 'excluded'} "
                                f"for {self.requirement!r}; it cannot be excluded")
        self._excluded[index] = True
        self._exclusions.append(Exclusion(index, MappingProxyType(self.case.point(index)), reason))
        if index in self._pending:
            self._pending.remove(index)
        self._proposed = False
        if not self._available().any():
            self._decide(Verdict.INCONCLUSIVE, "every grid point is observed or excluded")
        elif self._gaps is not None:
            # Eq. 20 passed at the last tell and the posterior has not changed since:
            # excluding the last open points of the boxes completes the Verified.
            self._verify_when_covered(self._min_lcb())

    @property
    def state(self) -> VerifierState:
        """A snapshot of the verdict, the posterior on the grid and the observations."""
        mean, std = self._posterior.mean, self._posterior.std
        return VerifierState(
            case=self.case.name, requirement=self.requirement, verdict=self._verdict,
            detail=self._detail, n_obs=self.n_obs, budget=self.budget,
            decided_at=self._decided_at, min_lcb=self._min_lcb(),
            min_observed=min(self._observations, key=lambda o: o.robustness, default=None),
            counterexample=self._counterexample, mean=mean, std=std,
            observations=tuple(self._observations), excluded=tuple(self._exclusions),
            n_conf=self.n_conf, length_scales=self._length_scales, gate=tuple(self._gate),
            validation=self._validation)

    def observed(self) -> tuple[np.ndarray, np.ndarray]:
        """Observed grid points (n_obs, k) [units] and their robustness (n_obs,) [-]."""
        indices = np.array([o.index for o in self._observations], dtype=np.int64)
        return (self.case.grid[indices].copy(),
                np.array([o.robustness for o in self._observations]))

    def model(self) -> GaussianProcess:
        """A GP with this verifier's settings and current length scales, fitted
        to its observations (for predictions off the grid, eq. 23, and validation)."""
        return self._model.clone().fit(*self.observed())

    def _new_model(self) -> GaussianProcess:
        return GaussianProcess(self._length_scales, sigma=self.settings.sigma,
                               sigma_n=self.settings.sigma_n, variance=self.settings.variance,
                               fit_hyperparameters=self.settings.fit_hyperparameters,
                               scale_level=self.settings.scale_level(self.budget))

    def _rebuild_posterior(self) -> None:
        """Refit the model to every observation and rebuild the grid posterior
        (its pending rows are rebuilt by the next proposal)."""
        self._fitted_at = self.n_obs
        self._model.fit(*self.observed())
        self._posterior = self._model.grid_posterior(self.case.grid, capacity=self._capacity)

    def _require_running(self, action: str) -> None:
        if self._verdict is not Verdict.RUNNING:
            raise VerifierError(f"cannot {action}: the verifier of {self.requirement!r} in case "
                                f"{self.case.name!r} is decided ({self._verdict.name})")

    def _index(self, point: Mapping[str, float]) -> int:
        try:
            return self.case.index_of(point)
        except CampaignError as error:
            raise VerifierError(str(error)) from error

    def _check_unused(self, index: int) -> None:
        if self._observed[index]:
            raise VerifierError(f"{self.case.point(index)} was already observed for "
                                f"{self.requirement!r}; a point is never observed twice")
        if self._excluded[index]:
            raise VerifierError(f"{self.case.point(index)} was excluded for {self.requirement!r}")

    def _check_askable(self, index: int) -> None:
        self._check_unused(index)
        if index in self._pending:
            raise VerifierError(f"{self.case.point(index)} is pending for {self.requirement!r}; "
                                "it cannot be asked again before it is told")
        if self.n_obs + len(self._pending) >= self.budget:
            raise VerifierError(f"the budget of {self.budget} simulations of {self.requirement!r} "
                                f"is filled by {self.n_obs} observations and "
                                f"{len(self._pending)} pending runs")

    def _available(self) -> np.ndarray:
        """Grid points neither observed nor excluded (pending ones included)."""
        return ~(self._observed | self._excluded)

    def _seeding(self) -> bool:
        return bool(self._available()[self._seeds].any())

    def _next_proposal(self) -> Proposal | None:
        if self.n_obs + len(self._pending) >= self.budget:
            return None
        askable = self._available()
        askable[self._pending] = False
        if self._gaps is not None:
            askable &= self._gaps
        for index in self._seeds:
            if askable[index]:
                return Proposal(int(index), MappingProxyType(self.case.point(int(index))), -np.inf)
        if not askable.any():
            return None
        if self._pending:
            self._posterior.set_pending(self.case.grid[self._pending])
            std = self._posterior.pending_std
        else:
            std = self._posterior.std
        acquisition = self._posterior.mean - self.settings.kappa * std
        acquisition[~askable] = np.inf
        index = int(np.argmin(acquisition))
        return Proposal(index, MappingProxyType(self.case.point(index)),
                        float(acquisition[index] / self.settings.sigma))

    def _update_posterior(self, observation: Observation) -> None:
        if self.settings.fit_hyperparameters and (
                self.n_obs <= REFIT_ALWAYS or self.n_obs >= REFIT_GROWTH * self._fitted_at):
            # New hyperparameters change every covariance: rebuild from all observations.
            self._rebuild_posterior()
        else:
            self._posterior.extend(self.case.grid[observation.index][None, :],
                                   np.array([observation.robustness]))

    def _min_lcb(self) -> float:
        if not self._observations:
            return float("nan")
        return float(np.min(self._posterior.mean - self.n_conf * self._posterior.std))

    def _passes_surrogate_check(self) -> bool:
        """With the gate on: check the model (see the module docstring); if it is
        over-confident, record it, shorten the length scales and return False."""
        if not self.settings.validation_gate or self._observed.all():
            return True
        check = self.surrogate_check()
        if check.passed:
            self._validation = check
            return True
        before = (self._model.hyperparameters_[1] if self.settings.fit_hyperparameters
                  else self._length_scales)
        shortenings = sum(event.after != event.before for event in self._gate)
        after = before
        if shortenings < certificate.MAX_SHORTENINGS:
            after = tuple(certificate.SHORTEN * s for s in before)
            self._length_scales = after
            self._model = self._new_model()
            self._rebuild_posterior()
        self._gate.append(GateEvent(self.n_obs, check, tuple(before), tuple(after)))
        return False

    def _verify_when_covered(self, min_lcb: float) -> bool:
        """After eq. 20 (and the gate) passed: VERIFIED if every box of the resolution is
        covered (or covering is off); else keep the uncovered boxes' points for the asks."""
        gaps = self._uncovered()
        if gaps.any():
            self._gaps = gaps
            return False
        covered = (f", and every box {certificate.RESOLUTION_RATIO:g} length scales wide "
                   f"holds an observation" if self.settings.cover_resolution else "")
        self._decide(Verdict.VERIFIED, f"min over the grid of mean - {self.n_conf:.3g} std "
                                       f"= {min_lcb:.4g} > 0{covered}")
        return True

    def _uncovered(self) -> np.ndarray:
        """With ``cover_resolution``: the points of the boxes of the stated resolution
        that hold no observation (excluded points count as covered: they can never
        be simulated); all False without it."""
        if not self.settings.cover_resolution:
            return np.zeros(self.case.n_points, dtype=bool)
        return certificate.uncovered(self._observed | self._excluded, self.case,
                                     certificate.RESOLUTION_RATIO)

    def surrogate_check(self) -> certificate.SurrogateCheck:
        """The validation gate's check of the current model against its observations
        (needs >= 2; see the module docstring), whether or not the gate is on."""
        errors, _ = self._posterior.leave_one_out()
        sigma, scales, mean_std = self._model.kernel_parts()
        shortened = fixed_kernel(sigma, [certificate.SHORTEN * s for s in scales], mean_std)
        points, robustness = self.observed()
        return certificate.surrogate_check(
            errors, self._posterior.log_marginal_likelihood(),
            log_marginal_likelihood(shortened, self.settings.sigma_n, points, robustness,
                                    scale_level=self._posterior.scale_level))

    def _update_verdict(self, observation: Observation) -> None:
        if observation.robustness < 0:
            self._counterexample = observation
            self._decide(Verdict.FALSIFIED, f"observed robustness {observation.robustness:.4g} < 0 "
                                            f"at {dict(observation.point)}")
            return
        seeding = self._seeding()
        min_lcb = self._min_lcb()
        self._gaps = None
        if not seeding and min_lcb > 0 and self._passes_surrogate_check() \
                and self._verify_when_covered(min_lcb):
            return
        min_lcb = self._min_lcb()  # the surrogate check may have rebuilt the posterior
        # Only once the grid is full: the scan over observations is per tell.
        if self._observed.all() and (lowest := min(o.robustness for o in self._observations)) > 0:
            self._decide(Verdict.VERIFIED, f"every grid point observed, min robustness "
                                           f"{lowest:.4g} > 0 (exhaustive)")
        elif self.n_obs >= self.budget:
            self._decide(Verdict.INCONCLUSIVE, f"budget of {self.budget} simulations used "
                                               f"(min lower bound {min_lcb:.4g})")
        elif not self._available().any():
            self._decide(Verdict.INCONCLUSIVE, f"every grid point is observed or excluded "
                                               f"(min lower bound {min_lcb:.4g})")
        else:
            self._detail = ("seeding" if seeding else "searching" if self._gaps is None
                            else "covering the resolution")

    def _decide(self, verdict: Verdict, detail: str) -> None:
        self._verdict = verdict
        self._detail = detail
        self._decided_at = self.n_obs
        self._pending.clear()  # cancelled: a decided verifier takes no more observations
        self._proposed = False


@dataclass(frozen=True)
class Ask:
    """One run to simulate.

    ``point`` holds the swept parameters, ``parameters`` every scenario
    parameter (swept, then fixed), in their units. ``run_key`` names the
    search the run belongs to (the case in shared mode, ``case/requirement``
    in separate mode); ``requirements`` are those whose verifiers it feeds;
    ``attempt`` is 2 for the retry of an invalid run.
    """

    case: str
    scenario: str
    run_key: str
    point: Mapping[str, float]
    parameters: Mapping[str, float]
    requirements: tuple[str, ...]
    attempt: int


class CampaignVerifier:
    """The verifiers of one case, fed by simulations that score all requirements.

    ``requirements`` defaults to the case's; ``budget`` counts simulations
    per case (shared) or per case × requirement (separate). Several asks may
    be pending at once (see the module docstring).
    """

    #: Attempts at a grid point before it is excluded as invalid.
    MAX_ATTEMPTS = 2

    def __init__(self, case: CaseDefinition, *, mode: Mode = "shared", budget: int, seed: int,
                 settings: GPSettings | None = None) -> None:
        self.case = case
        self.mode: Mode = check_choice(mode, "mode", MODES)  # type: ignore[assignment]
        self.settings = settings if settings is not None else GPSettings()
        self._verifiers = {requirement: Verifier(case, requirement, budget=budget, seed=seed,
                                                 **asdict(self.settings))
                           for requirement in case.requirements}
        self._pending: dict[int, Ask] = {}  # outstanding asks by grid index, in ask order
        # Invalid runs to ask again, in order; their points stay pending in the verifiers.
        self._retries: list[Ask] = []
        self._invalid_attempts: dict[tuple[str, int], int] = {}
        self._simulations = 0
        self._invalid_runs = 0
        self._contradictions: list[tuple[str, Observation]] = []

    @property
    def verifiers(self) -> Mapping[str, Verifier]:
        """The verifier of every requirement, in requirement order (read-only view)."""
        return MappingProxyType(self._verifiers)

    @property
    def done(self) -> bool:
        """True when every requirement has a verdict."""
        return all(v.verdict is not Verdict.RUNNING for v in self._verifiers.values())

    @property
    def pending(self) -> tuple[Ask, ...]:
        """The asks not yet told, in ask order (a decided search cancels its own)."""
        return tuple(self._pending.values())

    @property
    def simulations(self) -> int:
        """Valid runs told so far."""
        return self._simulations

    @property
    def invalid_runs(self) -> int:
        """Invalid runs told so far."""
        return self._invalid_runs

    @property
    def states(self) -> dict[str, VerifierState]:
        """State of every requirement's verifier, in requirement order."""
        return {name: verifier.state for name, verifier in self._verifiers.items()}

    @property
    def contradictions(self) -> tuple[tuple[str, Observation], ...]:
        """Robustness < 0 seen for an already VERIFIED requirement in a later
        run (its verdict stays final, the finding is kept)."""
        return tuple(self._contradictions)

    def propose(self) -> Ask | None:
        """The run :meth:`ask` would ask now, without asking it; None when the
        case is done or nothing can be asked until a pending run is told."""
        running = [v for v in self._verifiers.values() if v.verdict is Verdict.RUNNING]
        if not running:
            return None
        if self._retries:
            retry = self._retries[0]
            return self._make_ask(self.case.index_of(retry.point), retry.run_key,
                                  tuple(r for r in retry.requirements
                                        if self._verifiers[r].verdict is Verdict.RUNNING))
        if self.mode == "separate":
            proposal, serving = running[0].propose(), [running[0]]
            run_key = f"{self.case.name}/{running[0].requirement}"
        else:
            proposals = [v.propose() for v in running]
            if any(p is None for p in proposals):
                return None
            proposal = min(proposals, key=lambda p: p.acquisition)  # first of ties wins
            serving, run_key = running, self.case.name
        if proposal is None:
            return None
        return self._make_ask(proposal.index, run_key, tuple(v.requirement for v in serving))

    def ask(self, point: Mapping[str, float] | None = None) -> Ask | None:
        """Ask the next run: it is pending until told. Each call asks another
        run; None when the case is done or nothing can be asked now.

        ``point`` asks that grid point instead of the proposal, for the same
        requirements (e.g. a journaled run on resume); a due retry of an
        invalid run cannot be replaced.
        """
        ask = self.propose()
        if ask is None:
            if point is not None:
                raise VerifierError(f"case {self.case.name!r} asks nothing now; {dict(point)} "
                                    f"cannot be asked")
            return None
        if self._retries:
            if point is not None and self._index(point) != self._index(ask.point):
                raise VerifierError(f"the retry of the invalid run at {dict(ask.point)} is due in "
                                    f"case {self.case.name!r}; {dict(point)} cannot be asked")
            self._retries.pop(0)  # its point is still pending in the verifiers
        else:
            if point is not None:
                ask = self._make_ask(self._index(point), ask.run_key, ask.requirements)
            index = self._index(ask.point)
            for requirement in ask.requirements:
                self._verifiers[requirement]._check_askable(index)
            for requirement in ask.requirements:
                self._verifiers[requirement].ask(ask.point)
        self._pending[self._index(ask.point)] = ask
        return ask

    def tell(self, point: Mapping[str, float], robustness: Mapping[str, float]) -> None:
        """Record a valid run at the pending ``point``: robustness per requirement [-].

        Every requirement the run was asked for must be present; others of
        the case may be (they are kept only to report contradictions), and
        requirements the case does not test are ignored: one simulation is
        scored against every requirement of the campaign. Requirements
        decided since the ask are not told.
        """
        index, ask = self._take_pending(point)
        robustness = {r: v for r, v in robustness.items() if r in self._verifiers}
        missing = [r for r in ask.requirements if r not in robustness]
        if missing:
            raise VerifierError(f"robustness for {missing} is missing from the run at {dict(point)}")
        del self._pending[index]
        self._simulations += 1
        told = []
        for requirement in ask.requirements:
            if self._verifiers[requirement].verdict is Verdict.RUNNING:
                self._verifiers[requirement].tell(point, robustness[requirement])
                told.append(requirement)
        self._note_contradictions(index, ask, robustness, told)
        self._drop_obsolete()

    def warm_start(self, point: Mapping[str, float], robustness: Mapping[str, float]
                   ) -> tuple[str, ...]:
        """Take over an earlier campaign's valid run at the grid point ``point``
        (robustness per requirement [-]) before this case asks anything.

        Only requirements in ``robustness`` that are still RUNNING and have no
        observation at ``point`` yet are told; they are returned. The caller
        vouches that the run is the one this case would simulate (same CA
        system, scenario and requirement definition: ``runs/warm_start.py``).
        It counts as an observation, so towards the budget.
        """
        if self._pending or self._simulations or self._invalid_runs:
            raise VerifierError(f"case {self.case.name!r} has run already; a warm start comes "
                                "before its first run")
        index = self.case.index_of(point)
        told = tuple(name for name, verifier in self._verifiers.items()
                     if name in robustness and verifier.verdict is Verdict.RUNNING
                     and not verifier._observed[index])
        for name in told:
            self._verifiers[name].tell(point, robustness[name])
        return told

    def tell_invalid(self, point: Mapping[str, float], reason: str) -> None:
        """Record that the run at the pending ``point`` could not be simulated validly.

        The point is asked again next; after :attr:`MAX_ATTEMPTS` invalid runs
        it is excluded for the requirements the run was meant for.
        """
        index, ask = self._take_pending(point)
        del self._pending[index]
        key = (ask.run_key, index)
        self._invalid_attempts[key] = self._invalid_attempts.get(key, 0) + 1
        self._invalid_runs += 1
        running = [r for r in ask.requirements if self._verifiers[r].verdict is Verdict.RUNNING]
        if self._invalid_attempts[key] >= self.MAX_ATTEMPTS:
            for requirement in running:
                self._verifiers[requirement].exclude(
                    point, f"invalid {self._invalid_attempts[key]} times; last: {reason}")
        elif running:
            self._retries.append(ask)
        self._drop_obsolete()

    def _index(self, point: Mapping[str, float]) -> int:
        try:
            return self.case.index_of(point)
        except CampaignError as error:
            raise VerifierError(str(error)) from error

    def _make_ask(self, index: int, run_key: str, requirements: tuple[str, ...]) -> Ask:
        point = self.case.point(index)
        return Ask(case=self.case.name, scenario=self.case.scenario, run_key=run_key,
                   point=MappingProxyType(point),
                   parameters=MappingProxyType(self.case.scenario_parameters(point)),
                   requirements=requirements,
                   attempt=self._invalid_attempts.get((run_key, index), 0) + 1)

    def _take_pending(self, point: Mapping[str, float]) -> tuple[int, Ask]:
        if not self._pending:
            raise VerifierError(f"no run of case {self.case.name!r} is outstanding; "
                                f"ask() before telling {dict(point)}")
        index = self._index(point)
        if index not in self._pending:
            raise VerifierError(f"told {dict(point)} but the outstanding runs of case "
                                f"{self.case.name!r} are at "
                                f"{[dict(a.point) for a in self._pending.values()]}")
        return index, self._pending[index]

    def _drop_obsolete(self) -> None:
        """Cancel pending asks and retries that serve no undecided requirement."""
        running = {r for r, v in self._verifiers.items() if v.verdict is Verdict.RUNNING}
        self._pending = {i: a for i, a in self._pending.items() if running & set(a.requirements)}
        self._retries = [a for a in self._retries if running & set(a.requirements)]

    def _note_contradictions(self, index: int, ask: Ask, robustness: Mapping[str, float],
                             told: Sequence[str]) -> None:
        for requirement, value in robustness.items():
            if requirement not in told and value < 0 \
                    and self._verifiers[requirement].verdict is Verdict.VERIFIED:
                self._contradictions.append(
                    (requirement, Observation(index, ask.point, float(value))))


class CampaignSearch:
    """A campaign's cases, searched one after another in the given order."""

    def __init__(self, cases: Sequence[CampaignVerifier]) -> None:
        self.cases = tuple(cases)
        names = [c.case.name for c in self.cases]
        if not names or len(set(names)) != len(names):
            raise VerifierError(f"a campaign needs one or more distinct cases, got {names}")

    @property
    def done(self) -> bool:
        """True when every case is done."""
        return all(c.done for c in self.cases)

    @property
    def pending(self) -> tuple[Ask, ...]:
        """The asks not yet told, in ask order."""
        return tuple(ask for case in self.cases for ask in case.pending)

    @property
    def states(self) -> dict[tuple[str, str], VerifierState]:
        """State per (case, requirement), in campaign order."""
        return {(c.case.name, requirement): state
                for c in self.cases for requirement, state in c.states.items()}

    def propose(self) -> Ask | None:
        """The run :meth:`ask` would ask now, without asking it."""
        current = self._current()
        return None if current is None else current.propose()

    def ask(self, point: Mapping[str, float] | None = None) -> Ask | None:
        """Ask the next run of the first unfinished case (``point`` instead of its
        proposal, see :meth:`CampaignVerifier.ask`); None when all cases are done
        or nothing can be asked until a pending run is told (see :attr:`done`)."""
        current = self._current()
        if current is None:
            if point is not None:
                raise VerifierError(f"the campaign is done; {dict(point)} cannot be asked")
            return None
        return current.ask(point)

    def tell(self, point: Mapping[str, float], robustness: Mapping[str, float]) -> None:
        """Record a valid run of a pending ask (see :meth:`CampaignVerifier.tell`)."""
        self._require_current().tell(point, robustness)

    def tell_invalid(self, point: Mapping[str, float], reason: str) -> None:
        """Record an invalid run of a pending ask."""
        self._require_current().tell_invalid(point, reason)

    def _current(self) -> CampaignVerifier | None:
        # Only the first unfinished case has pending asks: a case is asked for
        # once the one before it is done, and a done case cancels its own.
        return next((case for case in self.cases if not case.done), None)

    def _require_current(self) -> CampaignVerifier:
        current = self._current()
        if current is None:
            raise VerifierError("the campaign is done; there is no outstanding run")
        return current
