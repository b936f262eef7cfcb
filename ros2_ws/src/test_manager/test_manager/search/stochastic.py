"""Algorithm 1 for a stochastic case: repeated runs, a model of the noise, a (p, δ) claim.

:class:`StochasticVerifier` is the ask/tell verifier of one requirement of a
stochastic case (random perception or disturbances: every run of a grid point
gives another robustness). It has the public interface of
:class:`~test_manager.search.verifier.Verifier`, with these differences:

- A grid point may be asked again: each run of it is a *repetition*,
  numbered 0, 1, … by the caller (the run seed is drawn from the campaign
  seed, the run key, the point and the repetition), and ``tell`` takes the
  repetition so that no (point, repetition) is ever told twice. A point has
  at most ``repetitions.maximum`` runs; when first asked it is asked
  ``repetitions.initial`` times in a row.
- The model (:mod:`test_manager.search.noise`): the mean robustness f is a
  GP over the grid, fed by each point's mean run with the noise variance of
  its runs, and the noise g(x) is bounded by the noise model of the settings
  (homoscedastic or heteroscedastic).
- The next run (eq. 21 with the noise): seeds first (LHS, as
  :class:`~test_manager.search.verifier.Verifier`), then the argmin over the
  askable grid points, observed ones included, of

      (mean − κ·std − z_p·√g_κ) / σ

  with z_p = Φ⁻¹(1 − p), std conditioned on the pending runs too (GP-BUCB)
  and g_κ the noise at the acquisition's optimism κ (its upper bound at
  that level, capped at σ²: no more than the mean's own prior spread), among
  the points whose bound below is not met yet (all askable points once every
  bound is met and a check holds the Verified back). This is the smallest
  plausible margin of the claim: the next run goes where the bound could
  fail, so repetitions go to the worst points and to the points near the
  boundary, a point whose bound is met gets no more runs, and a point far
  from the boundary keeps its one run. (Without that restriction the argmin
  would settle on the worst point for good: its margin there only tightens
  towards the true one with more runs, and stays the smallest.)
  A *hopeless* point, where even the optimistic mean + κ·std with the
  estimated noise gives a violation probability above p, will not meet its
  bound; runs there can only find a counterexample. The argmin leaves such
  points out while another unmet point is left, and then hunts among them
  (``Proposal.hunting``, which in shared mode yields to the other
  requirements' proposals): the claim's map first, the hunt after.
- VERIFIED (p, δ) when the seeds are done and, at every grid point,

      mean − c·std ≥ z_p·√g_U

  (c = Φ⁻¹(1 − δ_f/|P|) for the share δ_f of δ left to the mean, g_U the
  noise model's bound at its share), i.e. the upper bound of the violation
  probability Φ(−(mean − c·std)/√g_U) is ≤ p everywhere, and the checks of
  the settings pass (the noise-shape check, the covered resolution). The
  claim is a :class:`~test_manager.search.claims.ViolationClaim`.
- FALSIFIED at the first run with robustness < 0: a real counterexample,
  replayable from its seed. The state gives the violation probability at its
  point (:class:`~test_manager.search.noise.PointEstimate`: the runs there
  and their Clopper–Pearson interval, and the model's estimate).
- INCONCLUSIVE when the budget is used (the detail names the points where
  the bound is not met, the worst first) or when nothing can be asked any
  more (every point excluded or at its maximum runs).

No exhaustive Verified: runs of every grid point are draws, not the truth.
Invalid runs and exclusions are as in the deterministic verifier (the caller,
``campaign_search``, retries an invalid run once with the same repetition and
then excludes the point). The model is refitted from the replicate summaries
after every run: O(m³ + m²·|P|) for m grid points with a run, independent of
the number of runs.
"""
from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from . import noise
from .case import CaseDefinition, check_int
from .claims import (NOISE_SHAPE_INFORMATION, NOISE_SHAPE_LEVEL, Claim, NoiseShape, Review,
                     StochasticEvidence)
from .verifier import (AskTell, Exclusion, GPSettings, Observation, Proposal, Verdict,
                       VerifierError, VerifierState, latin_hypercube_seeds)

