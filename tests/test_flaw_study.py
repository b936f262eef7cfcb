"""The falsification study of flawed CA systems and the batch-efficiency study
(test_manager.studies.falsification, .batch; ``scripts/study.py --flaws`` and
``--workers``), on the synthetic ground truths of tests/test_study.py: the
81-point curve whose ``mission`` dips below zero at θ = 11..15 (5 points) and
whose ``safety``/``colreg`` hold, and the small 2-parameter surface.
"""
from __future__ import annotations

import math

import pytest
from campaign_util import checkout
from test_study import BUDGET, REQUIREMENTS, ROOT, SETTINGS, _dip_truth, _run, _surface_truth

from test_manager.studies import batch, falsification, study
from test_manager.studies import ground_truth as gt
from test_manager.cli import study as study_cli
from test_manager.search.verifier import Verdict

CONFIG = study.StudySettings(settings=SETTINGS, seed=1, seeds=(1, 2, 3), budget=BUDGET)


def _flawed(truth: gt.GroundTruth, ca: str) -> gt.GroundTruth:
    truth.metadata["ca"] = ca
    return truth


# --- falsification -----------------------------------------------------------------------

def test_flaw_pair_reports_the_region_and_every_method():
    pair = falsification.study_pair(_dip_truth(), "mission", CONFIG, "bcmpc:late_reaction")
    assert (pair.n_failing, pair.n_points, pair.truth_verdict) == (5, 81, Verdict.FALSIFIED)
    assert pair.random_expected == pytest.approx(82 / 6)
    assert [m.method for m in pair.methods] == list(falsification.METHODS)
    assert pair.method("raster").to_find == (52.0,)  # θ = 11 is the 52nd point
    truth = study.pair_truth(_dip_truth(), "mission")
    expected = [study.run_order(truth, study.random_order(_dip_truth().case, s), "random", s)
                for s in CONFIG.seeds]
    assert pair.method("random").to_find == tuple(float(r.simulations) for r in expected)
    gp = pair.method("gp")
    assert gp.found == 3 and gp.false_verified == 0 and gp.median < 52
    assert pair.gp_counterexample in truth.violating


def test_a_holding_pair_is_verified_and_never_counted_false():
    pair = falsification.study_pair(_dip_truth(), "safety", CONFIG, "bcmpc:late_reaction")
    assert not pair.falsifiable and math.isinf(pair.random_expected)
    gp = pair.method("gp")
    assert gp.verdicts == {"VERIFIED": 3} and gp.false_verified == 0
    assert math.isinf(gp.median) and gp.within(300) == 0.0
    assert all(0 < n < 81 for n in pair.verified_sims)


def test_summarize_counts_a_verified_verdict_on_a_failing_pair_as_false():
    runs = [study.SearchRun("gp", 1, Verdict.VERIFIED, 20, None),
            study.SearchRun("gp", 2, Verdict.FALSIFIED, 40, 51),
            study.SearchRun("gp", 3, Verdict.INCONCLUSIVE, 3000, None)]
    summary = falsification.summarize(runs, falsifiable=True)
    assert summary.false_verified == 1 and summary.found == 1
    assert summary.to_find == (math.inf, 40.0, math.inf) and math.isinf(summary.median)
    assert summary.within(50) == pytest.approx(1 / 3)
    assert falsification.summarize(runs, falsifiable=False).false_verified == 0


def test_render_names_the_narrowest_region_and_the_false_verified_total():
    pairs = falsification.study_truth(_dip_truth(), CONFIG, "bcmpc:late_reaction")
    text = falsification.render(pairs, CONFIG)
    assert "**False Verified across the whole study: 0** (of 9 GP searches on 3 pairs)" in text
    assert "Narrowest region: late_reaction / case1 / mission, 5 of 81 points (6.17 %)" in text
    assert "| late_reaction | case1 | mission | 5/81 (6.2 %) |" in text
    assert "| late_reaction | case1 | safety | 81 | VERIFIED | VERIFIED 3/3 |" in text


