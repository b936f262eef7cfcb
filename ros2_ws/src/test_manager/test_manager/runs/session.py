"""A campaign in progress: the search, its journal, and the runs that are out.

``CampaignSession`` is the test manager's bookkeeping, shared by the DDS
manager node and the in-process direct backend, so both run a campaign by
the very same rules. It serves ``workers`` (N) simulations at once, and for
a given N and seed the asked points, the verdicts and the journal are the
same on every run whatever the timing (the schedule of
:mod:`test_manager.runs.schedule`: ask k is computed once exactly the
results of asks 1 … k − N have been told, in ask order). N = 1 is the
sequential loop, with the journals of before N existed.

API for a manager of N workers (the DDS manager node, the Ray-backed
direct backend):

- ``next_run(worker)`` hands ``worker`` (any name, e.g. a ``worker_id`` or a
  namespace) a ``PlannedRun``: a run id, every scenario parameter (the
  case's, completed with the scenario's declared defaults) and the path of
  its MCAP file. A worker that already holds a run gets the same run again
  (a lost or retried request). Otherwise it gets the first asked run that no
  worker holds, or None when there is none now: then ``done`` says whether
  the campaign is finished (DONE) or the worker should ask again later
  (WAIT, e.g. while the first outstanding run is still simulating and no
  further ask is allowed yet). With the default worker ``""`` and N = 1 this
  is the single run of a sequential campaign.
- ``complete(run_id, ...)`` reports a finished run. Its record is journaled
  (flushed and fsync-ed) and only then told to the search, in ask order: a
  result that arrives early is held until every earlier run is journaled,
  so a crash loses at most the runs not yet journaled, and the journal is
  in ask order. An INVALID run is journaled as such and never reaches a
  GP; the search asks it once more and then excludes the point. Returns the
  run's record (journaled now or when its turn comes), or None for a
  cancelled run.
- ``release(worker)`` frees a worker that died or is gone: its run goes
  back to the front of the queue for the next worker that asks.
- A run becomes *cancelled* when its search (its case, or its requirement
  in separate mode) is decided while it is outstanding: ``is_cancelled``
  turns True, it is journaled at once with status ``cancelled`` and no
  robustness (whether or not its simulation had finished, so that the
  journal does not depend on the timing), its worker is free at once (its
  next ``next_run`` gives it a new run; stop simulating the old one if you
  can) and a result reported for it later is dropped.
- ``outstanding`` lists the asked runs not yet journaled, ``holders`` which
  worker holds which run.
- A session opened on a run folder that has a journal replays it first
  (``resume``) through the same schedule, so no finished run is repeated;
  the journal must have been written with the same N. A folder with a warm
  start (``warm_start.py``) tells its earlier observations before that.

Run ids are ``<case>-<k>``, k the position of the run in ask order, which is
also its line in the journal (from 1); a run that was outstanding when a
campaign was interrupted is asked again under the same id, and the MCAP file
of the interrupted attempt is kept, renamed ``<run_id>.aborted-<j>.mcap``.
"""
from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..search.campaign import CampaignConfig
from ..search.campaign_search import Ask
from ..search.case import CaseDefinition, check_int
from ..search.verifier import Verdict, VerifierState
from . import warm_start
from .journal import Journal, JournalMismatchError, JournalWarning, RunRecord, read_journal
from .run_folder import RunFolder, set_aside_interrupted
from .schedule import AskSchedule, Outcome, Slot

#: Every scenario parameter of a case's run: (case, swept and fixed values) -> all values.
ScenarioCompleter = Callable[[CaseDefinition, Mapping[str, float]], dict[str, float]]
#: The run seed of an ask: (campaign, case, every scenario parameter, ask) -> the seed of a
#: run of a stochastic scenario, None for a deterministic one.
RunSeeder = Callable[[CampaignConfig, CaseDefinition, Mapping[str, float], Ask], "int | None"]


class SessionError(RuntimeError):
    """The run folder cannot hold this campaign (e.g. it already has a journal),
    or a run was reported that is not outstanding."""


@dataclass(frozen=True)
class PlannedRun:
    """One run handed to a simulator: what to simulate and where to record it.

    ``issued_at`` is the monotonic time [s] it was handed to its worker;
    ``scenario_source`` the text of the case's scenario file, which the
    simulator builds the run from (None: the library scenario of that name);
    ``seed`` the run seed of a stochastic scenario's run (None: it draws no
    random numbers); :attr:`repetition` is which run of its point it is.
    """

    run_id: str
    ask: Ask
    scenario_parameters: Mapping[str, float]
    mcap_path: Path
    issued_at: float = field(compare=False)
    scenario_source: str | None = None
    seed: int | None = None

    @property
    def case(self) -> str:
        return self.ask.case

    @property
    def repetition(self) -> int:
        """Which run of its point this is (0, 1, …; always 0 in a deterministic case)."""
        return self.ask.repetition

    @property
    def scenario(self) -> str:
        return self.ask.scenario


