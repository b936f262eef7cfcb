"""A case's verifiers fed by simulations that score all its requirements, and a campaign's cases.

:class:`CampaignVerifier` holds one :class:`Verifier` per requirement of a
case, where one simulation scores every requirement, in one of two modes:

- ``shared``: every simulation's robustness feeds the GP of every undecided
  requirement (decided ones are frozen at their verdict). The next point is
  the proposal, among the undecided requirements, with the lowest
  normalised acquisition value (mean − κ·std)/σ at its own argmin — i.e.
  the point with the lowest lower confidence bound over all undecided
  requirements, in units of the prior std; seeds come first, and ties go
  to the requirement listed first. In a stochastic case the undecided
  requirements take turns instead: the next ask is the proposal of the one
  with the fewest asks made on its proposals so far (then the lowest value),
  since there a point near one requirement's boundary can take thousands of
  repetitions, and the lowest value alone would give them all to it while
  the others, a few runs a point from their verdicts, wait. A stochastic
  requirement's hunting proposal (a run that can only find a
  counterexample, :class:`~test_manager.search.verifier.Proposal`) comes
  after every other requirement's proposal, whatever its turn or value.
  The budget counts the case's simulations, and the case is done when
  every requirement is decided.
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

A stochastic case (``settings.stochastic``: a claim about the probability of
a violation) has a :class:`~test_manager.search.stochastic.StochasticVerifier`
per requirement, and a point may be run again: every ask carries its
``repetition``, numbered 0, 1, … per grid point and run key in ask order
(so a point's run seed, drawn from the campaign seed, the run key, the point
and the repetition, is the same however many workers ask), and a tell names
the (point, repetition) it answers. The retry of an invalid run keeps its
repetition (same seed). A deterministic case's asks are all repetition 0.
:class:`CampaignSearch` runs the cases of a campaign in order: a case is
asked for only once the one before it is done (and its pending runs
cancelled). Everything is deterministic for a given seed and sequence of
asks and tells; ``test_manager.runs.schedule`` fixes that sequence for N
workers.

The Algorithm-1 verifier of one requirement is
:class:`~test_manager.search.verifier.Verifier`; this module uses only its
public interface, which the candidate search
(:class:`~test_manager.search.falsifier.Falsifier`, for cases without a
grid that fits) shares: a ``factory`` builds one of either per requirement.
Points are told apart by :meth:`CaseDefinition.key` (the flat grid index on
a grid, the values otherwise).
"""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal

from .case import CampaignError, CaseDefinition, check_choice
from .stochastic import StochasticVerifier
from .verifier import GPSettings, Observation, Verdict, Verifier, VerifierError, VerifierState

Mode = Literal["shared", "separate"]
MODES: tuple[str, ...] = ("shared", "separate")

#: ``factory(case, requirement, budget=, seed=, settings=)``: one requirement's verifier.
VerifierFactory = Callable[..., Verifier]


@dataclass(frozen=True)
class Ask:
    """One run to simulate.

    ``point`` holds the swept parameters, ``parameters`` every scenario
    parameter (swept, then fixed), in their units. ``run_key`` names the
    search the run belongs to (the case in shared mode, ``case/requirement``
    in separate mode); ``requirements`` are those whose verifiers it feeds;
    ``attempt`` is 2 for the retry of an invalid run; ``repetition`` numbers
    the runs of the point in a stochastic case (0 in a deterministic one).
    """

    case: str
    scenario: str
    run_key: str
    point: Mapping[str, float]
    parameters: Mapping[str, float]
    requirements: tuple[str, ...]
    attempt: int
    repetition: int = 0


