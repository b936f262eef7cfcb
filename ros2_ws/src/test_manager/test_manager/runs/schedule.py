"""The order in which a campaign's search sees asks and results, for N workers.

With N simulations at once, results come back in any order. For a campaign
to be deterministic for a given number of workers N and seed (the same
asked points, verdicts and journal on every run, whatever the timing), the
search sees asks and results in one fixed interleaving:

- **ask k is computed once exactly the results of asks 1 … k − N have been
  told**, in ask order, and before the result of ask k − N + 1 is. So at
  most N asks are outstanding (asked, not yet told), and every ask is
  computed from the same state of the search whatever the timing;
- a result that arrives early is held until every earlier ask is resolved;
- when the search asks nothing (it waits for pending runs, see
  :mod:`test_manager.search.verifier`), the next result in ask order is
  told and it is asked again;
- an outstanding ask that the search drops because its search was decided
  meanwhile (e.g. its case is done) is **cancelled**: it is resolved at once
  and never told, whether or not its simulation has finished, so what is
  journaled about it does not depend on the timing either.

N = 1 is the sequential loop of Algorithm 1: ask, tell, ask, tell.

:class:`AskSchedule` keeps only this bookkeeping; the session journals each
slot when it is resolved, before its result is told (so a crash loses no
told result). :meth:`AskSchedule.replay` feeds a journal back through the
same schedule on resume: each journaled run is asked as it was journaled,
whatever the search proposes now. A differing proposal (floating-point
differences on another BLAS or CPU can move an argmin) is reported as a
:class:`~test_manager.runs.journal.ProposalMismatchWarning` naming both
points; a journal that cannot be this campaign's with this N (a point off
the grid or observed twice, another case or requirement than the search
asks, another repetition of its point than the search numbers it, a
cancelled run the search still wants, runs after the end) raises
:class:`~test_manager.runs.journal.JournalMismatchError`.
"""
from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

from ..search.campaign_search import Ask, CampaignSearch
from ..search.case import check_int
from ..search.verifier import VerifierError
from .journal import JournalMismatchError, ProposalMismatchWarning, RunRecord


@dataclass(frozen=True)
class Outcome:
    """A finished run as the search is told it: robustness per requirement [-]
    when ``valid``, else the ``reason`` it is invalid."""

    valid: bool
    robustness: Mapping[str, float] = field(default_factory=dict)
    reason: str = ""


@dataclass
class Slot:
    """One ask, at ``position`` (1-based) in ask order, and what became of it."""

    position: int
    ask: Ask
    outcome: Outcome | None = None
    #: Position of the ask whose result decided this ask's search, once cancelled.
    cancelled_by: int | None = None

    @property
    def cancelled(self) -> bool:
        return self.cancelled_by is not None


#: ``choose(position, proposal)``: the point to ask at ``position`` instead of
#: the search's ``proposal``, or None for the proposal.
Chooser = Callable[[int, Ask], Mapping[str, float] | None]


