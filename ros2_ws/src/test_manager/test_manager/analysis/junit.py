"""JUnit XML of a campaign, for CI servers: one test case per case × requirement.

The document follows the JUnit schema that Jenkins' xUnit plugin defines
(``junit-10.xsd``; GitLab, GitHub test reporters and Azure DevOps read the
same shape), and the test suite validates it against that schema:

- one ``<testsuite name="autosim.<campaign>.<case>">`` per case, with the
  campaign's fingerprint, mode, backend and gate as properties;
- one ``<testcase classname="autosim.<campaign>.<case>" name="<requirement>">``
  per requirement tested in that case:

  - VERIFIED passes;
  - a verdict in the gate (:mod:`.gate`) fails: ``<failure type="FALSIFIED">``
    with the counterexample, its robustness and its MCAP file in the message,
    or ``<failure type="INCONCLUSIVE">`` with the budget and min LCB;
  - a FALSIFIED or INCONCLUSIVE verdict outside the gate is ``<skipped>``:
    reported, not judged;
  - RUNNING (the campaign stopped before a verdict: interrupted or a bench
    error) is an ``<error type="NOT_DECIDED">``, never a pass.

Every test case carries its verdict's detail, simulations and min LCB in
``<system-out>``. The input is a summary as ``report.write_report`` writes
it to ``summary.json``.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ..search.campaign import CampaignConfig
from .gate import format_fail_on


def _point(point: Mapping[str, float], config: CampaignConfig, case: str) -> str:
    units = {p.name: p.unit for c in config.cases if c.name == case for p in c.parameters}
    return ", ".join(f"{name}={value:g} {units.get(name, '')}".rstrip()
                     for name, value in point.items())


def _signed(value: float | None) -> str:
    return "n/a" if value is None else f"{value:+.4f}"


def _details(entry: Mapping[str, Any]) -> str:
    return (f"verdict {entry['verdict']}: {entry['detail'] or 'no detail'}\n"
            f"simulations {entry['simulations']} of budget {entry['budget']}, "
            f"min LCB {_signed(entry['min_lcb'])}")


def _outcome(entry: Mapping[str, Any], gate: set[str], config: CampaignConfig,
             run_dir: Path, stopped: str) -> tuple[str, str, str] | None:
    """(element, type, message) of a test case that does not simply pass."""
    verdict = entry["verdict"]
    if verdict == "VERIFIED":
        return None
    if verdict == "RUNNING":
        return ("error", "NOT_DECIDED",
                f"no verdict: the campaign stopped ({stopped}) after "
                f"{entry['simulations']} simulations")
    if verdict == "FALSIFIED":
        ce = entry["counterexample"]
        mcap = "none (direct backend)" if not ce["mcap"] else str(run_dir / ce["mcap"]) + \
            ("" if ce["mcap_exists"] else " (missing)")
        message = (f"counterexample at {_point(ce['point'], config, entry['case'])}: "
                   f"robustness {ce['robustness']:+.4f} < 0 (run {ce['run_id']}); "
                   f"MCAP {mcap}")
    else:
        message = (f"no verdict within the budget of {entry['budget']} simulations; "
                   f"min LCB {_signed(entry['min_lcb'])}")
    if verdict in gate:
        return "failure", verdict, message
    return "skipped", verdict, f"{verdict} (not gated by --fail-on {format_fail_on(gate)}): " \
                               f"{message}"


def junit_xml(summary: Mapping[str, Any], config: CampaignConfig, run_dir: Path,
              fail_on: Iterable[str], *, stopped: str = "") -> bytes:
    """The JUnit XML document (UTF-8) of ``summary``; ``stopped`` says why a
    partial campaign stopped (used in the message of undecided test cases)."""
    gate = set(fail_on)
    run_dir = Path(run_dir).resolve()
    prefix = f"autosim.{summary['campaign']}"
    totals = {"tests": 0, "failures": 0, "errors": 0}
    root = ET.Element("testsuites", name=prefix)
    for case in config.cases:
        entries = [e for e in summary["entries"] if e["case"] == case.name]
        counts = {"tests": len(entries), "failures": 0, "errors": 0, "skipped": 0}
        suite = ET.SubElement(root, "testsuite", name=f"{prefix}.{case.name}")
        properties = ET.SubElement(suite, "properties")
        for name, value in (("fingerprint", summary["fingerprint"]), ("mode", summary["mode"]),
                            ("backend", summary["backend"]),
                            ("fail_on", format_fail_on(gate)),
                            ("partial", str(summary["partial"]).lower()),
                            ("run_dir", str(run_dir))):
            ET.SubElement(properties, "property", name=name, value=str(value))
        for entry in entries:
            testcase = ET.SubElement(suite, "testcase", classname=f"{prefix}.{case.name}",
                                     name=entry["requirement"])
            outcome = _outcome(entry, gate, config, run_dir, stopped or "partial")
            if outcome is not None:
                element, kind, message = outcome
                ET.SubElement(testcase, element, type=kind, message=message).text = message
                counts[{"failure": "failures", "error": "errors"}.get(element, element)] += 1
            ET.SubElement(testcase, "system-out").text = _details(entry)
        for name, value in counts.items():
            suite.set(name, str(value))
        for name in totals:
            totals[name] += counts[name]
    for name, value in totals.items():
        root.set(name, str(value))
    wall = summary["totals"]["wall_time_s"]
    if wall is not None:
        root.set("time", f"{wall:.3f}")
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


__all__ = ["junit_xml"]
