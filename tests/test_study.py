"""The case study on a ground truth (test_manager.studies.study, .ground_truth) and its scripts.

Synthetic ground truths with known answers: a 1-parameter case on
θ = -40:1:40 (81 points, ℓ = 5) where ``safety`` and ``colreg`` are the same
smooth positive curve and ``mission`` has one narrow dip below zero at
θ = 11..15 (5 points, like the paper's 5 of 2501), and a small
2-parameter case. The scripts run as subprocesses, or their command lines
(``test_manager.cli``) in this process.
"""
from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import campaign_texts as texts
from campaign_util import checkout
from test_manager.studies import ground_truth as gt
from test_manager.studies import study
from test_manager.cli import ground_truth as ground_truth_cli
from test_manager.cli import study as study_cli
from test_manager.search.case import CaseDefinition, ParameterRange
from test_manager.search.verifier import GPSettings, Verdict, latin_hypercube_seeds

ROOT = Path(__file__).resolve().parent.parent
REQUIREMENTS = ("safety", "mission", "colreg")
SETTINGS = GPSettings()  # the paper's Table 4
BUDGET = 3000


def _case1() -> CaseDefinition:
    return CaseDefinition("case1", "case1_radial",
                          (ParameterRange("theta", -40, 40, 1, 5, "deg"),), {}, REQUIREMENTS)


def _case2() -> CaseDefinition:
    return CaseDefinition("case2", "case2_headon_maneuver",
                          (ParameterRange("theta", -20, 20, 2, 6, "deg"),
                           ParameterRange("obstacle_speed", 0, 10, 1, 2, "m/s")), {}, REQUIREMENTS)


def _truth(case: CaseDefinition, rows: dict[str, np.ndarray]) -> gt.GroundTruth:
    truth = gt.GroundTruth.empty(case, REQUIREMENTS, {"code": {"source_digest": "sha256:test"}})
    truth.robustness[:] = np.stack([rows[r] for r in REQUIREMENTS])
    truth.valid[:] = True
    truth.done[:] = True
    truth.end_reason[:] = 0
    truth.samples[:] = 601
    return truth


def _dip_truth() -> gt.GroundTruth:
    theta = _case1().grid[:, 0]
    smooth = 0.6 + 0.2 * np.sin(theta / 10.0)
    dip = 0.6 - np.exp(-0.5 * ((theta - 13.0) / 2.0) ** 2)
    return _truth(_case1(), {"safety": smooth, "mission": dip, "colreg": smooth.copy()})


def _surface_truth() -> gt.GroundTruth:
    grid = _case2().grid
    theta, speed = grid[:, 0], grid[:, 1]
    safety = 0.8 - 1.2 * np.exp(-0.5 * (((theta + 8) / 3.0) ** 2 + ((speed - 7) / 1.5) ** 2))
    mission = 0.5 + 0.02 * speed
    colreg = np.where(theta < 0, -0.5, 0.7)
    return _truth(_case2(), {"safety": safety, "mission": mission, "colreg": colreg})


# --- ground truth: the data and its file --------------------------------------------------

def test_dip_truth_has_the_five_hand_computed_violations():
    pair = study.pair_truth(_dip_truth(), "mission")
    # 0.6 - exp(-(θ-13)²/8) < 0  <=>  |θ - 13| < 2 sqrt(2 ln(5/3)) = 2.02
    assert pair.violating.tolist() == [51, 52, 53, 54, 55]  # θ = 11..15
    assert pair.verdict is Verdict.FALSIFIED and pair.falsifiable
    assert pair.argmin == 53 and pair.minimum == pytest.approx(-0.4)
    assert study.pair_truth(_dip_truth(), "safety").verdict is Verdict.VERIFIED


def test_an_invalid_point_makes_a_clean_truth_inconclusive_and_costs_a_run():
    truth = _dip_truth()
    first = int(latin_hypercube_seeds(truth.case, 1, np.random.default_rng(1))[0])  # GP's seed
    truth.valid[first] = False
    truth.robustness[:, first] = np.nan
    pair = study.pair_truth(truth, "safety")
    assert pair.verdict is Verdict.INCONCLUSIVE and not pair.falsifiable
    run = study.run_order(pair, study.raster_order(truth.case), "raster", None)
    assert (run.verdict, run.simulations) == (Verdict.INCONCLUSIVE, 81)
    search = study.run_gp(truth, ["safety"], mode="separate", settings=SETTINGS, seed=1,
                          budget=BUDGET)
    state = search.states["safety"]
    assert [e.index for e in state.excluded] == [first]  # asked twice, then excluded
    assert search.simulations == search.runs["safety"].simulations == state.n_obs + 2


