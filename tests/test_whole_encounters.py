"""Whole encounters (issue 25): a 10-parameter Imazu case on continuous ranges through
the real simulator, its report (reach, the binomial claim, sensitivities, slices),
campaigns/imazu_full.yaml, and the falsification benchmark's --quick mode.

Real runs on the direct backend with tiny budgets, and one over DDS; the search's
journal, resume and replay are tested on synthetic runs in
test_manager/test/test_falsifier.py."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest
import yaml
from rosbags.highlevel import AnyReader

from campaign_util import ROOT, campaign_args, journal, run_cli, run_dir_of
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


def _whole_campaign(tmp_path, name: str, budget: int):
    """Imazu 13 of imazu_full.yaml with ``budget`` runs, two of them the initial
    uniform design; one requirement keeps the report to one figure of slices."""
    data = yaml.safe_load(FULL.read_text())
    data.update(campaign="whole_e2e", budget=budget, cases=data["cases"][1:2],
                requirements=["safety"])
    data["search"].update(n_init=2)
    campaign = tmp_path / name
    campaign.write_text(yaml.safe_dump(data))
    return campaign


def _run(tmp_path, capsys, campaign, out: str, *extra: str):
    code, stdout, err = run_cli(run_campaign, ["--campaign", str(campaign), "--backend", "direct",
                                               "--out", str(tmp_path / out), "--fail-on", "none",
                                               *extra], capsys)
    assert code == 0, err
    run_dir = run_dir_of(stdout)
    return run_dir, stdout, json.loads((run_dir / "summary.json").read_text())["entries"][0]


def test_a_ten_parameter_case_runs_end_to_end_with_its_claims(tmp_path, capsys):
    run_dir, out, entry = _run(tmp_path, capsys, _whole_campaign(tmp_path, "whole.yaml", 4),
                               "runs")
    assert "a covered verification at 1.5 length scales needs at least 59,049" in out
    assert ("imazu_13/safety: the violating fraction is at most 0.9 with confidence 0.99 "
            "(0 of 2 uniform runs violated it)") in out
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["reach"][0]["floor"] == 59049 and not summary["reach"][0]["reachable"]
    # The built-in BC-MPC keeps its distance in these four runs (min ρ about +0.12).
    assert entry["verdict"] == "INCONCLUSIVE" and entry["simulations"] == 4
    # Runs 1-2 are the uniform design, runs 3-4 the trust region's: only the first two
    # are the claim's sample.
    claim = entry["claim"]
    assert claim["kind"] == "binomial" and claim["delta"] == 0.01
    assert claim["runs"] == 2 and claim["violations"] == 0
    assert claim["bound"] == pytest.approx(1 - 0.01 ** (1 / 2), rel=1e-12)
    assert len(entry["sensitivity"]) == 10
    assert any(f.endswith("_slices.png") for f in entry["figures"])
    report = (run_dir / "report.md").read_text()
    for section in ("## Reach of a covered verification", "## Claims", "## Sensitivities",
                    "## Worst points"):
        assert section in report
    assert "| imazu_13 | safety | 10 parameters, uniform | 2 | 0 | 0.01 | 0.9 |" in report
    runs = journal(run_dir)
    assert len(runs) == 4 and all(len(r["parameters"]) == 10 for r in runs)
    # Each trust-region run lies in the box around the lowest robustness before it (side
    # 0.8 of each range at the start; the direct backend runs one at a time).
    ranges = load_bench_campaign(FULL).cases[1].parameters
    for i in (2, 3):
        centre = min(runs[:i], key=lambda r: r["robustness"]["safety"])["parameters"]
        assert all(abs(runs[i]["parameters"][p.name] - centre[p.name])
                   <= 0.4 * (p.high - p.low) + 1e-9 for p in ranges), i

    # A warm start from it: its 4 runs count towards the budget of 6, not towards the
    # claim; the 2 new runs are the next uniform draws (the first two are observed).
    warm_dir, out, warm = _run(tmp_path, capsys, _whole_campaign(tmp_path, "warm.yaml", 6),
                               "warm", "--warm-start", str(run_dir))
    assert f"warm start: 4 runs of {run_dir}" in out
    assert warm["simulations"] == 6 and len(journal(warm_dir)) == 2
    assert not [r for r in journal(warm_dir) if r["parameters"] in
                [r["parameters"] for r in runs]]
    assert warm["verdict"] == "INCONCLUSIVE" and warm["claim"]["runs"] == 2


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
    assert "Generated by `python3 scripts/falsification_bench.py --quick`" in text
    # An output it cannot write is refused before any simulation, in one line.
    code, out, err = run_cli(falsification_bench, ["--quick", "--output", "/proc/none/x.md",
                                                   "--cache", str(tmp_path / "other")], capsys)
    assert code == 2 and err.startswith("falsification_bench.py: --output")
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "other").exists()


@pytest.mark.dds
@pytest.mark.slow
def test_a_ten_parameter_case_over_dds_equals_the_direct_backend(tmp_path):
    """A run of Imazu 13 at real (continuous) values of its ten parameters, through the
    four node processes over DDS: the same point, robustness and samples as in
    process, and its file read by rosbags."""
    campaign = _whole_campaign(tmp_path, "whole.yaml", 1)
    outputs = {}
    for backend in ("dds", "direct"):
        result = subprocess.run([sys.executable, *campaign_args(
            "--campaign", str(campaign), "--out", str(tmp_path / backend), "--fail-on", "none",
            *(["--backend", "direct"] if backend == "direct" else []))],
            cwd=ROOT, capture_output=True, text=True, timeout=600)
        assert result.returncode == 0, result.stdout + result.stderr
        outputs[backend] = run_dir_of(result.stdout)
    runs = {backend: [(r["parameters"], r["robustness"], r["samples"]) for r in journal(folder)]
            for backend, folder in outputs.items()}
    assert runs["dds"] == runs["direct"] and len(runs["dds"]) == 1
    assert all(len(point) == 10 for point, _, _ in runs["dds"])
    for record in journal(outputs["dds"]):
        with AnyReader([outputs["dds"] / record["mcap"]]) as reader:
            assert "/sim/truth" in {c.topic for c in reader.connections}
            assert sum(1 for _ in reader.messages()) > 0


def test_a_stochastic_case_on_continuous_ranges_is_refused(tmp_path, capsys):
    """The candidate search states no claim about a violation probability."""
    text = (ROOT / "campaigns" / "coastal.yaml").read_text()
    old = "theta: {low: -160, high: 160, step: 4, length_scale: 10, unit: deg}"
    assert old in text
    campaign = tmp_path / "coastal.yaml"
    campaign.write_text(text.replace(old, "theta: {low: -160, high: 160, length_scale: 10, "
                                          "unit: deg}").replace("../scenarios/",
                                                                 f"{ROOT}/scenarios/"))
    code, out, err = run_cli(run_campaign, ["--campaign", str(campaign), "--backend", "direct",
                                            "--out", str(tmp_path / "runs")], capsys)
    assert code == 2 and not (tmp_path / "runs").exists()
    assert "cases[0].parameters: a stochastic case is searched on its grid only" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
