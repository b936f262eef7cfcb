"""Regression diff of two run folders of the same campaign (e.g. last night's and tonight's).

:func:`compare_runs` reads both folders' ``summary.json``, ``campaign.yaml``
and journal and gives, per case × requirement, A's and B's verdict,
simulations, min LCB and min observed robustness, and the change:

- ``regressed`` / ``improved``: the verdict moved down / up the order
  VERIFIED > INCONCLUSIVE > FALSIFIED;
- ``undecided``: one side has no verdict (RUNNING, a partial campaign);
- ``same``; ``only in A`` / ``only in B`` when the campaigns' cases or
  requirements differ.

For every counterexample of B it also looks for A's run at the very same
grid point (exact parameter equality) and re-scores A's recorded MCAP file
with B's definition of the requirement
(:func:`~test_manager.analysis.replay.rescore`). A's run passing where B's
fails means the CA system behaves differently there; a re-scored value
that differs from A's journaled one means the requirement's definition
changed between the two.

The result is plain JSON (:data:`COMPARE_VERSION`) and renders as Markdown
(:func:`render_markdown`).
"""
from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stl_monitor.core.requirements import requirements_from_spec

from ..orchestration.composition import load_run_campaign, requirement_specs
from ..runs.journal import RunRecord, read_journal
from ..runs.mcap_log import McapLogError
from ..runs.run_folder import RunFolder
from ..search.campaign import CampaignConfig
from .replay import ReplayError, rescore

COMPARE_VERSION = 1
_RANK = {"VERIFIED": 2, "INCONCLUSIVE": 1, "FALSIFIED": 0}


class CompareError(ValueError):
    """A folder cannot be compared; the message names it and says why."""


@dataclass(frozen=True)
class _Folder:
    run_dir: Path
    summary: Mapping[str, Any]
    config: CampaignConfig
    records: tuple[RunRecord, ...]


def _folder(run_dir: Path) -> _Folder:
    folder = RunFolder(Path(run_dir).resolve())
    for path in (folder.campaign, folder.summary, folder.journal):
        if not path.is_file():
            raise CompareError(f"{folder.path} is not a finished or partial run folder: it has "
                               f"no {path.name} (write its report with run_campaign.py "
                               "--resume)")
    try:
        summary = json.loads(folder.summary.read_text(encoding="utf-8"))
    except ValueError as error:
        raise CompareError(f"{folder.summary}: is not a summary ({error})") from None
    return _Folder(folder.path, summary, load_run_campaign(folder.path),
                   read_journal(folder.journal).records)


def verdict_change(a: str | None, b: str | None) -> str:
    """How a verdict moved from A to B (module docstring)."""
    if a is None:
        return "only in B"
    if b is None:
        return "only in A"
    if a == b:
        return "same"
    if a not in _RANK or b not in _RANK:
        return "undecided"
    return "regressed" if _RANK[b] < _RANK[a] else "improved"


def _side(entry: Mapping[str, Any] | None) -> dict[str, Any] | None:
    if entry is None:
        return None
    lowest = entry["min_observed"]
    return {"verdict": entry["verdict"], "simulations": entry["simulations"],
            "min_lcb": entry["min_lcb"],
            "min_observed": None if lowest is None else lowest["robustness"]}


def _about(folder: _Folder) -> dict[str, Any]:
    provenance = RunFolder(folder.run_dir).read_provenance()
    return {"run_dir": str(folder.run_dir), "fingerprint": folder.summary["fingerprint"],
            "partial": folder.summary["partial"], "runs": folder.summary["totals"]["runs"],
            "ca": None if provenance is None else provenance.ca}


def _rescored(a: _Folder, b: _Folder, entry: Mapping[str, Any]) -> dict[str, Any]:
    """B's counterexample of ``entry`` re-scored on A's run at the same point."""
    ce = entry["counterexample"]
    result: dict[str, Any] = {"case": entry["case"], "requirement": entry["requirement"],
                              "point": ce["point"], "b_run": ce["run_id"],
                              "b_robustness": ce["robustness"], "a_run": None,
                              "a_journaled": None, "a_rescored": None}
    record = next((r for r in a.records if r.case == entry["case"] and r.status == "valid"
                   and dict(r.parameters) == ce["point"]), None)
    if record is None:
        return {**result, "finding": "A has no valid run at this point"}
    result.update(a_run=record.run_id, a_journaled=record.robustness.get(entry["requirement"]))
    spec = next(s for s in requirement_specs(b.config)
                if (s if isinstance(s, str) else s["name"]) == entry["requirement"])
    path = a.run_dir / record.mcap if record.mcap else None
    if path is None or not path.is_file():
        return {**result, "finding": "A's run has no MCAP file to re-score (direct backend)"}
    try:
        value = rescore(path, requirements_from_spec([spec])).time_lapse.final[
            entry["requirement"]]
    except (McapLogError, ReplayError) as error:
        return {**result, "finding": f"A's MCAP file cannot be re-scored: {error}"}
    result["a_rescored"] = value
    if value >= 0:
        finding = "A's run passes where B's fails: the CA system behaves differently here"
    else:
        finding = "A's run fails here too"
    if result["a_journaled"] is not None and value != result["a_journaled"]:
        finding += "; the requirement's definition changed (re-scored ≠ journaled)"
    return {**result, "finding": finding}


