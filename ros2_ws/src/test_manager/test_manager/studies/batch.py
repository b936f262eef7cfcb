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

Per search (one case × requirement, one seed):

- ``simulations``: runs started before the verdict, including those still
  running when it is reached (they are cancelled, but their workers were
  busy); a run asked at the very moment of the verdict is cancelled before
  it uses a worker and does not count;
- ``told``: results the case's search saw until the verdict;
- ``rounds``: the time of the verdict (the end of the run that decided it);
- ``gate_events``: how often the validation gate withheld a Verified
  (:attr:`~test_manager.search.verifier.VerifierState.gate`; 0 without the gate).

The protocol is the campaign's: ``separate`` searches each requirement on its
own (:func:`run_batch`); ``shared`` searches a case's requirements with the
same simulations (:func:`run_shared`), so a requirement's counts are those
of the case's runs until its own verdict.

N = 1 is Algorithm 1 itself: simulations = told = rounds.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..runs.schedule import AskSchedule, Outcome
from ..search.campaign_search import CampaignSearch, CampaignVerifier, Mode
from ..search.verifier import GPSettings, Verdict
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
    gate_events: int = 0


def run_batch(truth: GroundTruth, requirement: str, *, workers: int, settings: GPSettings,
              seed: int, budget: int) -> BatchRun:
    """The verifier on ``requirement`` of ``truth`` with ``workers`` simulations at once
    (separate protocol)."""
    return _run(truth, (requirement,), "separate", workers=workers, settings=settings,
                seed=seed, budget=budget)[requirement]


def run_shared(truth: GroundTruth, requirements: Sequence[str], *, workers: int,
               settings: GPSettings, seed: int, budget: int) -> dict[str, BatchRun]:
    """The verifiers of ``requirements`` of ``truth``, fed by the same simulations
    (shared protocol), with ``workers`` simulations at once; per requirement."""
    return _run(truth, tuple(requirements), "shared", workers=workers, settings=settings,
                seed=seed, budget=budget)


def _run(truth: GroundTruth, requirements: tuple[str, ...], mode: Mode, *, workers: int,
         settings: GPSettings, seed: int, budget: int) -> dict[str, BatchRun]:
    missing = [r for r in requirements if r not in truth.requirements]
    if missing:
        raise study.StudyError(f"requirements {missing} are not in the ground truth's "
                               f"{list(truth.requirements)}")
    case = dataclasses.replace(truth.case, requirements=requirements)
    verifier = CampaignVerifier(case, mode=mode, budget=budget, seed=seed, settings=settings)
    schedule = AskSchedule(CampaignSearch([verifier]), workers)
    started: dict[int, int] = {}  # ask position -> start time [rounds]
    decided: dict[str, tuple[int, int]] = {}  # requirement -> (time, results told) at its verdict
    now = told = 0

    def start(slots) -> None:
        for slot in slots:
            started[slot.position] = now

    start(schedule.fill())
    while not verifier.done:
        slot = schedule.slots[schedule.resolved]
        if not slot.cancelled:
            now = max(now, started[slot.position] + 1)
            index = case.index_of(slot.ask.point)
            schedule.report(slot.position, Outcome(True, {
                r: float(truth.values(r)[index]) for r in slot.ask.requirements})
                if truth.valid[index] else Outcome(False, reason="invalid in the ground truth"))
            told += 1
        before = len(schedule.slots)
        schedule.resolve()
        for requirement, single in verifier.verifiers.items():
            if requirement not in decided and single.verdict is not Verdict.RUNNING:
                decided[requirement] = (now, told)
        start(schedule.slots[before:])
    runs = {}
    for requirement, (time, seen) in decided.items():
        state = verifier.verifiers[requirement].state
        runs[requirement] = BatchRun(
            workers, seed, state.verdict, sum(t < time for t in started.values()), seen, time,
            None if state.counterexample is None else state.counterexample.index,
            len(state.gate))
    return runs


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


def study_pairs(truth: GroundTruth, requirements: Sequence[str], workers: Sequence[int],
                config: study.StudySettings, *, mode: Mode = "separate") -> list[BatchPair]:
    """Every seed's search of each of ``requirements`` at every N in ``workers`` (1 is
    always included), in the ``mode`` protocol (:func:`run_batch`, :func:`run_shared`)."""
    counts = sorted({1, *workers})
    if counts[0] < 1:
        raise study.StudyError(f"worker counts must be >= 1, got {list(workers)}")
    if mode == "shared":
        searches = {n: [run_shared(truth, requirements, workers=n, settings=config.settings,
                                   seed=seed, budget=config.budget) for seed in config.seeds]
                    for n in counts}
    else:
        searches = {n: [{r: run_batch(truth, r, workers=n, settings=config.settings, seed=seed,
                                      budget=config.budget) for r in requirements}
                        for seed in config.seeds] for n in counts}
    return [BatchPair(truth.case.name, r, truth.case.n_points,
                      {n: tuple(runs[r] for runs in searches[n]) for n in counts})
            for r in requirements]


def _verdicts(runs: Sequence[BatchRun]) -> str:
    names = [r.verdict.name for r in runs]
    return ", ".join(f"{name} {names.count(name)}" for name in sorted(set(names)))


def table(pairs: Sequence[BatchPair], *, gate: bool = False) -> str:
    """Per pair: N = 1's verdicts and simulations, then per N > 1 the median extra
    simulations and the median rounds (with the speed-up over N = 1), and how many
    seeds' verdicts differ from N = 1's. With ``gate`` (the validation gate on), also
    the seeds in which the gate withheld a Verified and the mean simulations, per N."""
    counts = sorted(next(iter(pairs)).runs) if pairs else [1]
    header = ["case", "requirement", "verdicts (N = 1)", "N = 1: sims = rounds, median [range]"]
    for n in counts[1:]:
        header += [f"N = {n}: extra sims", f"N = {n}: rounds (speed-up)"]
    header += ["verdicts ≠ N = 1"]
    per_n = " / ".join(str(n) for n in counts)
    if gate:
        header += [f"gate fired, seeds (N = {per_n})", f"mean sims (N = {per_n})"]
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
        if gate:
            row += [" / ".join(str(sum(r.gate_events > 0 for r in pair.runs[n])) for n in counts),
                    " / ".join(f"{np.mean([r.simulations for r in pair.runs[n]]):.0f}"
                               for n in counts)]
        rows.append(row)
    return study._table(header, rows)


__all__ = ["BatchPair", "BatchRun", "run_batch", "run_shared", "study_pairs", "table"]