def test_save_and_load_round_trip_bit_identical(tmp_path):
    truth = _surface_truth()
    path = tmp_path / "case2.npz"
    gt.save(truth, path)
    assert not list(tmp_path.glob("*.tmp"))
    loaded = gt.load(path)
    assert loaded.case == truth.case and loaded.requirements == REQUIREMENTS
    np.testing.assert_array_equal(loaded.robustness, truth.robustness)
    assert loaded.metadata == truth.metadata


def test_a_partial_file_is_refused_unless_asked_for(tmp_path):
    truth = _surface_truth()
    truth.done[5:] = False
    truth.robustness[:, 5:] = np.nan
    gt.save(truth, tmp_path / "p.npz")
    with pytest.raises(gt.GroundTruthError, match="only 5 of 231 points"):
        gt.load(tmp_path / "p.npz")
    assert int(gt.load(tmp_path / "p.npz", require_complete=False).done.sum()) == 5


def test_done_valid_points_must_be_finite():
    truth = _surface_truth()
    truth.robustness[1, 7] = np.nan
    with pytest.raises(gt.GroundTruthError, match="non-finite"):
        dataclasses.replace(truth)


def test_subgrid_keeps_every_nth_value():
    truth = _surface_truth()
    sub = truth.subgrid([2, 3])
    assert sub.case.shape == (11, 4)  # θ -20:4:20, U 0:3:9 (10 dropped: not a whole stride)
    assert sub.case.parameters[1].high == 9
    for index in (0, 17, sub.case.n_points - 1):
        original = truth.case.index_of(sub.case.point(index))
        np.testing.assert_array_equal(sub.robustness[:, index], truth.robustness[:, original])
    with pytest.raises(gt.GroundTruthError, match="one integer >= 1 per parameter"):
        truth.subgrid([2])


# --- brute-force baselines ---------------------------------------------------------------

def test_raster_needs_the_first_violation_index_plus_one_or_all_points():
    truth = _dip_truth()
    mission = study.pair_truth(truth, "mission")
    run = study.run_order(mission, study.raster_order(truth.case), "raster", None)
    assert (run.verdict, run.simulations, run.counterexample) == (Verdict.FALSIFIED, 52, 51)
    safety = study.pair_truth(truth, "safety")
    run = study.run_order(safety, study.raster_order(truth.case), "raster", None)
    assert (run.verdict, run.simulations) == (Verdict.VERIFIED, 81)


def test_random_order_finds_the_dip_at_the_hypergeometric_rate():
    truth = _dip_truth()
    pair = study.pair_truth(truth, "mission")
    runs = [study.run_order(pair, study.random_order(truth.case, s), "random", s)
            for s in range(2000)]
    sims = np.array([r.simulations for r in runs])
    # First hit of K = 5 among N = 81 in a random order: mean (N + 1)/(K + 1) = 13.67.
    assert abs(sims.mean() - 82 / 6) < 4 * sims.std() / math.sqrt(sims.size)
    p10 = study.random_find_probability(81, 5, 10)
    assert p10 == pytest.approx(1 - math.comb(76, 10) / math.comb(81, 10))
    rate = np.mean(sims <= 10)
    assert abs(rate - p10) < 4 * math.sqrt(p10 * (1 - p10) / sims.size)
    assert all(r.counterexample in pair.violating for r in runs)


def test_random_find_probability_small_case_by_hand():
    assert study.random_find_probability(4, 1, 2) == pytest.approx(0.5)  # 1 - C(3,2)/C(4,2)
    assert study.random_find_probability(4, 1, 4) == pytest.approx(1.0)
    assert study.random_find_probability(4, 1, 99) == pytest.approx(1.0)


def test_orders_are_permutations_and_seeded():
    case = _case2()
    a, b = study.random_order(case, 3), study.random_order(case, 3)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, study.random_order(case, 4))
    lhs = study.lhs_then_random_order(case, 3, 10)
    np.testing.assert_array_equal(np.sort(lhs), np.arange(case.n_points))
    expected = latin_hypercube_seeds(case, 10, np.random.default_rng((3, 2)))
    np.testing.assert_array_equal(lhs[:10], expected)
    with pytest.raises(study.StudyError, match="permutation"):
        study.run_order(study.pair_truth(_surface_truth(), "safety"), a[:-1], "random", 3)


