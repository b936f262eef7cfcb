"""Whole encounters (issue 25): a 10-parameter Imazu case on continuous ranges through
the real simulator, its report (reach, the binomial claim, sensitivities, slices),
campaigns/imazu_full.yaml, and the falsification benchmark's --quick mode.

Real runs on the direct backend with tiny budgets; the search's journal, resume and
replay are tested on synthetic runs in test_manager/test/test_falsifier.py."""
from __future__ import annotations

import json

import yaml

from campaign_util import ROOT, run_cli
from test_manager.cli import falsification_bench, run_campaign
from test_manager.orchestration.composition import load_bench_campaign
from test_manager.search.falsifier import Falsifier

FULL = ROOT / "campaigns" / "imazu_full.yaml"


def test_imazu_full_sweeps_every_parameter_of_four_situations_on_candidates():
    config = load_bench_campaign(FULL)
    assert len(config.cases) >= 4
    for case, search in zip(config.cases, config.build_search().cases):
        assert len(case.parameters) == 10 and not case.gridded
        assert all(isinstance(v, Falsifier) for v in search.verifiers.values())
    assert all(not reach.reachable for reach in config.reach())


def test_a_ten_parameter_case_runs_end_to_end_with_its_claims(tmp_path, capsys):
    data = yaml.safe_load(FULL.read_text())
    # One requirement keeps the report to one figure of slices.
    data.update(campaign="whole_e2e", budget=4, cases=data["cases"][1:2],
                requirements=["safety"])
    data["search"].update(n_init=2)
    campaign = tmp_path / "whole.yaml"
    campaign.write_text(yaml.safe_dump(data))
    code, out, err = run_cli(run_campaign, ["--campaign", str(campaign), "--backend", "direct",
                                            "--out", str(tmp_path / "runs"),
                                            "--fail-on", "none"], capsys)
    assert code == 0, err
    assert "a covered verification at 1.5 length scales needs at least 59,049" in out
    run_dir = next((tmp_path / "runs").iterdir())
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["reach"][0]["floor"] == 59049 and not summary["reach"][0]["reachable"]
    entries = summary["entries"]
    assert {e["verdict"] for e in entries} <= {"FALSIFIED", "INCONCLUSIVE"}
    for entry in entries:
        assert len(entry["sensitivity"]) == 10
        assert any(f.endswith("_slices.png") for f in entry["figures"])
        if entry["verdict"] == "INCONCLUSIVE":
            claim = entry["claim"]
            assert claim["kind"] == "binomial" and claim["delta"] == 0.01
            assert claim["runs"] >= 2 and claim["bound"] == 1 - 0.01 ** (1 / claim["runs"])
    report = (run_dir / "report.md").read_text()
    for section in ("## Reach of a covered verification", "## Sensitivities", "## Worst points"):
        assert section in report
    journal = (run_dir / "journal.jsonl").read_text().splitlines()[1:]
    assert len(journal) == 4
    assert all(len(json.loads(line)["parameters"]) == 10 for line in journal)


def test_the_falsification_benchmark_runs_every_method_in_quick_mode(tmp_path, capsys):
    output = tmp_path / "falsification.md"
    code, out, err = run_cli(falsification_bench, ["--quick", "--output", str(output),
                                                   "--cache", str(tmp_path / "cache")], capsys)
    assert code == 0, err
    text = output.read_text()
    for method in falsification_bench.fb.METHODS:
        assert f"| case1_radial/late_reaction/safety | 2 | {method} | 1/1 |" in text
    assert "Targets" in text
    # A second run is answered from the cache: the same table, no new simulation.
    code, out, _ = run_cli(falsification_bench, ["--quick", "--output", str(output),
                                                 "--cache", str(tmp_path / "cache")], capsys)
    assert code == 0 and "(0 new simulations" in out and "new simulations, 0 CPU s" in out