@dataclass(frozen=True)
class Progress:
    """One (case, requirement) entry of the campaign status."""

    case: str
    requirement: str
    simulations: int
    min_lcb: float
    verdict: Verdict


class CampaignSession:
    """The campaign's search, journal and outstanding runs (see module docstring)."""

    def __init__(self, config: CampaignConfig, run_dir: Path,
                 complete_parameters: ScenarioCompleter, *, resume: bool,
                 workers: int = 1, run_seed: RunSeeder | None = None) -> None:
        """``run_seed`` gives the seed of each planned run (None: no run is seeded,
        for campaigns whose scenarios are all deterministic)."""
        self.config = config
        self.run_seed = run_seed
        self.run_dir = Path(run_dir)
        self.folder = RunFolder(self.run_dir)
        self.workers = check_int(workers, "workers", minimum=1)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.complete_parameters = complete_parameters
        self.search = config.build_search()
        path = self.folder.journal
        if path.exists() and path.stat().st_size > 0 and not resume:
            raise SessionError(f"{path} exists: this run folder already holds a campaign; "
                               "resume it (--resume) or choose a new folder")
        self.journal = Journal.open(path, config.fingerprint(), campaign=config.name,
                                    workers=self.workers)
        self.warm_started = len(warm_start.apply(self.search, warm_start.load(self.folder.warm_start)))
        self.schedule = AskSchedule(self.search, self.workers)
        self.replayed = len(self.schedule.replay(self.journal.records))
        self._runs: dict[int, PlannedRun] = {}  # outstanding runs by ask position
        self._results: dict[int, RunRecord] = {}  # finished, waiting for their turn
        self._holders: dict[str, int] = {}  # worker -> ask position of its run
        self._cancelled: set[str] = set()
        self._plan()

    @property
    def done(self) -> bool:
        """True when every case and requirement has a verdict and every run is journaled."""
        return self.schedule.done

    @property
    def outstanding(self) -> tuple[PlannedRun, ...]:
        """The asked runs not yet journaled, in ask order."""
        return tuple(self._runs.values())

    @property
    def held(self) -> tuple[str, ...]:
        """Run ids of finished runs waiting for an earlier run to be journaled, in ask order."""
        return tuple(self._runs[position].run_id for position in sorted(self._results))

    @property
    def holders(self) -> dict[str, str]:
        """worker -> run id of the run it holds."""
        return {worker: self._runs[position].run_id for worker, position in self._holders.items()}

    def next_run(self, worker: str = "") -> PlannedRun | None:
        """The run ``worker`` is to simulate: the one it holds, else the first
        asked run nobody holds; None when there is none now (see :attr:`done`)."""
        if worker in self._holders:
            return self._runs[self._holders[worker]]
        held = set(self._holders.values())
        for position, run in self._runs.items():
            if position not in held and position not in self._results:
                run = replace(run, issued_at=time.monotonic())
                self._runs[position] = run
                self._holders[worker] = position
                return run
        return None

    def complete(self, run_id: str, *, valid: bool, robustness: Mapping[str, float],
                 reason: str = "", end_reason: str = "", samples: int = 0,
                 mcap: Path | None = None, timings: Mapping[str, float] | None = None,
                 fallbacks: int = 0) -> RunRecord | None:
        """Report the finished run ``run_id`` (``fallbacks``: the CA system's
        fallback decisions in it); it is journaled and fed to the search in
        its turn (module docstring). None if it was cancelled."""
        if run_id in self._cancelled:
            return None
        position = next((p for p, run in self._runs.items() if run.run_id == run_id), None)
        if position is None or position in self._results:
            raise SessionError(f"run {run_id!r} is not an outstanding run "
                               f"({', '.join(r.run_id for r in self._runs.values()) or 'none'})")
        run = self._runs[position]
        wall = {"wall": time.monotonic() - run.issued_at, **(timings or {})}
        record = RunRecord(
            run_id=run_id, case=run.case, run_key=run.ask.run_key,
            parameters=dict(run.ask.point),
            robustness=dict(robustness) if valid else {},
            status="valid" if valid else "invalid", reason=reason,
            end_reason=end_reason, samples=samples,
            mcap=str(mcap.relative_to(self.run_dir)) if mcap else "", timings=wall,
            fallbacks=fallbacks, **_seed_fields(run))
        self._results[position] = record
        self.schedule.report(position, Outcome(valid, record.robustness, reason))
        self._holders = {w: p for w, p in self._holders.items() if p != position}
        while (slot := self.schedule.next_ready()) is not None:
            self.journal.append(self._record_of(slot))
            self._results.pop(slot.position, None)
            self.schedule.resolve()
            self._plan()
        return record

    def release(self, worker: str) -> PlannedRun | None:
        """``worker`` is gone: its run (returned, if any) is handed to the next worker."""
        position = self._holders.pop(worker, None)
        return None if position is None else self._runs[position]

    def is_cancelled(self, run_id: str) -> bool:
        """True for a run whose search was decided while it was outstanding."""
        return run_id in self._cancelled

    def progress(self) -> list[Progress]:
        """Per (case, requirement): simulations so far, min LCB and verdict."""
        return [Progress(case, requirement, state.n_obs, state.min_lcb, state.verdict)
                for (case, requirement), state in self.search.states.items()]

    @property
    def states(self) -> dict[tuple[str, str], VerifierState]:
        return self.search.states

    @property
    def invalid_runs(self) -> int:
        return sum(1 for r in self.journal.records if r.status == "invalid")

    @property
    def valid_runs(self) -> int:
        return sum(1 for r in self.journal.records if r.status == "valid")

    def close(self) -> None:
        self.journal.close()

    def _record_of(self, slot: Slot) -> RunRecord:
        run = self._runs[slot.position]
        if not slot.cancelled:
            return self._results[slot.position]
        decider = self.schedule.slot(slot.cancelled_by)
        return RunRecord(
            run_id=run.run_id, case=run.case, run_key=run.ask.run_key,
            parameters=dict(run.ask.point), robustness={}, status="cancelled",
            reason=f"run {self._run_id(decider)} decided its search ({run.ask.run_key}) "
                   "before this run's turn; it is not told", **_seed_fields(run))

    def _plan(self) -> None:
        """Plan every new outstanding ask; drop the resolved ones."""
        outstanding = {slot.position: slot for slot in self.schedule.outstanding}
        for position in [p for p in self._runs if p not in outstanding]:
            run = self._runs.pop(position)
            if self.schedule.slot(position).cancelled:
                self._cancelled.add(run.run_id)
            self._holders = {w: p for w, p in self._holders.items() if p != position}
        for position, slot in outstanding.items():
            if position in self._runs:
                continue
            run_id = self._run_id(slot)
            mcap_path = self.folder.mcap(slot.ask.case, run_id)
            set_aside_interrupted(mcap_path)
            case = self.config.case(slot.ask.case)
            parameters = self.complete_parameters(case, slot.ask.parameters)
            seed = None if self.run_seed is None else \
                self.run_seed(self.config, case, parameters, slot.ask)
            self._runs[position] = PlannedRun(
                run_id=run_id, ask=slot.ask, scenario_parameters=parameters,
                mcap_path=mcap_path, issued_at=time.monotonic(),
                scenario_source=case.scenario_text, seed=seed)

    @staticmethod
    def _run_id(slot: Slot) -> str:
        return f"{slot.ask.case}-{slot.position:04d}"