def test_summarize_counts_rates_and_correctness():
    pair = study.pair_truth(_dip_truth(), "mission")
    runs = [study.SearchRun("random", s, Verdict.FALSIFIED, n, 51)
            for s, n in enumerate((40, 60, 200, 500))]
    summary = study.summarize(runs, pair)
    assert summary.median == 130 and (summary.low, summary.high) == (40, 500)
    assert summary.find_rate == {50: 0.25, 100: 0.5, 300: 0.75, 1000: 1.0}
    assert summary.correct == 1.0 and summary.verdicts == {"FALSIFIED": 4}
    assert summary.exact_mean == pytest.approx(82 / 6)
    wrong = study.summarize([study.SearchRun("gp", 1, Verdict.VERIFIED, 20, None)], pair)
    assert wrong.correct == 0.0 and wrong.find_rate[1000] == 0.0 and wrong.exact_mean is None


# --- the GP verifier on the ground truth --------------------------------------------------

def test_gp_falsifies_the_dip_long_before_raster_and_verifies_the_smooth_curve():
    truth = _dip_truth()
    search = study.run_gp(truth, REQUIREMENTS, mode="separate", settings=SETTINGS, seed=1,
                          budget=BUDGET)
    mission, safety = search.runs["mission"], search.runs["safety"]
    assert mission.verdict is Verdict.FALSIFIED
    assert mission.counterexample in study.pair_truth(truth, "mission").violating
    assert mission.simulations < 52  # raster's count
    assert safety.verdict is Verdict.VERIFIED and safety.simulations < 81
    assert search.simulations == sum(run.simulations for run in search.runs.values())
    assert search.states["safety"].n_obs == safety.simulations


def test_shared_mode_halves_two_identical_requirements_exactly():
    truth = _dip_truth()  # safety and colreg have identical robustness everywhere
    separate = study.run_gp(truth, ["safety", "colreg"], mode="separate", settings=SETTINGS,
                            seed=1, budget=BUDGET)
    shared = study.run_gp(truth, ["safety", "colreg"], mode="shared", settings=SETTINGS,
                          seed=1, budget=BUDGET)
    n = separate.runs["safety"].simulations
    assert separate.runs["colreg"].simulations == n and separate.simulations == 2 * n
    assert shared.simulations == n
    assert shared.runs["safety"].simulations == shared.runs["colreg"].simulations == n


def test_shared_mode_total_is_the_last_decision():
    truth = _dip_truth()
    shared = study.run_gp(truth, REQUIREMENTS, mode="shared", settings=SETTINGS, seed=2,
                          budget=BUDGET, method="gp-shared")
    assert shared.simulations == max(run.simulations for run in shared.runs.values())
    assert shared.runs["mission"].verdict is Verdict.FALSIFIED


def test_study_case_validates_verified_pairs_against_the_truth():
    truth = _dip_truth()
    config = study.StudySettings(settings=SETTINGS, seed=1, seeds=(1, 2, 3), budget=BUDGET)
    result = study.study_case(truth, REQUIREMENTS, config)
    by_name = {pair.truth.requirement: pair for pair in result.pairs}
    assert by_name["mission"].validation is None
    validation = by_name["safety"].validation
    assert validation.reference.errors.size == 81
    model = by_name["safety"].headline_state  # the headline run is seed 1
    assert model.n_obs == by_name["safety"].headline.simulations
    methods = {s.method: s for s in by_name["mission"].methods}
    assert set(methods) == {"gp", "gp-lhs10", "raster", "random", "lhs+random"}
    assert methods["raster"].low == 52 and methods["random"].n_runs == 3
    assert result.modes.separate == sum(p.headline.simulations for p in result.pairs)
    text = study.render([result], {"case1": truth.case}, config)
    assert "| mission (5/81 < 0) | raster | 1 | FALSIFIED | 52 |" in text


def test_study_settings_need_the_headline_seed():
    with pytest.raises(study.StudyError, match="headline seed 7"):
        study.StudySettings(settings=SETTINGS, seed=7, seeds=(1, 2), budget=10)


# --- scripts -----------------------------------------------------------------------------

def _run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)


def test_study_script_quick_on_a_synthetic_truth(tmp_path):
    gt.save(_dip_truth(), tmp_path / "case1.npz")
    gt.save(_surface_truth(), tmp_path / "case2.npz")
    results = ROOT / "docs" / "RESULTS.md"
    before = results.read_bytes() if results.is_file() else None
    out = tmp_path / "study.md"
    result = _run("scripts/study.py", "--quick", "--stride", "1", "--seeds", "3",
                  "--ground-truth", str(tmp_path), "--output", str(out))
    assert result.returncode == 0, result.stderr
    assert "### Headline: our bench beside the paper" in result.stdout
    assert "| mission (5/81 < 0) | raster | 1 | FALSIFIED | 52 |" in result.stdout
    assert "### Shared vs separate" in result.stdout
    assert out.read_text() in result.stdout
    assert (results.read_bytes() if results.is_file() else None) == before