class CampaignVerifier:
    """The verifiers of one case, fed by simulations that score all requirements.

    ``requirements`` defaults to the case's; ``budget`` counts simulations
    per case (shared) or per case × requirement (separate); ``factory``
    builds each requirement's verifier (default :class:`Verifier`). Several
    asks may be pending at once (see the module docstring).
    """

    #: Attempts at a grid point before it is excluded as invalid.
    MAX_ATTEMPTS = 2

    def __init__(self, case: CaseDefinition, *, mode: Mode = "shared", budget: int, seed: int,
                 settings: GPSettings | None = None,
                 factory: VerifierFactory = Verifier) -> None:
        self.case = case
        self.mode: Mode = check_choice(mode, "mode", MODES)  # type: ignore[assignment]
        self.settings = settings if settings is not None else GPSettings()
        self.stochastic = self.settings.stochastic
        kind = StochasticVerifier if self.stochastic else factory
        self._verifiers = {requirement: kind(case, requirement, budget=budget, seed=seed,
                                             settings=self.settings)
                           for requirement in case.requirements}
        # Outstanding asks by (point key, repetition), in ask order.
        self._pending: dict[tuple[object, int], Ask] = {}
        # Invalid runs to ask again, in order; their points stay pending in the verifiers.
        self._retries: list[Ask] = []
        self._invalid_attempts: dict[tuple[str, object, int], int] = {}
        self._repetitions: dict[tuple[str, object], int] = {}  # the next, per (run key, point)
        # Stochastic shared mode: the asks made on each requirement's proposal.
        self._turns = ({requirement: 0 for requirement in case.requirements}
                       if self.stochastic and self.mode == "shared" else {})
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
        return self._propose()[0]

    def _propose(self) -> tuple[Ask | None, str | None, tuple[str, ...]]:
        """The next ask, the requirement whose turn it is (None for a retry) and those
        whose hunting proposals yielded to it."""
        running = [v for v in self._verifiers.values() if v.verdict is Verdict.RUNNING]
        if not running:
            return None, None, ()
        if self._retries:
            retry = self._retries[0]
            return self._make_ask(retry.point, retry.run_key,
                                  tuple(r for r in retry.requirements
                                        if self._verifiers[r].verdict is Verdict.RUNNING),
                                  retry.repetition), None, ()
        yielded: tuple[str, ...] = ()
        if self.mode == "separate":
            owner, serving = running[0], [running[0]]
            proposal = owner.propose()
            run_key = f"{self.case.name}/{owner.requirement}"
        else:
            proposals = [(v.propose(), v) for v in running]
            if any(p is None for p, _ in proposals):
                return None, None, ()
            # A hunting run helps no claim: the others' first; then (stochastic) the
            # requirement with the fewest turns; then the lowest value; first of ties wins.
            proposal, owner = min(proposals, key=lambda pv: (
                pv[0].hunting, self._turns.get(pv[1].requirement, 0), pv[0].acquisition))
            serving, run_key = running, self.case.name
            if not proposal.hunting:
                yielded = tuple(v.requirement for p, v in proposals if p.hunting)
        if proposal is None:
            return None, None, ()
        return (self._make_ask(proposal.point, run_key, tuple(v.requirement for v in serving)),
                owner.requirement, yielded)

    def ask(self, point: Mapping[str, float] | None = None,
            repetition: int | None = None) -> Ask | None:
        """Ask the next run: it is pending until told. Each call asks another
        run; None when the case is done or nothing can be asked now.

        ``point`` asks that grid point instead of the proposal, for the same
        requirements (e.g. a journaled run on resume), and ``repetition``, if
        given, must be the one that run gets (the journal's, checked); a due
        retry of an invalid run cannot be replaced.
        """
        ask, owner, yielded = self._propose()
        if ask is None:
            if point is not None:
                raise VerifierError(f"case {self.case.name!r} asks nothing now; {dict(point)} "
                                    f"cannot be asked")
            return None
        if self._retries:
            if point is not None and self._index(point) != self._index(ask.point):
                raise VerifierError(f"the retry of the invalid run at {dict(ask.point)} is due in "
                                    f"case {self.case.name!r}; {dict(point)} cannot be asked")
            self._check_repetition(ask, repetition)
            self._retries.pop(0)  # its point is still pending in the verifiers
        else:
            if point is not None:
                ask = self._make_ask(point, ask.run_key, ask.requirements)
            self._check_repetition(ask, repetition)
            index = self._index(ask.point)
            for requirement in ask.requirements:  # all askable, or none asked
                self._verifiers[requirement].check_askable(index)
            for requirement in ask.requirements:
                self._verifiers[requirement].ask(ask.point)
            self._repetitions[(ask.run_key, index)] = ask.repetition + 1
            if owner in self._turns:
                self._turns[owner] += 1
                for requirement in yielded:  # no debt: it did not want the turn
                    self._turns[requirement] = max(self._turns[requirement],
                                                   self._turns[owner])
        self._pending[(self._index(ask.point), ask.repetition)] = ask
        return ask

    def _check_repetition(self, ask: Ask, repetition: int | None) -> None:
        if repetition is not None and repetition != ask.repetition:
            raise VerifierError(f"the run at {dict(ask.point)} in case {self.case.name!r} is "
                                f"repetition {ask.repetition}, not {repetition}")

    def tell(self, point: Mapping[str, float], robustness: Mapping[str, float],
             repetition: int = 0) -> None:
        """Record a valid run ``repetition`` at the pending ``point``: robustness per
        requirement [-].

        Every requirement the run was asked for must be present; others of
        the case may be (they are kept only to report contradictions), and
        requirements the case does not test are ignored: one simulation is
        scored against every requirement of the campaign. Requirements
        decided since the ask are not told.
        """
        key, ask = self._take_pending(point, repetition)
        robustness = {r: v for r, v in robustness.items() if r in self._verifiers}
        missing = [r for r in ask.requirements if r not in robustness]
        if missing:
            raise VerifierError(f"robustness for {missing} is missing from the run at {dict(point)}")
        del self._pending[key]
        self._simulations += 1
        told = []
        for requirement in ask.requirements:
            verifier = self._verifiers[requirement]
            if verifier.verdict is Verdict.RUNNING:
                if self.stochastic:
                    if verifier.is_excluded(key[0]):  # another repetition was invalid twice
                        continue
                    verifier.tell(point, robustness[requirement], repetition)
                else:
                    verifier.tell(point, robustness[requirement])
                told.append(requirement)
        self._note_contradictions(key[0], ask, robustness, told)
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
        if self.stochastic:
            raise VerifierError(f"case {self.case.name!r} is stochastic: its runs are draws "
                                f"seeded by this campaign, so another campaign's runs do not "
                                f"warm-start it")
        if self._pending or self._simulations or self._invalid_runs:
            raise VerifierError(f"case {self.case.name!r} has run already; a warm start comes "
                                "before its first run")
        index = self.case.key(point)
        told = tuple(name for name, verifier in self._verifiers.items()
                     if name in robustness and verifier.verdict is Verdict.RUNNING
                     and not verifier.is_observed(index))
        for name in told:
            self._verifiers[name].tell(point, robustness[name])
        return told

    def tell_invalid(self, point: Mapping[str, float], reason: str,
                     repetition: int = 0) -> None:
        """Record that run ``repetition`` at the pending ``point`` could not be simulated
        validly.

        The run is asked again next (the same repetition); after
        :attr:`MAX_ATTEMPTS` invalid runs it is excluded for the requirements
        the run was meant for.
        """
        pending, ask = self._take_pending(point, repetition)
        del self._pending[pending]
        key = (ask.run_key, pending[0], ask.repetition)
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

    def _index(self, point: Mapping[str, float]) -> object:
        try:
            return self.case.key(point)
        except CampaignError as error:
            raise VerifierError(str(error)) from error

    def _make_ask(self, point: Mapping[str, float], run_key: str,
                  requirements: tuple[str, ...], repetition: int | None = None) -> Ask:
        try:
            point = self.case.canonical(point)
        except CampaignError as error:
            raise VerifierError(str(error)) from error
        index = self.case.key(point)
        if repetition is None:
            repetition = self._repetitions.get((run_key, index), 0)
        return Ask(case=self.case.name, scenario=self.case.scenario, run_key=run_key,
                   point=MappingProxyType(point),
                   parameters=MappingProxyType(self.case.scenario_parameters(point)),
                   requirements=requirements,
                   attempt=self._invalid_attempts.get((run_key, index, repetition), 0) + 1,
                   repetition=repetition)

    def _take_pending(self, point: Mapping[str, float],
                      repetition: int) -> tuple[tuple[object, int], Ask]:
        if not self._pending:
            raise VerifierError(f"no run of case {self.case.name!r} is outstanding; "
                                f"ask() before telling {dict(point)}")
        key = (self._index(point), repetition)
        if key not in self._pending:
            outstanding = [(dict(a.point), a.repetition) for a in self._pending.values()]
            raise VerifierError(f"told {dict(point)} (repetition {repetition}) but the "
                                f"outstanding runs of case {self.case.name!r} are {outstanding}")
        return key, self._pending[key]

    def _drop_obsolete(self) -> None:
        """Cancel pending asks and retries that serve no undecided requirement."""
        running = {r for r, v in self._verifiers.items() if v.verdict is Verdict.RUNNING}
        self._pending = {i: a for i, a in self._pending.items() if running & set(a.requirements)}
        self._retries = [a for a in self._retries if running & set(a.requirements)]

    def _note_contradictions(self, index: object, ask: Ask, robustness: Mapping[str, float],
                             told: Sequence[str]) -> None:
        for requirement, value in robustness.items():
            if requirement not in told and value < 0 \
                    and self._verifiers[requirement].verdict is Verdict.VERIFIED:
                self._contradictions.append(
                    (requirement, Observation(index, ask.point, float(value), ask.repetition)))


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

    def ask(self, point: Mapping[str, float] | None = None,
            repetition: int | None = None) -> Ask | None:
        """Ask the next run of the first unfinished case (``point`` and ``repetition``
        instead of its proposal, see :meth:`CampaignVerifier.ask`); None when all
        cases are done or nothing can be asked until a pending run is told (see
        :attr:`done`)."""
        current = self._current()
        if current is None:
            if point is not None:
                raise VerifierError(f"the campaign is done; {dict(point)} cannot be asked")
            return None
        return current.ask(point, repetition)

    def tell(self, point: Mapping[str, float], robustness: Mapping[str, float],
             repetition: int = 0) -> None:
        """Record a valid run of a pending ask (see :meth:`CampaignVerifier.tell`)."""
        self._require_current().tell(point, robustness, repetition)

    def tell_invalid(self, point: Mapping[str, float], reason: str, repetition: int = 0) -> None:
        """Record an invalid run of a pending ask."""
        self._require_current().tell_invalid(point, reason, repetition)

    def _current(self) -> CampaignVerifier | None:
        # Only the first unfinished case has pending asks: a case is asked for
        # once the one before it is done, and a done case cancels its own.
        return next((case for case in self.cases if not case.done), None)

    def _require_current(self) -> CampaignVerifier:
        current = self._current()
        if current is None:
            raise VerifierError("the campaign is done; there is no outstanding run")
        return current
