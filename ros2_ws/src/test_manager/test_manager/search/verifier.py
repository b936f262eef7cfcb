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
Then the next point *explores where the claim is blocked*: of the askable
points whose bound of eq. 20, mean − c·std (the completed observations'),
is not above zero, it takes the one whose std, conditioned on the completed
observations **and** the pending points, is largest (ties to the lowest
flat index), in the spirit of GP-UCB-PE (Contal et al. 2013), whose
exploration steps take the largest conditioned std in the region that
matters. Where no askable point blocks the claim (a failure is what is left
to find, or the covered resolution holds it), it is eq. 21 with the std
conditioned on the pending points (the kriging believer; GP-BUCB). The
posterior variance does not depend on the observed values, so the
conditioned std is exact: the next point goes where even the running
simulations will leave the GP unsure. With no point pending it is eq. 21
unchanged. Pending seeds are skipped in favour of the next seed. (The
kriging believer alone needed more simulations at N = 2 than one worker
on the Case-1 ground truth: docs/verification.md, "With several workers".)

After every observation the verdict is updated, in this order:

- FALSIFIED as soon as an observed robustness is < 0 (a seed too). The
  counterexample is that point. A robustness of exactly 0 does not falsify
  (the paper's test is ρ < 0), and it can never verify either.
- VERIFIED when the seeds are done and min over the whole grid P of
  mean − c·std > 0 (eq. 20), with the mean and std of the completed
  observations only, never the pending-conditioned std (it is over-confident
  for a claim: the pending runs have not happened), and then every check of
  the settings passes. Excluded points stay in that minimum: the claim
  covers all of P. Deviation from Algorithm 1: the test also runs after the
  last simulation of the budget, whose evidence Algorithm 1 drops. What c
  is, the GP, and the checks are the parts of :class:`GPSettings`
  (:mod:`test_manager.search.claims`): c is Table 4's ``n_conf`` or, with a
  stated δ, Φ⁻¹(1 − δ_P/|P|) for the share δ_P of δ left to this case's grid
  (all of it, or δ/2 with a calibrated scale, whose every std is scaled by
  the upper confidence bound of the observations' scale, recomputed after
  each tell: :mod:`test_manager.search.gp`, "A bounded scale").
- The checks run in order once eq. 20 passes (:class:`~test_manager.search.claims.Check`),
  each passing or holding the Verified back:

  - the validation gate runs the surrogate check
    (:func:`~test_manager.search.certificate.surrogate_check`: the GP's
    leave-one-out errors and marginal likelihood on its own observations).
    If it calls the model over-confident, there is no Verified: every length
    scale (the fitted ones when fitting) is multiplied by ``SHORTEN``, at most
    ``MAX_SHORTENINGS`` times, the posterior is rebuilt from all observations,
    and the search goes on; each such event is kept in
    :attr:`VerifierState.gate`, and the check behind a Verified in
    :attr:`VerifierState.validation`. It is skipped once every grid point is
    observed (the claim then rests on observations alone). It is a
    deterministic function of the observations, so a replayed journal
    reproduces it.
  - the covered resolution holds the Verified until every box
    RESOLUTION_RATIO·ℓ_i wide on every axis (configured ℓ) holds an
    observation or an excluded point
    (:func:`~test_manager.search.certificate.uncovered`): a failure region that
    wide cannot then go unseen, so the resolution is guaranteed, not measured.
    Until then the next asks go to the points of the uncovered boxes (the
    argmin of eq. 21 among them), and the checks run again after each tell.

  The Verified's claim (:class:`~test_manager.search.claims.Claim`) is then
  :attr:`VerifierState.claim`.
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
``variance`` (see :mod:`test_manager.search.gp`). With fitted
hyperparameters the GP's σ, constant mean and length scales are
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

:class:`~test_manager.search.campaign_search.CampaignVerifier` holds the
verifiers of one case (shared and separate modes, invalid runs).
"""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from enum import IntEnum
from types import MappingProxyType
import numpy as np

from . import certificate
from .case import CampaignError, CaseDefinition, check_choice, check_int, check_number
from .claims import (TABLE4_N_CONF, Check, Claim, Confidence, Evidence, ExhaustiveClaim,
                     FixedMultiplier, FixedScale, HeteroscedasticNoise, NoiseModel,
                     NoiseShapeCheck, Part, Resolution, Review, ScaleModel, Validation,
                     ValidationGate, region, share_text)
from .gp import VARIANCES, GaussianProcess, Variance, fixed_kernel, log_marginal_likelihood
from .noise import ViolationMap


class Verdict(IntEnum):
    """Outcome of Algorithm 1; values match ``CampaignStatus.msg`` VERDICT_*."""

    RUNNING = 0
    VERIFIED = 1
    FALSIFIED = 2
    INCONCLUSIVE = 3


class VerifierError(ValueError):
    """A verifier was used wrongly: a point off the grid or already observed,
    a tell without a matching ask, or any call after the verdict."""


#: With fitted hyperparameters: refit after each of the first REFIT_ALWAYS observations,
#: then when n_obs >= REFIT_GROWTH x the observations of the last fit.
REFIT_ALWAYS = 50
REFIT_GROWTH = 1.1


@dataclass(frozen=True)
class Repetitions:
    """How a stochastic case repeats the runs of a grid point (campaign key
    ``gp.repetitions``): ``initial`` runs when a point is first asked (1: the
    search decides whether a second pays), at most ``maximum`` runs of one
    point (None: the budget)."""

    initial: int = 1
    maximum: int | None = None

    def __post_init__(self) -> None:
        initial = check_int(self.initial, "repetitions.initial", minimum=1)
        object.__setattr__(self, "initial", initial)
        if self.maximum is not None:
            maximum = check_int(self.maximum, "repetitions.maximum", minimum=1)
            if maximum < initial:
                raise CampaignError("repetitions.maximum", f"must be >= repetitions.initial "
                                                           f"({initial}), got {maximum}")
            object.__setattr__(self, "maximum", maximum)

    def check_budget(self, budget: int) -> None:
        """Refuse repetitions that a search of ``budget`` runs cannot hold."""
        for name in ("initial", "maximum"):
            value = getattr(self, name)
            if value is not None and value > budget:
                raise CampaignError(f"repetitions.{name}", f"must be <= the budget "
                                                           f"({budget}), got {value}")

    def cap(self, budget: int) -> int:
        """The most runs of one point in a search of ``budget`` runs."""
        return budget if self.maximum is None else min(self.maximum, budget)


#: The noise model of a stochastic claim unless the campaign names one (the study in
#: docs/RESULTS.md, "Stochastic verdicts", chose it).
DEFAULT_NOISE = HeteroscedasticNoise


@dataclass(frozen=True)
class GPSettings:
    """Hyperparameters of Algorithm 1 (paper, Table 4; defaults are its values) and
    what its Verified claims.

    ``n_seed`` LHS seeds; ``kappa`` std of the acquisition bound (eq. 21);
    ``sigma`` prior std and ``sigma_n`` observation noise std σ_ε, both in
    robustness units [-]; ``variance`` latent | observation. The claim is
    made of parts (:mod:`test_manager.search.claims`): the ``confidence``
    (the multiplier c of eq. 20: Table 4's n_conf, or a stated δ), the
    ``scale`` model (the GP it builds: fixed, fitted or calibrated) and the
    ``checks`` before a Verified (run in the order of their rank, whatever
    the order given). A stochastic claim (a ``confidence`` that states a
    violation probability, :class:`~test_manager.search.claims.ViolationBound`)
    adds the ``noise`` model (default :data:`DEFAULT_NOISE`) and the
    ``repetitions``; it keeps the fixed scale and refuses the validation gate.
    Validation is here, as scikit-learn's estimators
    validate in ``fit``: a bad value raises
    :class:`~test_manager.search.case.CampaignError` naming its campaign key.
    """

    n_seed: int = 1
    kappa: float = 2.0
    sigma: float = 0.5
    sigma_n: float = 0.02
    variance: Variance = "latent"
    confidence: Confidence = FixedMultiplier()
    scale: ScaleModel = FixedScale()
    checks: tuple[Check, ...] = ()
    noise: NoiseModel | None = None
    repetitions: Repetitions = Repetitions()

    def __post_init__(self) -> None:
        for name, kind in (("confidence", Confidence), ("scale", ScaleModel),
                           ("repetitions", Repetitions)):
            if not isinstance(getattr(self, name), kind):
                raise CampaignError(name, f"must be a {kind.__name__}, got "
                                          f"{getattr(self, name)!r}")
        checks = tuple(self.checks)
        for check in checks:
            if not isinstance(check, Check):
                raise CampaignError("checks", f"must hold Check objects, got {check!r}")
        if len({type(check) for check in checks}) != len(checks):
            raise CampaignError("checks", f"holds a kind of check twice: {checks!r}")
        object.__setattr__(self, "checks", tuple(sorted(checks, key=lambda c: c.rank)))
        self._check_kind()
        spent = 0.0
        for part in self.spenders():
            where = part.key or type(part).__name__
            if self.confidence.delta is None:
                share = "half" if part.delta_share == 0.5 else share_text(part.delta_share)
                raise CampaignError(where, f"needs confidence.delta: {part.delta_purpose} "
                                           f"spends {share} of it")
            spent += part.delta_share
            if spent >= 1.0:
                raise CampaignError(where, "the parts spend all of δ; none is left for the grid")
        values = {
            "n_seed": check_int(self.n_seed, "n_seed", minimum=1),
            "kappa": check_number(self.kappa, "kappa", minimum=0.0),
            "sigma": check_number(self.sigma, "sigma", minimum=0.0, strict=True),
            "sigma_n": check_number(self.sigma_n, "sigma_n", minimum=0.0, strict=True),
            "variance": check_choice(self.variance, "variance", VARIANCES),
        }
        for name, value in values.items():
            object.__setattr__(self, name, value)

    @property
    def stochastic(self) -> bool:
        """The claim is about the probability of a violation in repeated runs."""
        return self.confidence.stochastic

    def _check_kind(self) -> None:
        """A stochastic claim's parts (noise model, repetitions, noise-shape check) only
        with a stochastic confidence; the deterministic ones it cannot use refused."""
        if not self.stochastic:
            if self.noise is not None:
                raise CampaignError("noise", "applies only to a stochastic claim: give "
                                             "confidence.violation_probability")
            if self.repetitions != Repetitions():
                raise CampaignError("repetitions", "apply only to a stochastic claim: give "
                                                   "confidence.violation_probability")
            if any(isinstance(check, NoiseShapeCheck) for check in self.checks):
                raise CampaignError(NoiseShapeCheck.key, "applies only to a stochastic claim: "
                                                         "give confidence.violation_probability")
            return
        if self.noise is None:
            object.__setattr__(self, "noise", DEFAULT_NOISE())
        if not isinstance(self.noise, NoiseModel):
            raise CampaignError("noise", f"must be a NoiseModel, got {self.noise!r}")
        if not isinstance(self.scale, FixedScale):
            raise CampaignError(self.scale.key or "scale",
                                "is for a deterministic case's GP; a stochastic claim models "
                                "the noise instead (gp.noise)")
        if any(isinstance(check, ValidationGate) for check in self.checks):
            raise CampaignError(ValidationGate.key, "checks a deterministic GP's leave-one-out "
                                                    "errors; a stochastic claim checks the "
                                                    "noise's shape instead (gp.noise_check)")

    def parts(self) -> tuple[Part, ...]:
        """The confidence, the scale model, the noise model (stochastic claims) and the
        checks, in the order of their rank."""
        noise = () if self.noise is None else (self.noise,)
        return tuple(sorted((self.confidence, self.scale, *noise, *self.checks),
                            key=lambda p: p.rank))

    def spenders(self) -> tuple[Part, ...]:
        """The parts that spend some of δ (besides the grid), in rank order."""
        return tuple(part for part in self.parts() if part.delta_share)

    def has(self, kind: type[Part]) -> bool:
        """Whether one of the parts is a ``kind`` (e.g. ``ValidationGate``)."""
        return any(isinstance(part, kind) for part in self.parts())

    def delta_split(self) -> tuple[tuple[str, float], ...]:
        """A stated δ split by what spends it: ("grid", δ_P) first, then each part's
        (empty without a stated δ)."""
        delta = self.confidence.delta
        if delta is None:
            return ()
        shares = [(part.delta_for, delta * part.delta_share) for part in self.spenders()]
        return (("grid", delta * self._grid_share()), *shares)

    def _grid_share(self) -> float:
        return 1.0 - sum(part.delta_share for part in self.spenders())

    def multiplier(self, n_points: int) -> float:
        """The std multiple c of eq. 20 on a grid of ``n_points`` points."""
        return self.confidence.multiplier(n_points, self._grid_share())

    def model(self, length_scales: Sequence[float], budget: int) -> GaussianProcess:
        """The scale model's GP with ``length_scales`` [parameter units], for a search of
        ``budget`` simulations."""
        return self.scale.model(length_scales, sigma=self.sigma, sigma_n=self.sigma_n,
                                variance=self.variance, delta=self.confidence.delta,
                                budget=budget)

    def resolution(self) -> Resolution:
        """The resolution of a claim: the first check's that states one (guaranteed), else
        the scale model's (measured, or none)."""
        return next((check.resolution for check in self.checks if check.resolution),
                    self.scale.resolution)

    def resolution_ratio(self) -> float:
        """The stated resolution in length scales; settings that establish none plan and
        are judged by :data:`~test_manager.search.certificate.RESOLUTION_RATIO`, as the
        fixed model."""
        ratio = self.resolution().ratio
        return certificate.RESOLUTION_RATIO if ratio is None else ratio

    def describe(self) -> str:
        """The settings in one line: n_seed, the confidence, κ, σ, σ_n, variance, and the
        other parts that have something to say."""
        others = "".join(f", {text}" for part in self.parts()
                         if part is not self.confidence and (text := part.describe()))
        return (f"n_seed {self.n_seed}, {self.confidence.describe()}, κ {self.kappa:g}, "
                f"σ {self.sigma:g}, σ_n {self.sigma_n:g}, {self.variance} variance{others}")

    def label(self) -> str:
        """The parts' labels joined by ``+`` (``delta+gate+cal+cover``): a
        configuration's name in the certificate study."""
        return "+".join(part.label for part in self.parts() if part.label)


@dataclass(frozen=True)
class Observation:
    """One observed robustness at a grid point; ``repetition`` numbers the runs of a
    point of a stochastic case (0 for a deterministic one)."""

    index: int
    point: Mapping[str, float]
    robustness: float
    repetition: int = 0


@dataclass(frozen=True)
class Exclusion:
    """A grid point removed from the search, and why."""

    index: int
    point: Mapping[str, float]
    reason: str


@dataclass(frozen=True)
class Proposal:
    """A verifier's next point and its normalised acquisition value.

    ``acquisition`` is (mean − κ·std)/σ at the point [-], the std conditioned on
    the pending points when there are any; −inf for a seed. ``hunting``: the
    run can only find a counterexample, not help the claim (a stochastic
    verifier whose unmet points all have a hopeless bound); in shared mode it
    yields to every other requirement's proposal.
    """

    index: int
    point: Mapping[str, float]
    acquisition: float
    hunting: bool = False


@dataclass(frozen=True)
class VerifierState:
    """Snapshot of one verifier (arrays are copies, on the grid's flat order).

    ``min_lcb`` is min over P of mean − n_conf·std (NaN before the first
    observation); ``decided_at`` is the number of observations when the
    verdict was reached (None while RUNNING); ``claim`` what a VERIFIED
    claims (None otherwise). A stochastic case's state has its ``violation``
    map (:class:`~test_manager.search.noise.ViolationMap`; None for a
    deterministic case), and its ``min_lcb`` is the smallest margin
    mean − c·std − z_p·(noise std bound).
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
    claim: Claim | None = None
    violation: ViolationMap | None = None

    @property
    def exhaustive(self) -> bool:
        """Every grid point was simulated (none excluded): a verdict on the grid
        that rests on observations alone. Never for a stochastic case: its runs
        are draws, however many there are."""
        return (self.violation is None and len(self.observations) == self.mean.size
                and not self.excluded)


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


class AskTell:
    """What every verifier of one case and requirement shares: its verdict, the runs
    told, the LHS seeds, the pending points and the ask/propose protocol (a
    subclass gives :meth:`_next_proposal` and :meth:`check_askable`, and keeps
    ``case``, ``requirement``, ``_verdict``, ``_detail``, ``_decided_at``,
    ``_observations``, ``_seeds``, ``_pending``, ``_proposal`` and ``_proposed``)."""

    case: CaseDefinition
    requirement: str

    @property
    def verdict(self) -> Verdict:
        """The current verdict."""
        return self._verdict

    @property
    def n_obs(self) -> int:
        """Number of observations (runs) told so far."""
        return len(self._observations)

    @property
    def seeds(self) -> tuple[dict[str, float], ...]:
        """The LHS seed points, in the order they are asked."""
        return tuple(self.case.point(int(i)) for i in self._seeds)

    @property
    def pending(self) -> tuple[dict[str, float], ...]:
        """The points asked and not yet told, in ask order (a point once per pending run)."""
        return tuple(self.case.point(i) for i in self._pending)

    def check_askable(self, index: int) -> None:
        """Raise :class:`VerifierError` saying why the grid point of flat ``index``
        cannot be asked now."""
        raise NotImplementedError

    def _next_proposal(self) -> Proposal | None:
        raise NotImplementedError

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
        askable (:meth:`check_askable`) and fit in the budget.
        """
        self._require_running("ask")
        if point is None:
            proposal = self.propose()
            if proposal is None:
                return None
            index = proposal.index
        else:
            index = self._index(point)
            self.check_askable(index)
        self._add_pending(index)
        self._proposed = False
        return self.case.point(index)

    def _add_pending(self, index: int) -> None:
        self._pending.append(index)

    def _start(self, detail: str) -> None:
        """The state before the first ask: nothing observed, proposed or decided."""
        self._observations: list[Observation] = []
        self._proposal: Proposal | None = None
        self._proposed = False  # _proposal is up to date
        self._verdict = Verdict.RUNNING
        self._detail = detail
        self._decided_at: int | None = None
        self._counterexample: Observation | None = None

    def _check_once(self, key: object, point: Callable[[], Mapping[str, float]]) -> None:
        """For a verifier that observes a point once: refuse ``key`` (the point
        ``point()``) if it is observed or excluded (the subclass's ``_check_unused``),
        pending, or the budget is filled."""
        self._check_unused(key)
        if key in self._pending:
            raise VerifierError(f"{dict(point())} is pending for {self.requirement!r}; "
                                "it cannot be asked again before it is told")
        if self.n_obs + len(self._pending) >= self.budget:
            raise VerifierError(f"the budget of {self.budget} simulations of {self.requirement!r} "
                                f"is filled by {self.n_obs} observations and "
                                f"{len(self._pending)} pending runs")

    def _check_robustness(self, point: Mapping[str, float], robustness: object) -> float:
        if isinstance(robustness, bool) or not isinstance(robustness, (int, float, np.floating)) \
                or not np.isfinite(robustness):
            raise VerifierError(f"robustness of {self.requirement!r} at {dict(point)} must be a "
                                f"finite number, got {robustness!r}")
        return float(robustness)

    def _require_running(self, action: str) -> None:
        if self._verdict is not Verdict.RUNNING:
            raise VerifierError(f"cannot {action}: the verifier of {self.requirement!r} in case "
                                f"{self.case.name!r} is decided ({self._verdict.name})")

    def _index(self, point: Mapping[str, float]) -> int:
        try:
            return self.case.index_of(point)
        except CampaignError as error:
            raise VerifierError(str(error)) from error

    def _decide(self, verdict: Verdict, detail: str) -> None:
        self._verdict = verdict
        self._detail = detail
        self._decided_at = self.n_obs
        self._pending.clear()  # cancelled: a decided verifier takes no more observations
        self._proposed = False


class Verifier(AskTell):
    """Algorithm 1 for one case and one requirement, as ask/tell.

    ``budget`` is the maximum number of observations (simulations); ``seed``
    seeds the LHS; ``settings`` the hyperparameters and the claim's parts
    (default: Table 4).
    """

    def __init__(self, case: CaseDefinition, requirement: str, *, budget: int, seed: int,
                 settings: GPSettings | None = None) -> None:
        if requirement not in case.requirements:
            raise VerifierError(f"requirement {requirement!r} is not one of case "
                                f"{case.name!r}'s requirements {list(case.requirements)}")
        if settings is not None and not isinstance(settings, GPSettings):
            raise VerifierError(f"settings must be GPSettings, got {settings!r}")
        self.case = case
        self.requirement = requirement
        self.settings = GPSettings() if settings is None else settings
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
        self._validation: Validation | None = None  # the gate's, behind a Verified
        self._held: Review | None = None  # the check that redirects the asks, while it does
        self._claim: Claim | None = None
        self._model = self._new_model()
        self._fitted_at = 0  # observations of the last hyperparameter fit
        self._posterior = self._model.grid_posterior(case.grid, capacity=self._capacity)
        self._seeds = latin_hypercube_seeds(case, self.settings.n_seed,
                                            np.random.default_rng(self.seed))
        self._observed = np.zeros(case.n_points, dtype=bool)
        self._excluded = np.zeros(case.n_points, dtype=bool)
        self._exclusions: list[Exclusion] = []
        self._pending: list[int] = []  # asked, not yet told, in ask order
        self._start("seeding")

    @property
    def gate_events(self) -> tuple[GateEvent, ...]:
        """Every Verified the validation gate withheld so far, in order."""
        return tuple(self._gate)

    def is_observed(self, index: int) -> bool:
        """Whether the grid point of flat ``index`` has an observation."""
        return bool(self._observed[index])

    def settled(self) -> np.ndarray:
        """Flat mask of the grid points observed or excluded: never asked again (a copy)."""
        return self._observed | self._excluded

    def check_askable(self, index: int) -> None:
        """Raise :class:`VerifierError` saying why the grid point of flat ``index``
        cannot be asked now (observed, excluded, pending, or the budget is filled)."""
        self._check_once(index, lambda: self.case.point(index))

    def tell(self, point: Mapping[str, float], robustness: float) -> None:
        """Record the robustness [-] observed at the grid point ``point``
        (pending or not: a point need not have been asked)."""
        self._require_running("tell")
        index = self._index(point)
        robustness = self._check_robustness(point, robustness)
        self._check_unused(index)
        observation = Observation(index, MappingProxyType(self.case.point(index)), robustness)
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
        elif self._held is not None:
            # Eq. 20 passed at the last tell and the posterior has not changed since:
            # excluding the last points a check waits for may complete the Verified.
            self._verify(self._min_lcb())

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
            validation=None if self._validation is None else self._validation.check,
            claim=self._claim)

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
        return self.settings.model(self._length_scales, self.budget)

    def _rebuild_posterior(self) -> None:
        """Refit the model to every observation and rebuild the grid posterior
        (its pending rows are rebuilt by the next proposal)."""
        self._fitted_at = self.n_obs
        self._model.fit(*self.observed())
        self._posterior = self._model.grid_posterior(self.case.grid, capacity=self._capacity)

    def _check_unused(self, index: int) -> None:
        if self._observed[index]:
            raise VerifierError(f"{self.case.point(index)} was already observed for "
                                f"{self.requirement!r}; a point is never observed twice")
        if self._excluded[index]:
            raise VerifierError(f"{self.case.point(index)} was excluded for {self.requirement!r}")

    def _available(self) -> np.ndarray:
        """Grid points neither observed nor excluded (pending ones included)."""
        return ~self.settled()

    def _seeding(self) -> bool:
        return bool(self._available()[self._seeds].any())

    def _next_proposal(self) -> Proposal | None:
        if self.n_obs + len(self._pending) >= self.budget:
            return None
        askable = self._available()
        askable[self._pending] = False
        if self._held is not None:
            askable &= self._held.ask_within
        for index in self._seeds:
            if askable[index]:
                return Proposal(int(index), MappingProxyType(self.case.point(int(index))), -np.inf)
        if not askable.any():
            return None
        mean, std, kappa = self._posterior.mean, self._posterior.std, self.settings.kappa
        if self._pending:
            self._posterior.set_pending(self.case.grid[self._pending])
            blocking = askable & (mean - self.n_conf * std <= 0.0)
            std = self._posterior.pending_std
            if blocking.any():  # explore where the claim is blocked: the most unsure point
                index = int(np.argmax(np.where(blocking, std, -np.inf)))
                return Proposal(index, MappingProxyType(self.case.point(index)),
                                float((mean[index] - kappa * std[index]) / self.settings.sigma))
        acquisition = np.where(askable, mean - kappa * std, np.inf)
        index = int(np.argmin(acquisition))
        return Proposal(index, MappingProxyType(self.case.point(index)),
                        float(acquisition[index] / self.settings.sigma))
        return Proposal(index, MappingProxyType(self.case.point(index)),
                        float(acquisition / self.settings.sigma))

    def _update_posterior(self, observation: Observation) -> None:
        if self.settings.scale.fits and (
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

    def _verify(self, min_lcb: float) -> bool:
        """After eq. 20 passed: run the checks in order; VERIFIED with its claim if
        all pass, else act on the first that holds the Verified back."""
        self._held = None
        established = []
        for check in self.settings.checks:
            review = check.review(self)
            if review.validation is not None and review.passed:
                self._validation = review.validation
            if not review.passed:
                self._hold(review)
                return False
            if review.detail:
                established.append(f", and {review.detail}")
        self._decide(Verdict.VERIFIED, f"min over the grid of mean - {self.n_conf:.3g} std "
                                       f"= {min_lcb:.4g} > 0" + "".join(established))
        self._claim = self.settings.confidence.claim(self.settings, self._evidence())
        return True

    def _hold(self, review: Review) -> None:
        """A check held the Verified back: shorten the length scales (the fitted ones
        when fitting), or redirect the asks."""
        if review.shorten is None:
            self._held = review
            return
        before = (self._model.hyperparameters_[1] if self.settings.scale.fits
                  else self._length_scales)
        after = before
        if review.shorten != 1.0:
            after = tuple(review.shorten * s for s in before)
            self._length_scales = after
            self._model = self._new_model()
            self._rebuild_posterior()
        assert review.validation is not None and review.validation.check is not None
        self._gate.append(GateEvent(self.n_obs, review.validation.check, tuple(before),
                                    tuple(after)))

    def _evidence(self) -> Evidence:
        """What the Verified rests on, for its claim: the model the verdict used."""
        validation = self._validation
        if validation is None:  # no gate: the reader still learns whether the model holds
            validation = (Validation(self.surrogate_check(), False) if self.n_obs >= 2 else
                          Validation(None, False, "not run (fewer than 2 observations)"))
        posterior = self._posterior
        return Evidence(self.case, self.requirement, self.budget, self.n_obs, self.n_conf,
                        self._model.kernel_parts(),
                        None if posterior.scale_level is None else posterior.scale, validation)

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
        self._held = None
        if not seeding and min_lcb > 0 and self._verify(min_lcb):
            return
        min_lcb = self._min_lcb()  # a check may have rebuilt the posterior
        # Only once the grid is full: the scan over observations is per tell.
        if self._observed.all() and (lowest := min(o.robustness for o in self._observations)) > 0:
            self._decide(Verdict.VERIFIED, f"every grid point observed, min robustness "
                                           f"{lowest:.4g} > 0 (exhaustive)")
            self._claim = ExhaustiveClaim(self.case.name, self.requirement, self.case.n_points,
                                          region(self.case), lowest, self.n_conf)
        elif self.n_obs >= self.budget:
            self._decide(Verdict.INCONCLUSIVE, f"budget of {self.budget} simulations used "
                                               f"(min lower bound {min_lcb:.4g})")
        elif not self._available().any():
            self._decide(Verdict.INCONCLUSIVE, f"every grid point is observed or excluded "
                                               f"(min lower bound {min_lcb:.4g})")
        else:
            self._detail = ("seeding" if seeding else "searching" if self._held is None
                            else self._held.waiting)
