"""A campaign's run folder: its files, how a new one is made, resume and warm-start
checks against its provenance, and reading it back for the report.

A run folder holds::

    campaign.yaml              the campaign (a copy; the file every node reads)
    scenarios/<case>.yaml      the text of every case's scenario file
    provenance.json            the CA system and bench of its observations (below)
    warm_start.jsonl           an earlier campaign's runs it starts with (optional)
    journal.jsonl              one line per finished run (``runs/journal.py``)
    runs/<case>/<run_id>.mcap  the recording of each run (DDS backend); an
                               interrupted attempt is kept as <run_id>.aborted-<k>.mcap
    logs/                      the node logs (DDS backend)
    summary.json, report.md, figures/   the report (``analysis/summary.py``, ``report.py``)

:meth:`RunFolder.create` makes a new folder that appears complete or not
at all: its provenance, its warm start and the scenario copies are written
first and the campaign copy last, each file whole (``runs/atomic.py``), and
a folder that cannot take them is removed again. So a folder with its
``campaign.yaml`` can always be resumed.

``provenance.json``::

    {"provenance": 1, "ca": "bcmpc@sha256:…" | "external:<your version>" | null,
     "bench": "sha256:…", "scenarios": {name: "sha256:…"},
     "warm_start": {"source", "runs", "ca"} | null}

(what the identities are: ``orchestration/provenance.py``). A resume is
refused under another CA, bench or scenario file than the folder's
(:meth:`RunFolder.check_resume`). A warm start from a folder
(:meth:`RunFolder.warm_start_for`) is refused unless the CA identity is known
and equal, the bench digest and the simulator settings (``sim``) are equal;
of its runs it takes those that ``runs/warm_start.py`` selects, on the
scenarios whose files are identical in both.

:meth:`RunFolder.load` reads a folder back: its journal replayed into a
fresh search, after its warm start, exactly as the campaign ran (the
search is deterministic), for a finished campaign as for an interrupted one.
"""
from __future__ import annotations

import json
import shutil
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, overload

from ..search.campaign import CampaignConfig
from ..search.case import CampaignError, CaseDefinition
from ..search.campaign_search import CampaignSearch
from . import warm_start
from .atomic import write_atomic
from .journal import JournalContents, RunRecord, read_journal
from .schedule import replay

PROVENANCE_VERSION = 1

PointKey = tuple[tuple[str, float], ...]


class RunFolderError(ValueError):
    """A run folder cannot be made, resumed, warm-started from or read; the message says why."""


class WarmStartError(RunFolderError):
    """A warm start would mix observations of different systems; the message says which."""


@dataclass(frozen=True)
class Provenance:
    """Who made a run folder's observations (module docstring)."""

    ca: str | None
    bench: str
    scenarios: dict[str, str]
    warm_start: dict[str, Any] | None = None


@dataclass(frozen=True)
class WarmStart:
    """The runs of the folder ``source`` (of campaign ``config``) a new campaign starts with."""

    source: RunFolder
    config: CampaignConfig
    records: tuple[RunRecord, ...]


def scenario_copy(copies: Path, case: str) -> Path:
    """The copy of case ``case``'s scenario in the folder of copies ``copies``."""
    return Path(copies) / f"{case}.yaml"


def set_aside_interrupted(path: Path) -> None:
    """Keep an interrupted attempt's file, under a name no reader mistakes for the run."""
    if not path.exists():
        return
    k = 1
    while (target := path.with_name(f"{path.stem}.aborted-{k}.mcap")).exists():
        k += 1
    path.rename(target)


def _key(point: Mapping[str, float]) -> PointKey:
    return tuple(sorted((name, float(value)) for name, value in point.items()))


class _Entry:
    """A file or folder of every run folder: ``RunFolder.<entry>.name`` is its name,
    ``folder.<entry>`` its path in ``folder``."""

    def __init__(self, name: str) -> None:
        self.name = name

    @overload
    def __get__(self, folder: None, owner: type) -> _Entry: ...

    @overload
    def __get__(self, folder: RunFolder, owner: type) -> Path: ...

    def __get__(self, folder: RunFolder | None, owner: type) -> _Entry | Path:
        return self if folder is None else folder.path / self.name