def _seed_fields(run: PlannedRun) -> dict[str, int]:
    """The journal fields of ``run``'s seed: none for a run without one."""
    return {} if run.seed is None else {"seed": run.seed, "repetition": run.repetition}


@dataclass(frozen=True)
class JournalCheck:
    """What :func:`check_journal` found: the journal's number of workers (1 when
    there is no journal yet) and the warnings of its replay, as text."""

    workers: int
    warnings: tuple[str, ...]


def check_journal(run_dir: Path, config: CampaignConfig) -> JournalCheck:
    """Raise unless the journal in ``run_dir`` (if any) is ``config``'s and replays.

    Read-only, so a resume can be refused before anything starts: another
    campaign's journal, a corrupt line or a journal the search cannot replay
    (:class:`~test_manager.runs.schedule.AskSchedule`) raise a
    :class:`~test_manager.runs.journal.JournalError`. A journal cut off while
    its header was written counts as none (``Journal.open`` starts it afresh).
    """
    path = RunFolder(run_dir).journal
    if not path.is_file() or b"\n" not in path.read_bytes():
        return JournalCheck(1, ())
    contents = read_journal(path)
    if contents.fingerprint != config.fingerprint():
        raise JournalMismatchError(
            f"{path} is the journal of campaign {contents.campaign!r} (fingerprint "
            f"{contents.fingerprint}), not of the campaign in this run folder, "
            f"{config.name!r} (fingerprint {config.fingerprint()}); a journal cannot be "
            "resumed under another campaign (the fingerprint covers every setting of "
            "campaign.yaml and the text of every scenario copy in scenarios/: was one of "
            "them edited?)")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", JournalWarning)
        AskSchedule(config.build_search(), contents.workers).replay(contents.records)
    found = []
    if contents.partial_line is not None:
        found.append(f"{path}: its last line was cut off mid-write; it is dropped and that run "
                     f"simulated again: {contents.partial_line[:200]!r}")
    for warning in caught:
        if issubclass(warning.category, JournalWarning):
            found.append(str(warning.message))
        else:
            warnings.warn(warning.message, warning.category, stacklevel=2)
    return JournalCheck(contents.workers, tuple(found))


__all__ = ["CampaignSession", "JournalCheck", "PlannedRun", "Progress", "SessionError",
           "check_journal"]