def test_study_script_quick_on_the_committed_ground_truth(tmp_path):
    folder = ROOT / "docs" / "results" / "ground_truth"
    if not all((folder / f"{case}.npz").is_file() for case in ("case1", "case2")):
        pytest.skip("no committed ground truth yet (scripts/ground_truth.py case1 / case2)")
    out = tmp_path / "study.md"
    result = _run("scripts/study.py", "--quick", "--output", str(out))
    assert result.returncode == 0, result.stderr
    for heading in ("### Headline", "### case1", "### case2", "### Statistical validation",
                    "### Shared vs separate"):
        assert heading in result.stdout
    assert out.is_file()


def test_study_script_refuses_quick_without_output(capsys):
    assert study_cli.main(["--quick"], checkout()) == 2
    assert "--quick needs --output" in capsys.readouterr().err


TINY_CAMPAIGN = texts.campaign(
    "tiny", mode="separate", budget=10, requirements=["safety", "mission", "colreg"],
    cases=[texts.radial(-10, 10, 10, 10, name="case1",
                        fixed={"duration": 50, "time_to_collision": 40})])


def test_ground_truth_script_computes_resumes_and_refuses_other_code(tmp_path, capsys):
    campaign = tmp_path / "tiny.yaml"
    campaign.write_text(TINY_CAMPAIGN)
    out = tmp_path / "gt"
    args = ("scripts/ground_truth.py", "case1", "--campaign", str(campaign), "--out", str(out),
            "--workers", "1", "--checkpoint", "1")
    first = _run(*args)
    assert first.returncode == 0, first.stderr
    assert "case1: 3/3 points" in first.stderr
    final = out / "case1.npz"
    truth = gt.load(final)
    assert truth.complete and truth.valid.all() and not (out / "case1.partial.npz").exists()
    assert truth.metadata["sim"] == {"sample_period": 0.5, "ca_period": 1.0}
    assert set(truth.metadata["code"]) == {"commit", "dirty", "source_digest"}
    assert truth.metadata["campaign"]["name"] == "tiny"
    assert truth.metadata["fixed_parameters"]["duration"] == 50
    assert "theta" not in truth.metadata["fixed_parameters"]

    # A partial file with one point done (and a marker value there) is continued.
    in_process = [str(a) for a in args[1:]]
    partial = dataclasses.replace(truth, robustness=truth.robustness.copy(),
                                  done=truth.done.copy(), valid=truth.valid.copy(),
                                  metadata=dict(truth.metadata))
    partial.done[1:] = False
    partial.valid[1:] = False
    partial.robustness[:, 1:] = np.nan
    partial.robustness[0, 0] = 0.123
    gt.save(partial, out / "case1.partial.npz")
    final.unlink()
    assert ground_truth_cli.main(in_process, checkout()) == 0
    assert "1 already done, 2 to simulate" in capsys.readouterr().err
    again = gt.load(final)
    assert again.robustness[0, 0] == 0.123  # not re-simulated
    np.testing.assert_array_equal(again.robustness[:, 1:], truth.robustness[:, 1:])  # deterministic

    # A partial file from other code is refused; --fresh discards it.
    partial.metadata["code"] = {**partial.metadata["code"], "source_digest": "sha256:other"}
    gt.save(partial, out / "case1.partial.npz")
    final.unlink()
    assert ground_truth_cli.main(in_process, checkout()) == 2
    assert "different source_digest" in capsys.readouterr().err
    assert ground_truth_cli.main([*in_process, "--fresh"], checkout()) == 0
    np.testing.assert_array_equal(gt.load(final).robustness, truth.robustness)