@dataclass(frozen=True)
class RunFolder:
    """The run folder at ``path``: the paths of its files and the rules for them."""

    path: Path

    campaign = _Entry("campaign.yaml")
    scenarios = _Entry("scenarios")
    provenance = _Entry("provenance.json")
    warm_start = _Entry("warm_start.jsonl")
    journal = _Entry("journal.jsonl")
    runs = _Entry("runs")
    logs = _Entry("logs")
    summary = _Entry("summary.json")
    report = _Entry("report.md")
    figures = _Entry("figures")

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", Path(self.path))

    def mcap(self, case: str, run_id: str) -> Path:
        """The recording of run ``run_id`` of case ``case``."""
        return self.runs / case / f"{run_id}.mcap"

    def scenario_folder(self) -> Path | None:
        """The folder of scenario copies; None for a folder made before they were kept."""
        return self.scenarios if self.scenarios.is_dir() else None

    @classmethod
    def figure(cls, name: str) -> str:
        """The path of figure ``name``, relative to the run folder (as the summary lists it)."""
        return f"{cls.figures.name}/{name}.png"

    # --- making a new folder ----------------------------------------------------

    @classmethod
    def create(cls, out: Path, config: CampaignConfig, *, campaign: Path | str,
               provenance: Provenance, earlier: WarmStart | None = None) -> RunFolder:
        """A new folder ``out/<campaign>-<YYYYmmdd-HHMMSS>[-k]`` for ``config``, complete or
        not at all (module docstring).

        ``campaign`` is the campaign file to copy, or its YAML text (a campaign
        that is not in a file); ``earlier`` the warm start. Raises
        :class:`RunFolderError` naming the folder or the file that could not be
        written.
        """
        for case in config.cases:
            if case.scenario_source is None:
                raise CampaignError(f"case {case.name!r}", "has no scenario text to keep")
        stamp = time.strftime("%Y%m%d-%H%M%S")
        path = (Path(out) / f"{config.name}-{stamp}").resolve()
        k = 1
        while path.exists():
            k += 1
            path = (Path(out) / f"{config.name}-{stamp}-{k}").resolve()
        try:
            path.mkdir(parents=True)
        except OSError as error:
            raise RunFolderError(f"cannot create the run folder {path}: "
                                 f"{error.strerror or error}") from None
        folder = cls(path)
        try:
            folder._write_provenance(provenance)
            if earlier is not None:
                warm_start.write(folder.warm_start, earlier.records, earlier.config)
            # The scenarios first: a folder with its campaign copy is a complete one.
            folder.scenarios.mkdir()
            for case in config.cases:
                # The file as read: the case's overrides are in campaign.yaml.
                write_atomic(scenario_copy(folder.scenarios, case.name),
                             case.scenario_source.text)
            write_atomic(folder.campaign, campaign if isinstance(campaign, str)
                         else Path(campaign).read_bytes())
        except OSError as error:
            shutil.rmtree(path, ignore_errors=True)
            raise RunFolderError(f"cannot write {folder.campaign}: "
                                 f"{error.strerror or error}") from None
        return folder

    # --- provenance ---------------------------------------------------------------

    def _write_provenance(self, provenance: Provenance) -> None:
        write_atomic(self.provenance, json.dumps(
            {"provenance": PROVENANCE_VERSION, **asdict(provenance)}, indent=2) + "\n")

    def read_provenance(self) -> Provenance | None:
        """The folder's provenance, or None for a folder made before it was recorded."""
        if not self.provenance.is_file():
            return None
        try:
            data = json.loads(self.provenance.read_text(encoding="utf-8"))
            return Provenance(ca=data["ca"], bench=data["bench"], scenarios=data["scenarios"],
                              warm_start=data["warm_start"])
        except (ValueError, KeyError, TypeError) as error:
            raise WarmStartError(f"{self.provenance}: is not a provenance record "
                                 f"({error})") from None

    def check_resume(self, provenance: Provenance) -> None:
        """Raise :class:`RunFolderError` unless this folder's runs come from the CA system,
        bench and scenario files of ``provenance`` (a folder without a record passes)."""
        theirs = self.read_provenance()
        if theirs is None or (theirs.ca, theirs.bench, theirs.scenarios) == \
                (provenance.ca, provenance.bench, provenance.scenarios):
            return
        unknown = "an unknown version (give --ca-version)"
        changed = sorted(name for name, digest in provenance.scenarios.items()
                         if theirs.scenarios.get(name) != digest)
        raise RunFolderError(
            f"{self.path} holds runs of CA {theirs.ca or unknown} on bench {theirs.bench}; "
            f"this is CA {provenance.ca or unknown} on bench {provenance.bench}"
            + (f", and the scenario file(s) {', '.join(changed)} changed" if changed else "")
            + ": one campaign's runs come from one system; start a new campaign instead")

    def warm_start_for(self, source_config: CampaignConfig, config: CampaignConfig,
                       provenance: Provenance) -> WarmStart:
        """The runs of this folder (of campaign ``source_config``) that may seed ``config``,
        run now under ``provenance``; raises :class:`WarmStartError` when its
        observations come from another system (module docstring)."""
        theirs = self.read_provenance()
        where = f"--warm-start {self.path}"
        if theirs is None:
            raise WarmStartError(f"{where}: the folder records no CA version "
                                 f"({self.provenance.name} is missing), so its observations cannot "
                                 "be shown to come from the CA system under test")
        if provenance.ca is None or theirs.ca is None:
            raise WarmStartError(f"{where}: the CA version is unknown (an external CA node "
                                 "needs --ca-version, in both campaigns)")
        if theirs.ca != provenance.ca:
            raise WarmStartError(f"{where}: its observations are of CA {theirs.ca}, this "
                                 f"campaign tests {provenance.ca}; a warm start needs the very "
                                 "same CA system and version")
        if theirs.bench != provenance.bench:
            raise WarmStartError(f"{where}: it was simulated and scored by other "
                                 f"simulator/monitor code ({theirs.bench}, now "
                                 f"{provenance.bench})")
        if source_config.sim != config.sim:
            raise WarmStartError(f"{where}: its simulator settings {source_config.sim} differ "
                                 f"from this campaign's {config.sim}")
        same_scenarios = {name for name, digest in provenance.scenarios.items()
                          if theirs.scenarios.get(name) == digest}
        records = read_journal(self.journal).records if self.journal.is_file() else ()
        return WarmStart(self, source_config, tuple(warm_start.select(
            records, source_config, config, self.path, same_scenarios)))

    # --- reading it back ----------------------------------------------------------

    def load(self, config: CampaignConfig) -> LoadedRun:
        """The folder with its journal replayed into a fresh search of ``config`` (its
        campaign, as ``orchestration.composition.load_run_campaign`` reads it); raises
        :class:`RunFolderError` when the folder is not one or the journal is another
        campaign's."""
        self.check_loadable()
        journal = read_journal(self.journal)
        if journal.fingerprint != config.fingerprint():
            raise RunFolderError(f"{self.journal} belongs to campaign {journal.campaign!r} "
                                 f"({journal.fingerprint}), not to {self.campaign} "
                                 f"({config.name!r}, {config.fingerprint()})")
        search = config.build_search()
        sources = {(record.case, name, _key(record.parameters), 0): record
                   for record, told in warm_start.apply(search, warm_start.load(self.warm_start))
                   for name in told}
        sources.update({(slot.ask.case, requirement, _key(slot.ask.point), slot.ask.repetition):
                        record for record, slot in replay(search, journal.records,
                                                          workers=journal.workers)
                        if record.status == "valid" for requirement in slot.ask.requirements})
        return LoadedRun(self.path, config, journal, search, sources)

    def check_loadable(self) -> None:
        """Raise :class:`RunFolderError` unless the folder has its campaign and journal."""
        for path, what in ((self.campaign, "campaign file"), (self.journal, "journal")):
            if not path.is_file():
                raise RunFolderError(f"{self.path} is not a campaign run folder: its {what} "
                                     f"{path.name} is missing")


@dataclass(frozen=True)
class LoadedRun:
    """A run folder read back (:meth:`RunFolder.load`): its campaign, journal and the
    search replayed from them."""

    run_dir: Path
    config: CampaignConfig
    journal: JournalContents
    search: CampaignSearch
    sources: Mapping[tuple[str, str, PointKey, int], RunRecord]
    """The run behind each observation: (case, requirement, point, repetition) -> its
    record (repetition 0 in a deterministic case)."""

    def case(self, name: str) -> CaseDefinition:
        return next(c for c in self.config.cases if c.name == name)

    def record_of(self, case: str, requirement: str, point: Mapping[str, float],
                  repetition: int = 0) -> RunRecord:
        """The run (journaled, or of the warm start) whose observation of ``requirement``
        at ``point`` (its run ``repetition`` in a stochastic case) the search holds."""
        return self.sources[(case, requirement, _key(point), repetition)]


__all__ = ["LoadedRun", "PROVENANCE_VERSION", "Provenance", "RunFolder", "RunFolderError",
           "WarmStart", "WarmStartError", "scenario_copy", "set_aside_interrupted"]
