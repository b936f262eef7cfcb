"""JUnit XML of campaigns and the CI gate: every verdict kind, validated against the schema.

The schema is Jenkins xUnit plugin's ``junit-10.xsd`` (tests/data/junit/,
see SOURCE.md there), read with ``xmlschema`` (pinned in requirements/test.txt).
Run folders are made with the manager's bookkeeping and a known
robustness function, so each requirement's verdict is known in advance.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import xmlschema

import campaign_texts as texts
from test_manager.analysis.gate import (EXIT_GATE_FAILED, EXIT_OK, GateError, exit_code,
                                        parse_fail_on)
from test_manager.analysis.junit import junit_xml
from test_manager.analysis.report import write_report
from test_manager.analysis.summary import load_summary
from test_manager.orchestration.composition import complete_parameters, load_bench_campaign
from test_manager.runs.session import CampaignSession

XSD = Path(__file__).resolve().parents[4] / "tests" / "data" / "junit" / "junit-10.xsd"

# Three grid points; "safety" is far from violated everywhere (VERIFIED once
# the grid is seen), "mission" is violated (FALSIFIED at once) and "colreg"
# is exactly 0 everywhere, which neither falsifies nor verifies (INCONCLUSIVE
# at the budget).
CAMPAIGN = texts.campaign(
    "gate-test", budget=3, requirements=["safety", "mission", "colreg"],
    cases=[texts.radial(-40, 40, 40, 40)])
ROBUSTNESS = {"safety": 0.9, "mission": -0.25, "colreg": 0.0}


def _run_folder(run_dir: Path, *, max_runs: int | None = None) -> Path:
    run_dir.mkdir(parents=True)
    (run_dir / "campaign.yaml").write_text(CAMPAIGN)
    session = CampaignSession(load_bench_campaign(run_dir / "campaign.yaml"), run_dir,
                              complete_parameters, resume=False)
    while (max_runs is None or len(session.journal.records) < max_runs) \
            and (run := session.next_run()) is not None:
        session.complete(run.run_id, valid=True, robustness=ROBUSTNESS,
                         mcap=run.mcap_path)
    session.close()
    return run_dir


@pytest.fixture(scope="module")
def schema() -> xmlschema.XMLSchema:
    return xmlschema.XMLSchema(str(XSD))


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    run_dir = _run_folder(tmp_path_factory.mktemp("gate") / "run")
    write_report(run_dir, backend="dds", wall_time_s=12.5)
    return run_dir


def _cases(document: bytes) -> dict[str, ET.Element]:
    return {case.get("name"): case for case in ET.fromstring(document).iter("testcase")}


def test_each_verdict_kind_maps_to_its_junit_outcome_and_validates(finished, schema):
    summary = load_summary(finished)
    assert {e["requirement"]: e["verdict"] for e in summary["entries"]} == \
        {"safety": "VERIFIED", "mission": "FALSIFIED", "colreg": "INCONCLUSIVE"}
    config = load_bench_campaign(finished / "campaign.yaml")
    gated = junit_xml(summary, config, finished, parse_fail_on("falsified,inconclusive"))
    schema.validate(gated.decode())
    cases = _cases(gated)
    assert [child.tag for child in cases["safety"]] == ["system-out"]
    failure = cases["mission"].find("failure")
    assert failure.get("type") == "FALSIFIED"
    message = failure.get("message")
    assert "theta=0 deg" in message and "robustness -0.2500" in message
    assert str(finished / "runs" / "radial" / "radial-0001.mcap") + " (missing)" in message
    assert cases["colreg"].find("failure").get("type") == "INCONCLUSIVE"
    root = ET.fromstring(gated)
    assert (root.get("tests"), root.get("failures"), root.get("errors"), root.get("time")) == \
        ("3", "2", "0", "12.500")

    default = junit_xml(summary, config, finished, parse_fail_on("falsified"))
    schema.validate(default.decode())
    skipped = _cases(default)["colreg"].find("skipped")
    assert skipped is not None and "not gated by --fail-on falsified" in skipped.get("message")
    assert _cases(default)["colreg"].find("failure") is None


def test_the_gate_decides_the_exit_code(finished):
    summary = load_summary(finished)
    assert exit_code(summary, parse_fail_on("falsified")) == EXIT_GATE_FAILED
    assert exit_code(summary, parse_fail_on("inconclusive")) == EXIT_GATE_FAILED
    assert exit_code(summary, parse_fail_on("none")) == EXIT_OK
    only_verified = {**summary, "entries": [e for e in summary["entries"]
                                            if e["verdict"] == "VERIFIED"]}
    assert exit_code(only_verified, parse_fail_on("falsified,inconclusive")) == EXIT_OK


@pytest.mark.parametrize("text", ["verified", "falsified,running", "", "falsified,,"])
def test_a_gate_names_only_verdicts_that_can_fail(text):
    with pytest.raises(GateError, match="--fail-on"):
        parse_fail_on(text)


def test_a_partial_campaign_reports_undecided_requirements_as_errors(tmp_path, schema):
    run_dir = _run_folder(tmp_path / "run", max_runs=1)
    write_report(run_dir, backend="dds", stopped="interrupted")
    summary = load_summary(run_dir)
    document = junit_xml(summary, load_bench_campaign(run_dir / "campaign.yaml"), run_dir,
                         parse_fail_on("falsified"), stopped="interrupted")
    schema.validate(document.decode())
    cases = _cases(document)
    assert cases["mission"].find("failure") is not None  # falsified by the first run
    for name in ("safety", "colreg"):
        error = cases[name].find("error")
        assert error.get("type") == "NOT_DECIDED"
        assert "stopped (interrupted) after 1 simulations" in error.get("message")
    assert ET.fromstring(document).find("testsuite/properties/property[@name='partial']"
                                        ).get("value") == "true"


def test_the_schema_rejects_what_ci_servers_reject(schema):
    """The schema is strict enough to fail: a testsuite without its counts is invalid."""
    with pytest.raises(xmlschema.XMLSchemaValidationError):
        schema.validate('<testsuites><testsuite name="x"><testcase name="y"/></testsuite>'
                        '</testsuites>')
