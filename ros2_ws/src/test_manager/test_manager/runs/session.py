"""A campaign in progress: the search, its journal, and the run that is out.

``CampaignSession`` is the test manager's bookkeeping, shared by the DDS
manager node and the in-process direct backend, so both run a campaign by
the very same rules:

- ``next_run()`` asks the search (Algorithm 1 per case and requirement) for
  the next point and turns it into a ``PlannedRun``: a run id, every
  scenario parameter (the case's, completed with the scenario's declared
  defaults) and the path of its MCAP file. Until that run is completed it
  is returned again (a retried request gets the same run).
- ``complete()`` journals the finished run (flushed and fsync-ed) and only
  then tells the search, so a crash can lose at most the run in flight.
  An INVALID run is journaled as such and never reaches a GP; the search
  retries it once and then excludes the point.
- A session opened on a run folder that has a journal replays it first
  (``resume``), so no finished run is repeated.

Run ids are ``<case>-<n>``, n counting journaled runs from 1; a run that
was in flight when a campaign was interrupted is issued again under the
same id, and the MCAP file of the interrupted attempt is kept, renamed
``<run_id>.aborted-<k>.mcap``.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from ..search.campaign import CampaignConfig
from ..search.case import CaseDefinition
from .journal import Journal, JournalMismatchError, RunRecord, read_journal, replay
from ..search.verifier import Ask, Verdict, VerifierState

#: Every scenario parameter of a case's run: (case, swept and fixed values) -> all values.
ScenarioCompleter = Callable[[CaseDefinition, Mapping[str, float]], dict[str, float]]


class SessionError(RuntimeError):
    """The run folder cannot hold this campaign (e.g. it already has a journal)."""


@dataclass(frozen=True)
class PlannedRun:
    """One run handed to a simulator: what to simulate and where to record it.

    ``scenario_source`` is the text of the case's scenario file, which the
    simulator builds the run from (None: the library scenario of that name).
    """

    run_id: str
    ask: Ask
    scenario_parameters: Mapping[str, float]
    mcap_path: Path
    issued_at: float = field(compare=False)
    scenario_source: str | None = None

    @property
    def case(self) -> str:
        return self.ask.case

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
    """The campaign's search, journal and outstanding run (see module docstring)."""

    JOURNAL = "journal.jsonl"

    def __init__(self, config: CampaignConfig, run_dir: Path,
                 complete_parameters: ScenarioCompleter, *, resume: bool) -> None:
        self.config = config
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.complete_parameters = complete_parameters
        self.search = config.build_search()
        path = self.run_dir / self.JOURNAL
        if path.exists() and path.stat().st_size > 0 and not resume:
            raise SessionError(f"{path} exists: this run folder already holds a campaign; "
                               "resume it (--resume) or choose a new folder")
        self.journal = Journal.open(path, config.fingerprint(), campaign=config.name)
        self.replayed = replay(self.search, self.journal.records)
        self.outstanding: PlannedRun | None = None

    @property
    def done(self) -> bool:
        return self.outstanding is None and self.search.done

    def next_run(self) -> PlannedRun | None:
        """The run to simulate next (the outstanding one again until it is
        completed), or None when every case and requirement has a verdict."""
        if self.outstanding is not None:
            return self.outstanding
        ask = self.search.ask()
        if ask is None:
            return None
        run_id = f"{ask.case}-{len(self.journal.records) + 1:04d}"
        mcap_path = self.run_dir / "runs" / ask.case / f"{run_id}.mcap"
        set_aside_interrupted(mcap_path)
        case = self.config.case(ask.case)
        self.outstanding = PlannedRun(
            run_id=run_id, ask=ask,
            scenario_parameters=self.complete_parameters(case, ask.parameters),
            mcap_path=mcap_path, issued_at=time.monotonic(),
            scenario_source=case.scenario_text)
        return self.outstanding

    def complete(self, run_id: str, *, valid: bool, robustness: Mapping[str, float],
                 reason: str = "", end_reason: str = "", samples: int = 0,
                 mcap: Path | None = None, timings: Mapping[str, float] | None = None,
                 fallbacks: int = 0) -> RunRecord:
        """Journal the outstanding run ``run_id`` and feed it to the search
        (``fallbacks``: the CA system's fallback decisions in the run)."""
        run = self.outstanding
        if run is None or run.run_id != run_id:
            raise SessionError(f"run {run_id!r} is not the outstanding run "
                               f"({run.run_id if run else 'none'})")
        wall = {"wall": time.monotonic() - run.issued_at, **(timings or {})}
        record = RunRecord(
            run_id=run_id, case=run.case, run_key=run.ask.run_key,
            parameters=dict(run.ask.point),
            robustness=dict(robustness) if valid else {},
            status="valid" if valid else "invalid", reason=reason,
            end_reason=end_reason, samples=samples,
            mcap=str(mcap.relative_to(self.run_dir)) if mcap else "", timings=wall,
            fallbacks=fallbacks)
        self.journal.append(record)
        if valid:
            self.search.tell(run.ask.point, robustness)
        else:
            self.search.tell_invalid(run.ask.point, reason)
        self.outstanding = None
        return record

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

    def close(self) -> None:
        self.journal.close()


def check_journal(run_dir: Path, config: CampaignConfig) -> None:
    """Raise unless the journal in ``run_dir`` (if any) is ``config``'s.

    Read-only, so a resume can be refused before anything starts. A journal
    cut off while its header was written counts as none (``Journal.open``
    starts it afresh).
    """
    path = Path(run_dir) / CampaignSession.JOURNAL
    if not path.is_file() or b"\n" not in path.read_bytes():
        return
    contents = read_journal(path)
    if contents.fingerprint != config.fingerprint():
        raise JournalMismatchError(
            f"{path} is the journal of campaign {contents.campaign!r} (fingerprint "
            f"{contents.fingerprint}), not of the campaign in this run folder, "
            f"{config.name!r} (fingerprint {config.fingerprint()}); a journal cannot be "
            "resumed under another campaign (the fingerprint covers every setting of "
            "campaign.yaml and the text of every scenario copy in scenarios/: was one of "
            "them edited?)")


def set_aside_interrupted(path: Path) -> None:
    """Keep an interrupted attempt's file, under a name no reader mistakes for the run."""
    if not path.exists():
        return
    k = 1
    while (target := path.with_name(f"{path.stem}.aborted-{k}.mcap")).exists():
        k += 1
    path.rename(target)


__all__ = ["CampaignSession", "PlannedRun", "Progress", "SessionError", "check_journal",
           "set_aside_interrupted"]