class AskSchedule:
    """The deterministic interleaving of asks and results (module docstring).

    Use: :meth:`fill`, then for every finished run :meth:`report` its
    outcome, and while :meth:`next_ready` gives a slot, journal it and
    :meth:`resolve` it.
    """

    def __init__(self, search: CampaignSearch, workers: int) -> None:
        self.search = search
        self.workers = check_int(workers, "workers", minimum=1)
        self.slots: list[Slot] = []
        self.resolved = 0  # slots[:resolved] are resolved, in ask order

    @property
    def outstanding(self) -> tuple[Slot, ...]:
        """The asks not yet resolved, in ask order (at most N)."""
        return tuple(self.slots[self.resolved:])

    @property
    def done(self) -> bool:
        """True when the search is done and every ask is resolved."""
        return self.search.done and self.resolved == len(self.slots)

    def fill(self, choose: Chooser | None = None) -> list[Slot]:
        """Ask while fewer than N asks are outstanding and the search asks; the new slots."""
        new = []
        while len(self.slots) - self.resolved < self.workers:
            position = len(self.slots) + 1
            point = None
            if choose is not None:
                proposal = self.search.propose()
                if proposal is None:
                    break
                point = choose(position, proposal)
            ask = self.search.ask(point)
            if ask is None:
                break
            self.slots.append(Slot(position, ask))
            new.append(self.slots[-1])
        return new

    def slot(self, position: int) -> Slot:
        """The slot of the ask at ``position`` (1-based)."""
        if not 1 <= position <= len(self.slots):
            raise IndexError(f"no ask at position {position}; {len(self.slots)} asked so far")
        return self.slots[position - 1]

    def report(self, position: int, outcome: Outcome) -> bool:
        """Hold the ``outcome`` of the run asked at ``position`` until its turn.

        Returns False (and drops it) when that ask was cancelled.
        """
        slot = self.slot(position)
        if slot.cancelled:
            return False
        if position <= self.resolved or slot.outcome is not None:
            raise ValueError(f"the run asked at position {position} already has its outcome")
        slot.outcome = outcome
        return True

    def next_ready(self) -> Slot | None:
        """The first unresolved slot, if it can be resolved now (its outcome is in,
        or it is cancelled)."""
        if self.resolved == len(self.slots):
            return None
        slot = self.slots[self.resolved]
        return slot if slot.cancelled or slot.outcome is not None else None

    def resolve(self, choose: Chooser | None = None) -> Slot:
        """Resolve the first slot: tell its outcome (unless it is cancelled),
        cancel the outstanding asks the search dropped, and :meth:`fill`."""
        slot = self.next_ready()
        if slot is None:
            raise ValueError("the first outstanding ask has no outcome yet")
        if not slot.cancelled:
            assert slot.outcome is not None
            if slot.outcome.valid:
                self.search.tell(slot.ask.point, slot.outcome.robustness, slot.ask.repetition)
            else:
                self.search.tell_invalid(slot.ask.point, slot.outcome.reason,
                                         slot.ask.repetition)
        self.resolved += 1
        pending = self.search.pending
        for other in self.slots[self.resolved:]:
            if not other.cancelled and not any(other.ask is ask for ask in pending):
                other.cancelled_by = slot.position
        self.fill(choose)
        return slot

    def replay(self, records: Sequence[RunRecord]) -> list[tuple[RunRecord, Slot]]:
        """Feed journaled runs, in journal (= ask) order, through this fresh schedule.

        Each record is asked as journaled and told (valid, invalid) or
        checked to be cancelled here too; returns (record, slot) pairs.
        Leaves the schedule filled for what comes after the journal.
        """
        if self.slots:
            raise ValueError("replay needs a fresh schedule")
        current = [0]  # the record being asked or told, for errors
        mismatches: list[str] = []  # warned once the journaled point is asked

        def choose(position: int, proposal: Ask) -> Mapping[str, float] | None:
            current[0] = position
            if position > len(records):
                return None
            record = records[position - 1]
            where = f"journal record {position} (run {record.run_id!r})"
            if (record.case, record.run_key) != (proposal.case, proposal.run_key):
                raise JournalMismatchError(
                    f"{where} is case {record.case!r}, run {record.run_key!r}, but the search "
                    f"asks case {proposal.case!r}, run {proposal.run_key!r} there; the journal "
                    f"does not belong to this campaign with {self.workers} worker(s)")
            if dict(record.parameters) != dict(proposal.point):
                mismatches.append(
                    f"{where} is at {dict(record.parameters)}, but the search proposes "
                    f"{dict(proposal.point)} there now (floating-point differences, e.g. another "
                    f"BLAS or CPU, can move an argmin); the journaled run is told as it was")
            return MappingProxyType(dict(record.parameters))

        def warn() -> None:
            for message in mismatches:
                warnings.warn(ProposalMismatchWarning(message), stacklevel=3)
            mismatches.clear()

        replayed = []
        try:
            self.fill(choose)
            warn()
            for position, record in enumerate(records, start=1):
                where = f"journal record {position} (run {record.run_id!r})"
                if position > len(self.slots):
                    state = "finished" if self.search.done else "asks nothing more yet"
                    raise JournalMismatchError(
                        f"{where} comes after the campaign {state} at that point; the journal "
                        f"does not belong to this campaign/code version with "
                        f"{self.workers} worker(s)")
                slot = self.slots[position - 1]
                current[0] = position
                if record.repetition is not None and record.repetition != slot.ask.repetition:
                    raise JournalMismatchError(
                        f"{where} is repetition {record.repetition} of its point, but here "
                        f"that run is repetition {slot.ask.repetition}; the journal does not "
                        f"belong to this campaign/code version with {self.workers} worker(s)")
                if (record.status == "cancelled") != slot.cancelled:
                    raise JournalMismatchError(
                        f"{where} is {record.status}, but here that run is "
                        f"{'cancelled' if slot.cancelled else 'still wanted'}; the journal does "
                        f"not belong to this campaign/code version with {self.workers} worker(s)")
                if not slot.cancelled:
                    self.report(position, Outcome(record.status == "valid", record.robustness,
                                                  record.reason))
                self.resolve(choose)
                warn()
                replayed.append((record, slot))
        except VerifierError as error:
            record = records[current[0] - 1]
            raise JournalMismatchError(
                f"journal record {current[0]} (run {record.run_id!r}) cannot be replayed: "
                f"{error}; the journal is inconsistent") from error
        return replayed


def replay(search: CampaignSearch, records: Sequence[RunRecord], *,
           workers: int = 1) -> list[tuple[RunRecord, Slot]]:
    """Feed journaled runs back into a fresh ``search`` through an
    :class:`AskSchedule` of ``workers`` (see :meth:`AskSchedule.replay`)."""
    return AskSchedule(search, workers).replay(records)


__all__ = ["AskSchedule", "Chooser", "Outcome", "Slot", "replay"]
