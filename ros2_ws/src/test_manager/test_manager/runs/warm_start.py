"""Warm start: a new campaign begins with an earlier campaign's observations.

``run_campaign.py --warm-start RUN_DIR`` checks that both campaigns test
the same CA system and version on the same bench and simulator settings
(``runs/run_folder.py``), then :func:`select` picks every valid run
of RUN_DIR that the new campaign would simulate identically:

- its case exists in the new campaign with the same scenario, whose file is
  unchanged (``scenarios``: the names the caller found identical), and the
  run's complete scenario parameters (swept, fixed and defaults) are those
  the new case gives the same point, which must lie exactly on the new grid
  (on a continuous range: within it);
- only the robustness of requirements with the same definition in both
  campaigns (name, formula, normalisation, per-obstacle) is taken over.

The selection is copied into the new run folder as ``warm_start.jsonl``
(journal format; run ids prefixed with the source folder's name, MCAP paths
absolute), so the folder stays self-contained: :func:`apply` tells it to a
fresh search before the journal is replayed, by the manager, the direct
backend and the report alike, and a resume sees the same start. The
observations count towards each requirement's budget.
"""
from __future__ import annotations

from collections.abc import Sequence, Set
from dataclasses import replace
from pathlib import Path

from ..search.campaign import CampaignConfig
from ..search.case import CampaignError
from ..search.campaign_search import CampaignSearch
from .journal import Journal, RunRecord, read_journal

def _same_requirements(source: CampaignConfig, config: CampaignConfig) -> set[str]:
    theirs = {spec.name: spec for spec in source.requirements}
    return {spec.name for spec in config.requirements if theirs.get(spec.name) == spec}


def select(records: Sequence[RunRecord], source: CampaignConfig, config: CampaignConfig,
           source_dir: Path, scenarios: Set[str]) -> list[RunRecord]:
    """The runs of ``records`` (of campaign ``source`` in ``source_dir``) that
    ``config`` would simulate identically, restricted to the shared requirements."""
    shared = _same_requirements(source, config)
    old_cases = {case.name: case for case in source.cases}
    chosen = []
    for record in records:
        new = next((c for c in config.cases if c.name == record.case), None)
        old = old_cases.get(record.case)
        if record.status != "valid" or new is None or old is None \
                or new.scenario != old.scenario or new.scenario not in scenarios:
            continue
        point = dict(record.parameters)
        try:
            on_grid = new.canonical(point) == point  # a grid point, or a continuous value
        except CampaignError:
            continue
        if not on_grid or new.scenario_parameters(point) != old.scenario_parameters(point):
            continue
        robustness = {k: v for k, v in record.robustness.items()
                      if k in shared and k in new.requirements}
        if robustness:
            chosen.append(replace(
                record, run_id=f"{source_dir.name}/{record.run_id}", robustness=robustness,
                mcap=str((source_dir / record.mcap).resolve()) if record.mcap else ""))
    return chosen


def write(path: Path, records: Sequence[RunRecord], source: CampaignConfig) -> None:
    """Copy the selection to ``path``, a run folder's ``warm_start.jsonl`` (before the
    campaign's first run)."""
    with Journal.open(path, source.fingerprint(), campaign=source.name) as journal:
        for record in records:
            journal.append(record)


def load(path: Path) -> tuple[RunRecord, ...]:
    """The warm-start runs of a run folder's ``warm_start.jsonl`` at ``path`` (none
    without it)."""
    return read_journal(path).records if path.is_file() else ()


def apply(search: CampaignSearch, records: Sequence[RunRecord]
          ) -> list[tuple[RunRecord, tuple[str, ...]]]:
    """Tell ``records`` to a fresh ``search``; each record with the requirements told."""
    cases = {verifier.case.name: verifier for verifier in search.cases}
    return [(record, cases[record.case].warm_start(record.parameters, record.robustness))
            for record in records]


__all__ = ["apply", "load", "select", "write"]