def test_flaws_script_quick_studies_every_variant_file_and_draws_its_counterexample(tmp_path):
    gt.save(_flawed(_dip_truth(), "bcmpc:short_horizon"), tmp_path / "case1-short_horizon.npz")
    gt.save(_flawed(_surface_truth(), "bcmpc:speed_gate"), tmp_path / "case2-speed_gate.npz")
    gt.save(_dip_truth(), tmp_path / "case1.npz")  # the unflawed planner's: not studied
    results = ROOT / "docs" / "RESULTS.md"
    before = results.read_bytes()
    out = tmp_path / "flaws.md"
    result = _run("scripts/study.py", "--flaws", "--quick", "--stride", "1", "--seeds", "3",
                  "--ground-truth", str(tmp_path), "--output", str(out),
                  "--figures", str(tmp_path / "figures"))
    assert result.returncode == 0, result.stderr
    assert "| short_horizon | case1 | mission | 5/81 (6.2 %) |" in result.stdout
    assert "| speed_gate | case2 | safety |" in result.stdout
    assert "| short_horizon | case1 | safety |" in result.stdout  # a holding pair
    assert "**False Verified across the whole study: 0** (of 18 GP searches on 6 pairs)" \
        in result.stdout
    assert "Narrowest region: speed_gate / case2 / safety, 5 of 231 points (2.16 %)" \
        in result.stdout
    assert out.read_text() in result.stdout and results.read_bytes() == before
    # short_horizon's figure pair (case1, mission) has a GP counterexample, re-simulated;
    # speed_gate's (case2, safety) too; nothing else is drawn
    figures = sorted(p.name for p in (tmp_path / "figures").iterdir())
    assert figures == ["flaw_short_horizon.png", "flaw_speed_gate.png"]
    assert (tmp_path / "figures" / figures[0]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_flaws_script_refuses_a_misnamed_file(tmp_path, capsys):
    gt.save(_flawed(_dip_truth(), "bcmpc:late_reaction"), tmp_path / "case1-speed_gate.npz")
    assert study_cli.main(["--flaws", "--quick", "--ground-truth", str(tmp_path),
                           "--output", str(tmp_path / "o.md")], checkout()) == 2
    err = capsys.readouterr().err
    assert "case1-speed_gate.npz holds the ground truth of case 'case1' of CA " \
           "bcmpc:late_reaction; its name should be case1-late_reaction.npz" in err
    assert not (tmp_path / "o.md").exists()


# --- batch efficiency ----------------------------------------------------------------------

@pytest.mark.parametrize("requirement", REQUIREMENTS)
def test_one_worker_is_algorithm_1(requirement):
    truth = _dip_truth()
    run = batch.run_batch(truth, requirement, workers=1, settings=SETTINGS, seed=2, budget=BUDGET)
    sequential = study.run_gp(truth, [requirement], mode="separate", settings=SETTINGS, seed=2,
                              budget=BUDGET).runs[requirement]
    assert (run.verdict, run.counterexample) == (sequential.verdict, sequential.counterexample)
    assert run.simulations == run.told == run.rounds == sequential.simulations


def test_more_workers_same_verdicts_fewer_rounds_and_deterministic():
    truth = _surface_truth()
    for requirement in REQUIREMENTS:
        one = batch.run_batch(truth, requirement, workers=1, settings=SETTINGS, seed=1,
                              budget=BUDGET)
        four = batch.run_batch(truth, requirement, workers=4, settings=SETTINGS, seed=1,
                               budget=BUDGET)
        assert four.verdict is one.verdict
        assert four == batch.run_batch(truth, requirement, workers=4, settings=SETTINGS, seed=1,
                                       budget=BUDGET)
        # at most 4 runs at once: every round ends at most 4 of them
        assert math.ceil(four.simulations / 4) <= four.rounds <= four.simulations
        assert four.told <= four.simulations
        if one.rounds >= 8:
            assert four.rounds < one.rounds


def test_workers_script_quick_table(tmp_path):
    gt.save(_dip_truth(), tmp_path / "case1.npz")
    gt.save(_surface_truth(), tmp_path / "case2.npz")
    out = tmp_path / "batch.md"
    result = _run("scripts/study.py", "--workers", "1,2,4", "--quick", "--stride", "1",
                  "--seeds", "2", "--ground-truth", str(tmp_path), "--output", str(out))
    assert result.returncode == 0, result.stderr
    assert "| case | requirement | verdicts (N = 1) |" in result.stdout
    assert "| case1 | mission | FALSIFIED 2 |" in result.stdout
    assert "**Verdicts different from N = 1's: 0** (of 24 searches at N > 1)" in result.stdout
    assert out.read_text() in result.stdout


def test_workers_script_refuses_a_bad_list(capsys, tmp_path):
    assert study_cli.main(["--workers", "1,x", "--quick", "--output", str(tmp_path / "s.md")],
                          checkout()) == 2
    assert "--workers must be a comma-separated list of integers >= 1, got '1,x'" in \
        capsys.readouterr().err


def test_shared_protocol_with_one_worker_is_the_shared_search():
    truth = _dip_truth()
    runs = batch.run_shared(truth, REQUIREMENTS, workers=1, settings=SETTINGS, seed=2,
                            budget=BUDGET)
    sequential = study.run_gp(truth, REQUIREMENTS, mode="shared", settings=SETTINGS, seed=2,
                              budget=BUDGET).runs
    for requirement in REQUIREMENTS:
        run, alone = runs[requirement], sequential[requirement]
        assert (run.verdict, run.counterexample) == (alone.verdict, alone.counterexample)
        assert run.simulations == run.told == run.rounds == alone.simulations
    four = batch.run_shared(truth, REQUIREMENTS, workers=4, settings=SETTINGS, seed=2,
                            budget=BUDGET)
    assert four == batch.run_shared(truth, REQUIREMENTS, workers=4, settings=SETTINGS, seed=2,
                                    budget=BUDGET)
    assert {r: run.verdict for r, run in four.items()} == \
        {r: run.verdict for r, run in runs.items()}


def test_workers_script_follows_the_campaign_and_counts_the_gate(tmp_path, capsys):
    gt.save(_dip_truth(), tmp_path / "case1.npz")
    campaign = tmp_path / "gated.yaml"  # the default campaign with the validation gate on
    campaign.write_text((ROOT / "campaigns" / "default.yaml").read_text().replace(
        "validation_gate: false", "validation_gate: true"))
    args = ["--workers", "1,2", "--campaign", str(campaign),
            "--quick", "--stride", "1", "--seeds", "2", "--ground-truth", str(tmp_path)]
    assert study_cli.main(args, checkout()) == 2  # --quick needs --output
    assert study_cli.main([a for a in args if a != "--quick"], checkout()) == 2
    assert "--campaign" in capsys.readouterr().err  # never writes another campaign into docs/
    out = tmp_path / "batch.md"
    assert study_cli.main([*args, "--output", str(out)], checkout()) == 0
    text = out.read_text()
    assert "validation gate, calibrated σ, covered resolution; shared protocol, budget 300" in text
    assert f"--campaign {campaign}" in text
    assert "| gate fired, seeds (N = 1 / 2) | mean sims (N = 1 / 2) |" in text
    assert "| case1 | mission | FALSIFIED 2 |" in text