def compare_runs(run_a: Path, run_b: Path) -> dict[str, Any]:
    """The regression diff of run folders ``run_a`` (before) and ``run_b`` (after)."""
    a, b = _folder(run_a), _folder(run_b)
    if a.config.name != b.config.name:
        raise CompareError(f"{a.run_dir} is campaign {a.config.name!r} and {b.run_dir} is "
                           f"{b.config.name!r}: compare two runs of the same campaign")
    entries = {side: {(e["case"], e["requirement"]): e for e in folder.summary["entries"]}
               for side, folder in (("a", a), ("b", b))}
    keys = list(entries["a"]) + [k for k in entries["b"] if k not in entries["a"]]
    rows = []
    for key in keys:
        ea, eb = entries["a"].get(key), entries["b"].get(key)
        rows.append({"case": key[0], "requirement": key[1], "a": _side(ea), "b": _side(eb),
                     "change": verdict_change(ea and ea["verdict"], eb and eb["verdict"])})
    return {"compare": COMPARE_VERSION, "campaign": a.config.name, "a": _about(a),
            "b": _about(b), "same_definition": a.config.fingerprint() == b.config.fingerprint(),
            "entries": rows,
            "counterexamples": [_rescored(a, b, e) for e in b.summary["entries"]
                                if e["counterexample"] is not None]}


def _number(value: float | None) -> str:
    return "—" if value is None else f"{value:+.3f}"


def _pair(row: Mapping[str, Any], field: str, number: bool = False) -> str:
    values = [row[side][field] if row[side] is not None else None for side in ("a", "b")]
    shown = [_number(v) if number else ("—" if v is None else str(v)) for v in values]
    return shown[0] if shown[0] == shown[1] else f"{shown[0]} → {shown[1]}"


def render_markdown(comparison: Mapping[str, Any]) -> str:
    """The comparison for people: verdict table, then B's counterexamples on A."""
    a, b = comparison["a"], comparison["b"]
    lines = [f"# Campaign `{comparison['campaign']}`: A → B", "",
             f"- A: `{a['run_dir']}` ({a['runs']} runs{', PARTIAL' if a['partial'] else ''}; "
             f"CA {a['ca'] or 'unknown'})",
             f"- B: `{b['run_dir']}` ({b['runs']} runs{', PARTIAL' if b['partial'] else ''}; "
             f"CA {b['ca'] or 'unknown'})",
             "- campaign definition: " + ("identical" if comparison["same_definition"] else
                                          "**differs** (fingerprints "
                                          f"`{a['fingerprint']}` → `{b['fingerprint']}`)"),
             "", "| case | requirement | change | verdict | simulations | min LCB | "
                 "min observed ρ |", "|---|---|---|---|---|---|---|"]
    for row in comparison["entries"]:
        change = row["change"]
        lines.append(f"| {row['case']} | {row['requirement']} | "
                     f"{'**' + change + '**' if change == 'regressed' else change} | "
                     f"{_pair(row, 'verdict')} | {_pair(row, 'simulations')} | "
                     f"{_pair(row, 'min_lcb', True)} | {_pair(row, 'min_observed', True)} |")
    lines += ["", "## B's counterexamples on A's runs", ""]
    if not comparison["counterexamples"]:
        lines.append("B has no counterexample.")
    for ce in comparison["counterexamples"]:
        point = ", ".join(f"{k}={v:g}" for k, v in ce["point"].items())
        lines.append(f"- **{ce['case']} / {ce['requirement']}** at {point}: B run "
                     f"`{ce['b_run']}` ρ = {ce['b_robustness']:+.4f}; A run "
                     f"`{ce['a_run'] or '—'}` journaled {_number(ce['a_journaled'])}, "
                     f"re-scored with B's definition {_number(ce['a_rescored'])}: "
                     f"{ce['finding']}.")
    return "\n".join(lines) + "\n"


def regressions(comparison: Mapping[str, Any]) -> Sequence[Mapping[str, Any]]:
    """The rows whose verdict regressed from A to B."""
    return [row for row in comparison["entries"] if row["change"] == "regressed"]


__all__ = ["COMPARE_VERSION", "CompareError", "compare_runs", "regressions", "render_markdown",
           "verdict_change"]