def test_ground_truth_and_study_keep_ca_systems_apart(tmp_path, capsys):
    campaign = tmp_path / "tiny.yaml"
    campaign.write_text(TINY_CAMPAIGN)
    out = tmp_path / "gt"
    base = ["case1", "--campaign", str(campaign), "--out", str(out), "--workers", "1"]
    for ca, message in (("bcmpc:nope", "unknown CA system 'bcmpc:nope'; known: bcmpc, "),
                        ("external", "the external CA system runs as the user's own node")):
        assert ground_truth_cli.main([*base, "--ca", ca], checkout()) == 2
        assert message in capsys.readouterr().err
    assert not out.exists()

    late = [*base, "--ca", "bcmpc:late_reaction"]
    assert ground_truth_cli.main(late, checkout()) == 0
    final = out / "case1-late_reaction.npz"
    truth = gt.load(final)
    assert truth.metadata["ca"] == gt.truth_ca(truth) == "bcmpc:late_reaction"
    assert truth.values("safety")[1] < 0  # head-on, seen only inside 150 m: too late
    assert sorted(p.name for p in out.iterdir()) == [final.name]

    # A partial file of another CA system is not continued (nor is a complete one taken).
    partial = dataclasses.replace(truth, done=truth.done.copy(),
                                  metadata={**truth.metadata, "ca": "bcmpc:blind_sector"})
    partial.done[1:] = False
    gt.save(partial, out / "case1-late_reaction.partial.npz")
    final.unlink()
    assert ground_truth_cli.main(late, checkout()) == 2
    assert "different ca" in capsys.readouterr().err
    (out / "case1-late_reaction.partial.npz").unlink()
    gt.save(dataclasses.replace(truth, metadata=partial.metadata), final)
    assert ground_truth_cli.main(late, checkout()) == 2
    assert "is the ground truth of CA bcmpc:blind_sector, not of bcmpc:late_reaction" in \
        capsys.readouterr().err
    # Nor is a complete one of another definition of the case (here its length scale).
    other = dataclasses.replace(truth.case, parameters=tuple(
        dataclasses.replace(p, length_scale=2 * p.length_scale) for p in truth.case.parameters))
    gt.save(dataclasses.replace(truth, case=other), final)
    assert ground_truth_cli.main(late, checkout()) == 2
    assert "was computed for another definition of case 'case1'" in capsys.readouterr().err
    gt.save(dataclasses.replace(truth, metadata=partial.metadata), final)

    study_args = ["--campaign", str(campaign), "--ground-truth", str(out), "--quick",
                  "--stride", "1", "--seeds", "1", "--n-lhs", "1", "--ca", "bcmpc:late_reaction"]
    assert study_cli.main([*study_args, "--output", str(tmp_path / "s.md")], checkout()) == 2
    assert "is the ground truth of CA bcmpc:blind_sector, not of bcmpc:late_reaction" in \
        capsys.readouterr().err
    gt.save(truth, final)
    assert study_cli.main([*study_args, "--output", str(tmp_path / "s.md")], checkout()) == 0
    assert f"`{final}`: CA bcmpc:late_reaction, 3 points" in (tmp_path / "s.md").read_text()
    assert study_cli.main([a for a in study_args if a != "--quick"], checkout()) == 2
    assert "--ca with a variant needs --output" in capsys.readouterr().err


def test_ground_truth_script_rejects_an_unknown_case(tmp_path, capsys):
    campaign = tmp_path / "tiny.yaml"
    campaign.write_text(TINY_CAMPAIGN)
    code = ground_truth_cli.main(["case9", "--campaign", str(campaign),
                                  "--out", str(tmp_path)], checkout())
    assert code == 2 and "has no case 'case9'; its cases: case1" in capsys.readouterr().err


def test_metadata_is_json():
    truth = _surface_truth()
    json.dumps(truth.metadata)
    assert gt.case_from_dict(gt.case_to_dict(truth.case)) == truth.case


def test_stricter_lowers_robustness_and_moves_the_verdict():
    truth = _dip_truth()
    derived = study.stricter(truth, "safety", 0.3, "safety_80m")
    assert derived.requirements == ("safety_80m",) and derived.case.requirements == ("safety_80m",)
    np.testing.assert_allclose(derived.values("safety_80m"), truth.values("safety") - 0.3)
    # 0.6 + 0.2 sin(θ/10) - m < 0  <=>  sin(θ/10) < 5 m - 3: never for m = 0.3,
    # sin(θ/10) < -0.5 for m = 0.5.
    assert study.pair_truth(derived, "safety_80m").verdict is Verdict.VERIFIED
    deeper = study.pair_truth(study.stricter(truth, "safety", 0.5, "s"), "s")
    theta = truth.case.grid[:, 0]
    np.testing.assert_array_equal(deeper.violating, np.flatnonzero(np.sin(theta / 10) < -0.5))
    with pytest.raises(study.StudyError, match="margin"):
        study.stricter(truth, "safety", 0.0, "s")
