"""Batch efficiency: what N simulations at once cost the verifier, on a ground truth.

A campaign with N workers runs the pending-aware verifier
(:mod:`test_manager.search.verifier`) through the deterministic interleaving
of :class:`~test_manager.runs.schedule.AskSchedule` (ask k is computed once
exactly the results of asks 1 … k − N have been told). Here the same
verifier and schedule run on a ground truth instead of a simulator, with
every simulation taking one unit of wall-clock time (a **round**: one
simulation time per worker). Equal durations make results arrive in ask
order, so no result is ever held; a run starts when it is asked (the
schedule keeps at most N outstanding, so a worker is always free).

Per search (one case × requirement, separate protocol, one seed):

- ``simulations``: runs started before the verdict, including those still
  running when it is reached (they are cancelled, but their workers were
  busy); a run asked at the very moment of the verdict is cancelled before
  it uses a worker and does not count;
- ``told``: results the verifier saw;
- ``rounds``: the time of the verdict (the end of the run that decided it).

N = 1 is Algorithm 1 itself: simulations = told = rounds.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..runs.schedule import AskSchedule, Outcome
from ..search.verifier import CampaignSearch, CampaignVerifier, GPSettings, Verdict
from . import study
from .ground_truth import GroundTruth


@dataclass(frozen=True)
class BatchRun:
    """One search with ``workers`` simulations at once (module docstring)."""

    workers: int
    seed: int
    verdict: Verdict
    simulations: int
    told: int
    rounds: int
    counterexample: int | None


def run_batch(truth: GroundTruth, requirement: str, *, workers: int, settings: GPSettings,
              seed: int, budget: int) -> BatchRun:
    """The verifier on ``requirement`` of ``truth`` with ``workers`` simulations at once."""
    if requirement not in truth.requirements:
        raise study.StudyError(f"requirement {requirement!r} is not in the ground truth's "
                               f"{list(truth.requirements)}")
    case = dataclasses.replace(truth.case, requirements=(requirement,))
    verifier = CampaignVerifier(case, mode="separate", budget=budget, seed=seed,
                                settings=settings)
    schedule = AskSchedule(CampaignSearch([verifier]), workers)
    single = verifier.verifiers[requirement]
    started: dict[int, int] = {}  # ask position -> start time [rounds]
    now = 0

    def start(slots) -> None:
        for slot in slots:
            started[slot.position] = now

    start(schedule.fill())
    told = 0
    while single.verdict is Verdict.RUNNING:
        slot = schedule.slots[schedule.resolved]
        if not slot.cancelled:
            now = max(now, started[slot.position] + 1)
            index = case.index_of(slot.ask.point)
            schedule.report(slot.position, Outcome(True, {requirement: float(
                truth.values(requirement)[index])}) if truth.valid[index]
                else Outcome(False, reason="invalid in the ground truth"))
            told += 1
        before = len(schedule.slots)
        schedule.resolve()
        start(schedule.slots[before:])
    state = single.state
    simulations = sum(time < now for time in started.values())
    return BatchRun(workers, seed, state.verdict, simulations, told, now,
                    None if state.counterexample is None else state.counterexample.index)


@dataclass(frozen=True)
class BatchPair:
    """Every seed's search of one case × requirement at every N (``runs[N]`` in seed order)."""

    case: str
    requirement: str
    n_points: int
    runs: Mapping[int, tuple[BatchRun, ...]]

    def mismatches(self, workers: int) -> int:
        """Seeds whose verdict at ``workers`` differs from N = 1's."""
        return sum(a.verdict is not b.verdict for a, b in zip(self.runs[1], self.runs[workers]))


def study_pair(truth: GroundTruth, requirement: str, workers: Sequence[int],
               config: study.StudySettings) -> BatchPair:
    """:func:`run_batch` for every N in ``workers`` (1 is always included) and seed."""
    counts = sorted({1, *workers})
    if counts[0] < 1:
        raise study.StudyError(f"worker counts must be >= 1, got {list(workers)}")
    runs = {n: tuple(run_batch(truth, requirement, workers=n, settings=config.settings,
                               seed=seed, budget=config.budget) for seed in config.seeds)
            for n in counts}
    return BatchPair(truth.case.name, requirement, truth.case.n_points, runs)


def _verdicts(runs: Sequence[BatchRun]) -> str:
    names = [r.verdict.name for r in runs]
    return ", ".join(f"{name} {names.count(name)}" for name in sorted(set(names)))


def table(pairs: Sequence[BatchPair]) -> str:
    """Per pair: N = 1's verdicts and simulations, then per N > 1 the median extra
    simulations and the median rounds (with the speed-up over N = 1), and how many
    seeds' verdicts differ from N = 1's."""
    counts = sorted(next(iter(pairs)).runs) if pairs else [1]
    header = ["case", "requirement", "verdicts (N = 1)", "N = 1: sims = rounds, median [range]"]
    for n in counts[1:]:
        header += [f"N = {n}: extra sims", f"N = {n}: rounds (speed-up)"]
    header += ["verdicts ≠ N = 1"]
    rows = []
    for pair in pairs:
        base = np.array([r.simulations for r in pair.runs[1]])
        row = [pair.case, pair.requirement, _verdicts(pair.runs[1]),
               f"{np.median(base):g} [{base.min()}–{base.max()}]"]
        for n in counts[1:]:
            sims = np.array([r.simulations for r in pair.runs[n]])
            rounds = np.array([r.rounds for r in pair.runs[n]])
            base_rounds = np.array([r.rounds for r in pair.runs[1]])
            row += [f"{np.median(sims - base):+g} [{(sims - base).min():+d}…{(sims - base).max():+d}]",
                    f"{np.median(rounds):g} ({np.median(base_rounds / rounds):.1f}×)"]
        row.append(" / ".join(str(pair.mismatches(n)) for n in counts[1:]) or "—")
        rows.append(row)
    return study._table(header, rows)


__all__ = ["BatchPair", "BatchRun", "run_batch", "study_pair", "table"]