#: Confidence of the Clopper–Pearson interval at a counterexample's point.
COUNTEREXAMPLE_CONFIDENCE = 0.95
#: Points named in an INCONCLUSIVE verdict's detail, the worst first.
UNMET_LISTED = 5
#: How a verdict's detail starts the part that says which check withheld a
#: Verified whose bound is met everywhere (the report quotes that part).
MET_EVERYWHERE = "the bound is met at every grid point, but "


class StochasticVerifier(AskTell):
    """Algorithm 1 with repeated runs for one requirement of a stochastic case (see the
    module docstring). ``budget`` counts runs; ``seed`` seeds the LHS;
    ``settings`` must state a violation probability (``settings.stochastic``)."""

    def __init__(self, case: CaseDefinition, requirement: str, *, budget: int, seed: int,
                 settings: GPSettings) -> None:
        if requirement not in case.requirements:
            raise VerifierError(f"requirement {requirement!r} is not one of case "
                                f"{case.name!r}'s requirements {list(case.requirements)}")
        if not isinstance(settings, GPSettings) or not settings.stochastic:
            raise VerifierError(f"a stochastic verifier needs GPSettings with a violation "
                                f"probability (confidence.violation_probability), got "
                                f"{settings!r}")
        self.case = case
        self.requirement = requirement
        self.settings = settings
        self.budget = check_int(budget, "budget", minimum=1)
        self.seed = check_int(seed, "seed", minimum=0)
        settings.repetitions.check_budget(self.budget)
        if settings.n_seed > min(self.budget, case.n_points):
            raise VerifierError(f"n_seed {settings.n_seed} must be <= the budget "
                                f"({self.budget}) and the {case.n_points} grid points")
        self.n_conf = settings.multiplier(case.n_points)
        confidence: Any = settings.confidence  # a ViolationBound: settings.stochastic
        self.margin = confidence.margin
        self.violation_probability = confidence.violation_probability
        self.delta = confidence.delta
        self._cap = settings.repetitions.cap(self.budget)
        self._covariance = noise.mean_covariance(settings.sigma, case.length_scales, case.grid)
        self._noise_covariance = settings.noise.covariance(case)  # type: ignore[union-attr]
        self._runs = noise.ReplicateStats(case.n_points)
        self._seeds = latin_hypercube_seeds(case, settings.n_seed,
                                            np.random.default_rng(self.seed))
        self._excluded = np.zeros(case.n_points, dtype=bool)
        self._pending: list[int] = []  # asked, not told, in ask order (a point may repeat)
        self._pending_count = np.zeros(case.n_points, dtype=np.int64)
        self._observations: list[Observation] = []
        self._told: set[tuple[int, int]] = set()
        self._by_point: dict[int, list[float]] = {}  # every point's runs, in tell order
        self._tail_cache: dict[int, tuple[int, noise.TailTerms | None]] = {}
        self._exclusions: list[Exclusion] = []
        self._proposal: Proposal | None = None
        self._proposed = False
        self._held: Review | None = None
        self._verdict = Verdict.RUNNING
        self._detail = "seeding"
        self._decided_at: int | None = None
        self._counterexample: Observation | None = None
        self._claim: Claim | None = None
        self._shape: NoiseShape | None = None
        self._shape_rejected: NoiseShape | None = None
        self._refit()

    # --- the public interface of Verifier ------------------------------------------------

    @property
    def gate_events(self) -> tuple[()]:
        """No validation gate acts on a stochastic case."""
        return ()

    def is_observed(self, index: int) -> bool:
        """Whether the grid point of flat ``index`` has a run."""
        return bool(self._runs.count[index] > 0)

    def is_excluded(self, index: int) -> bool:
        """Whether the grid point of flat ``index`` is excluded."""
        return bool(self._excluded[index])

    def runs_at(self, index: int) -> int:
        """Runs told at the grid point of flat ``index``."""
        return int(self._runs.count[index])

    def settled(self) -> np.ndarray:
        """Flat mask of the grid points with a run, or excluded (a copy)."""
        return (self._runs.count > 0) | self._excluded

    def check_askable(self, index: int) -> None:
        """Raise :class:`VerifierError` saying why the grid point of flat ``index``
        cannot be asked now (excluded, at its maximum runs, or the budget is filled)."""
        if self._excluded[index]:
            raise VerifierError(f"{self.case.point(index)} was excluded for {self.requirement!r}")
        if self._runs.count[index] + self._pending_count[index] >= self._cap:
            raise VerifierError(f"{self.case.point(index)} has its maximum of {self._cap} runs "
                                f"(told or pending) for {self.requirement!r}")
        if self.n_obs + len(self._pending) >= self.budget:
            raise VerifierError(f"the budget of {self.budget} runs of {self.requirement!r} is "
                                f"filled by {self.n_obs} runs and {len(self._pending)} pending")

    def _add_pending(self, index: int) -> None:
        self._pending.append(index)
        self._pending_count[index] += 1

    def tell(self, point: Mapping[str, float], robustness: float, repetition: int = 0) -> None:
        """Record the robustness [-] of run ``repetition`` of the grid point ``point``
        (pending or not)."""
        self._require_running("tell")
        index = self._index(point)
        robustness = self._check_robustness(point, robustness)
        if isinstance(repetition, bool) or not isinstance(repetition, (int, np.integer)) \
                or repetition < 0:
            raise VerifierError(f"repetition must be an integer >= 0, got {repetition!r}")
        if (index, int(repetition)) in self._told:
            raise VerifierError(f"repetition {repetition} of {self.case.point(index)} was already "
                                f"told for {self.requirement!r}; a run is never told twice")
        if self._excluded[index]:
            raise VerifierError(f"{self.case.point(index)} was excluded for {self.requirement!r}")
        observation = Observation(index, MappingProxyType(self.case.point(index)), robustness,
                                  int(repetition))
        self._observations.append(observation)
        self._told.add((index, int(repetition)))
        self._runs.add(index, robustness)
        self._by_point.setdefault(index, []).append(robustness)
        if index in self._pending:
            self._pending.remove(index)
            self._pending_count[index] -= 1
        self._proposed = False
        self._refit()
        self._update_verdict(observation)

    def exclude(self, point: Mapping[str, float], reason: str) -> None:
        """Remove a grid point that cannot be simulated validly; it is never asked
        again (its runs so far stay)."""
        self._require_running("exclude")
        index = self._index(point)
        if self._excluded[index]:
            raise VerifierError(f"{self.case.point(index)} is already excluded for "
                                f"{self.requirement!r}")
        self._excluded[index] = True
        self._exclusions.append(Exclusion(index, MappingProxyType(self.case.point(index)), reason))
        while index in self._pending:
            self._pending.remove(index)
        self._pending_count[index] = 0
        self._proposed = False
        if not self._askable().any() and not self._pending:
            self._decide(Verdict.INCONCLUSIVE, "every grid point is excluded or has its maximum "
                                               "runs")

    @property
    def state(self) -> VerifierState:
        """A snapshot of the verdict, the model on the grid and the runs."""
        posterior = self._posterior
        return VerifierState(
            case=self.case.name, requirement=self.requirement, verdict=self._verdict,
            detail=self._detail, n_obs=self.n_obs, budget=self.budget,
            decided_at=self._decided_at, min_lcb=self._min_margin(),
            min_observed=min(self._observations, key=lambda o: o.robustness, default=None),
            counterexample=self._counterexample, mean=posterior.mean.copy(),
            std=posterior.std.copy(), observations=tuple(self._observations),
            excluded=tuple(self._exclusions), n_conf=self.n_conf,
            length_scales=tuple(self.case.length_scales), claim=self._claim,
            violation=self.violation_map())

    def observed(self) -> tuple[np.ndarray, np.ndarray]:
        """Every run's grid point (n_runs, k) [units] and robustness (n_runs,) [-]."""
        indices = np.array([o.index for o in self._observations], dtype=np.int64)
        return (self.case.grid[indices].copy(),
                np.array([o.robustness for o in self._observations]))

    # --- the stochastic model ---------------------------------------------------------------

    def violation_map(self) -> noise.ViolationMap:
        """The violation probability on the grid: estimate, upper bound, runs, noise."""
        estimate = noise.violation_probability(self._posterior.mean, self._noise.estimate)
        counterexample = None
        if self._counterexample is not None:
            index = self._counterexample.index
            runs = self._by_point[index]
            violations = sum(value < 0 for value in runs)
            counterexample = noise.PointEstimate(
                index, violations, len(runs),
                noise.clopper_pearson(violations, len(runs), COUNTEREXAMPLE_CONFIDENCE),
                COUNTEREXAMPLE_CONFIDENCE, float(estimate[index]), float(self._bound()[index]))
        return noise.ViolationMap(self.violation_probability, self.delta, self.margin,
                                  estimate, self._bound(), self._runs.count.copy(),
                                  np.sqrt(self._noise.estimate), np.sqrt(self._noise.upper),
                                  counterexample)

    def noise_shape(self) -> NoiseShape:
        """The lower-tail test of the runs of every grid point with 3 or more runs that
        differ (:class:`~test_manager.search.claims.NoiseShape`,
        :func:`~test_manager.search.noise.tail_test`; runs all equal, a robustness
        clipped at its end, have no spread to test). Every point's bound rests on
        the Gaussian model (its g_U too), so none is left out. A rejection is
        kept: once the runs refute a Gaussian lower tail, this returns that
        rejection for good."""
        if self._shape_rejected is not None:
            return self._shape_rejected
        result = noise.tail_test([self._tail_terms(index) for index in self._by_point])
        if result is None or result.information < NOISE_SHAPE_INFORMATION:
            n, information = (0, 0.0) if result is None else (result.contrasts,
                                                              result.information)
            return NoiseShape(n, information, None, None, None, NOISE_SHAPE_LEVEL,
                              f"not run yet: information {information:.0f} of the "
                              f"{NOISE_SHAPE_INFORMATION:.0f} it needs (Σ (n_i − 1)² over the "
                              f"points of 3 or more runs)")
        shape = NoiseShape(result.contrasts, result.information, result.z, result.p_value,
                           result.asymmetry_z, NOISE_SHAPE_LEVEL)
        if shape.rejected:
            self._shape_rejected = shape
        return shape

    def _tail_terms(self, index: int) -> noise.TailTerms | None:
        """The point's part of the tail test, computed once per run count."""
        values = self._by_point[index]
        cached = self._tail_cache.get(index)
        if cached is None or cached[0] != len(values):
            cached = (len(values), noise.tail_terms(np.array(values)))
            self._tail_cache[index] = cached
        return cached[1]

    def _refit(self) -> None:
        settings = self.settings
        self._noise, self._noise_acquisition = settings.noise.fit(  # type: ignore[union-attr]
            self._runs, self.case, floor=settings.sigma_n, delta=settings.confidence.delta,
            budget=self.budget, kappa=settings.kappa, covariance=self._noise_covariance)
        self._posterior, _ = noise.mean_posterior(self._covariance, self._runs, self._noise.upper)
        self._bound_cache = noise.violation_upper_bound(self._lower(), self._noise.upper)

    def _lower(self) -> np.ndarray:
        return self._posterior.mean - self.n_conf * self._posterior.std

    def _bound(self) -> np.ndarray:
        """The upper bound of the violation probability at every grid point (of the
        last fit)."""
        return self._bound_cache

    def _min_margin(self) -> float:
        if not self._observations:
            return float("nan")
        return float(np.min(self._lower() - self.margin * np.sqrt(self._noise.upper)))

    # --- asks ---------------------------------------------------------------------------------

    def _askable(self) -> np.ndarray:
        return ~self._excluded & (self._runs.count + self._pending_count < self._cap)

    def _next_proposal(self) -> Proposal | None:
        if self.n_obs + len(self._pending) >= self.budget:
            return None
        askable = self._askable()
        if self._held is not None and self._held.ask_within is not None:
            askable &= self._held.ask_within
        asked = self._runs.count + self._pending_count
        for index in self._seeds:
            if askable[index] and asked[index] == 0:
                return self._proposal_at(int(index), -np.inf)
        initial = self.settings.repetitions.initial
        started = np.flatnonzero(askable & (asked > 0) & (asked < initial))
        if started.size:
            return self._proposal_at(int(started[0]), -np.inf)
        if not askable.any():
            return None
        std = self._posterior.std
        if self._pending:
            _, std = noise.mean_posterior(self._covariance, self._runs, self._noise.upper,
                                          pending=self._pending_count)
        unmet = askable & (self._bound() > self.violation_probability)
        hunting = False
        if unmet.any():  # a point whose bound is met needs no run for the claim
            reachable = unmet & ~self._hopeless()
            hunting = not reachable.any()  # hunt at a hopeless point once the others are met
            askable = unmet if hunting else reachable
        sigma = self.settings.sigma
        spread = np.sqrt(np.minimum(self._noise_acquisition.upper, sigma**2))
        acquisition = (self._posterior.mean - self.settings.kappa * std
                       - self.margin * spread) / sigma
        acquisition[~askable] = np.inf
        index = int(np.argmin(acquisition))
        return self._proposal_at(index, float(acquisition[index]), hunting)

    def _hopeless(self) -> np.ndarray:
        """The grid points where even an optimistic mean, mean + κ·std (of the told
        runs), with the estimated noise violates with probability above p: their
        bound will not be met, and a run there can only find a counterexample."""
        optimistic = self._posterior.mean + self.settings.kappa * self._posterior.std
        return optimistic < self.margin * np.sqrt(self._noise.estimate)

    def _proposal_at(self, index: int, acquisition: float, hunting: bool = False) -> Proposal:
        return Proposal(index, MappingProxyType(self.case.point(index)), acquisition, hunting)

    # --- verdicts -----------------------------------------------------------------------------

    def _update_verdict(self, observation: Observation) -> None:
        if observation.robustness < 0:
            self._counterexample = observation
            self._decide(Verdict.FALSIFIED, f"observed robustness {observation.robustness:.4g} < 0 "
                                            f"at {dict(observation.point)} (repetition "
                                            f"{observation.repetition})")
            return
        seeding = bool(np.any((self._runs.count[self._seeds] == 0)
                              & ~self._excluded[self._seeds]))
        self._held = None
        bound = self._bound()
        if not seeding and float(bound.max()) <= self.violation_probability \
                and self._verify(bound):
            return
        if self.n_obs >= self.budget:
            self._decide(Verdict.INCONCLUSIVE, f"budget of {self.budget} runs used; "
                                               + self._unmet_words())
        elif not self._askable().any() and not self._pending:
            self._decide(Verdict.INCONCLUSIVE, "every grid point is excluded or has its maximum "
                                               "runs; " + self._unmet_words())
        else:
            self._detail = ("seeding" if seeding else "searching" if self._held is None
                            else self._held.waiting)

    def _unmet_words(self) -> str:
        unmet = self.violation_map().unmet
        if not unmet.size:
            return MET_EVERYWHERE + self._detail
        bound = self._bound()
        listed = ", ".join(f"{self.case.point(int(i))} ({bound[i]:.2g})"
                           for i in unmet[:UNMET_LISTED])
        more = f" and {unmet.size - UNMET_LISTED} more" if unmet.size > UNMET_LISTED else ""
        return (f"the bound of the violation probability exceeds p = "
                f"{self.violation_probability:g} at {unmet.size} of {self.case.n_points} grid "
                f"points: {listed}{more}")

    def _verify(self, bound: np.ndarray) -> bool:
        established = []
        for check in self.settings.checks:
            review = check.review(self)
            if not review.passed:
                self._held = review
                return False
            if review.detail:
                established.append(f", and {review.detail}")
        self._shape = self.noise_shape()
        self._decide(Verdict.VERIFIED, f"the violation probability's upper bound is at most "
                                       f"{bound.max():.3g} <= p = {self.violation_probability:g} "
                                       f"at every grid point" + "".join(established))
        confidence: Any = self.settings.confidence
        self._claim = confidence.claim(self.settings, self._evidence(bound))
        return True

    def _evidence(self, bound: np.ndarray) -> StochasticEvidence:
        estimate = np.sqrt(self._noise.estimate)
        shape = self._shape if self._shape is not None and self._shape.n else None
        return StochasticEvidence(
            self.case, self.requirement, self.budget, self.n_obs,
            int(np.count_nonzero(self._runs.count)), self.n_conf, self.margin,
            self._kernel_parts(), (float(estimate.min()), float(estimate.max())),
            float(np.sqrt(self._noise.upper).max()), float(bound.max()), shape)

    def _kernel_parts(self) -> tuple[float, tuple[float, ...], float]:
        sigma = self.settings.sigma
        return sigma, tuple(float(s) for s in self.case.length_scales), sigma

    def _decide(self, verdict: Verdict, detail: str) -> None:
        super()._decide(verdict, detail)
        self._pending_count[:] = 0
