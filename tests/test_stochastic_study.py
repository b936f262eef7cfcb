"""The stochastic study (test_manager.studies.stochastic_study) and its script.

Repeated ground truths written here (no simulation): their file format, the
empirical world a study plays on, the baselines, and the script's quick mode.
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import stats
from campaign_util import run_cli
from test_manager.cli import stochastic_study as stochastic_study_cli
from test_manager.search.case import CaseDefinition, ParameterRange
from test_manager.search.claims import NOISE_SHAPE_INFORMATION
from test_manager.search.verifier import Verdict
from test_manager.studies import ground_truth as gt
from test_manager.studies import repeated_truth as rt
from test_manager.studies import stochastic_study as ss
from vessel_sim.core import run_seed

CASE = CaseDefinition("case1", "case1_radial", (ParameterRange("theta", -160, 160, 4, 10, "deg"),),
                      {}, ("safety", "mission"))
REPETITIONS = 6


def synthetic_truth(bad_point: int | None = None) -> rt.RepeatedTruth:
    """Runs ~ N(0.5, 0.05²) of both requirements; at ``bad_point`` one safety run is -0.1."""
    truth = rt.RepeatedTruth.empty(CASE, CASE.requirements, REPETITIONS,
                                   {"campaign_seed": 1, "run_key": "case1", "ca": "bcmpc"})
    rng = np.random.default_rng(0)
    for index in range(CASE.n_points):
        for repetition in range(REPETITIONS):
            values = {r: 0.5 + 0.05 * float(rng.standard_normal()) for r in CASE.requirements}
            if index == bad_point and repetition == 2:
                values["safety"] = -0.1
            truth.record(index, repetition, values, True, 0)
    return truth


def test_a_repeated_truth_round_trips_and_knows_its_seeds(tmp_path):
    truth = synthetic_truth(bad_point=7)
    path = tmp_path / rt.file_name("case1", "bcmpc")
    rt.save(truth, path)
    loaded = rt.load(path)
    np.testing.assert_array_equal(loaded.robustness, truth.robustness)
    assert loaded.repetitions == REPETITIONS and loaded.violations("safety")[7] == 1
    assert loaded.seed(7, 2) == run_seed(1, "case1", CASE.point(7), 2)
    low, high = loaded.violation_interval("safety")
    assert low[7] > 0 and high[7] < 1 and low[0] == 0
    sub = loaded.subgrid(2)
    assert sub.case.n_points == 41 and sub.seed(3, 1) == loaded.seed(6, 1)


def test_the_readers_of_ground_truths_leave_repeated_truths_and_partial_files_out(tmp_path):
    """A repeated truth lives beside the ground truths (docs/results/ground_truth);
    it holds no ``samples``, so a reader of ground truths must not take it for one."""
    rt.save(synthetic_truth(), tmp_path / rt.file_name("case1", "bcmpc"))
    rt.save(synthetic_truth(), tmp_path / rt.file_name("case1", "bcmpc",
                                                       "-repeated.partial.npz"))
    for name in ("case1.npz", "case1.partial.npz", "case1-late_reaction.npz"):
        (tmp_path / name).write_bytes(b"")
    assert [p.name for p in gt.truth_files(tmp_path)] == ["case1-late_reaction.npz",
                                                          "case1.npz"]
    assert [p.name for p in gt.truth_files(tmp_path, "*-*.npz")] == ["case1-late_reaction.npz"]
    with pytest.raises(gt.GroundTruthError, match="not a ground-truth file, it lacks"):
        gt.load(tmp_path / "case1-repeated.npz")


def test_a_partial_repeated_truth_is_refused_unless_asked_for(tmp_path):
    truth = rt.RepeatedTruth.empty(CASE, ("safety",), 3, {"campaign_seed": 1, "run_key": "k"})
    truth.record(0, 0, {"safety": 0.3}, True, 0)
    rt.save(truth, tmp_path / "t.npz")
    with pytest.raises(rt.gt.GroundTruthError, match="1 of 243 runs are done"):
        rt.load(tmp_path / "t.npz")
    assert rt.load(tmp_path / "t.npz", require_complete=False).done.sum() == 1


def test_the_empirical_world_plays_the_recorded_runs_then_draws_from_them():
    world = ss.EmpiricalWorld.of(synthetic_truth(bad_point=7), "safety")
    rng = np.random.default_rng(0)
    assert world.draw(rng, 7, 2) == pytest.approx(-0.1)
    assert world.violation[7] == pytest.approx(1 / REPETITIONS) and world.violation[0] == 0
    later = world.draws(rng, 7, 1000)
    assert later[2] == pytest.approx(-0.1) and set(np.round(later, 6)) <= set(
        np.round(world.runs[7], 6))


def test_the_clopper_pearson_baseline_needs_its_runs_per_point():
    needed = ss.clopper_pearson_runs(CASE.n_points, 0.01)
    level = 1 - 2 * 0.01 / CASE.n_points  # two-sided, so one-sided δ/|P| above
    upper = [stats.binomtest(0, n).proportion_ci(level, method="exact").high
             for n in (needed - 1, needed)]
    assert upper[0] > 0.001 >= upper[1]  # scipy's exact interval: the fewest runs that bound p
    clean = ss.EmpiricalWorld.of(synthetic_truth(), "safety")
    trial = ss.clopper_pearson_trial(clean, CASE.n_points, 0.01, seed=0)
    assert trial.verdict is Verdict.VERIFIED and trial.runs == needed * CASE.n_points
    bad = ss.EmpiricalWorld.of(synthetic_truth(bad_point=3), "safety")
    falsified = ss.clopper_pearson_trial(bad, CASE.n_points, 0.01, seed=0)
    assert falsified.verdict is Verdict.FALSIFIED and falsified.runs == 3 * needed + 3


def test_a_landscape_worst_point_violates_at_twice_p_and_draws_its_noise():
    worlds = {w.name: w for w in ss.landscapes()}
    assert worlds["gaussian"].violation.max() == pytest.approx(2e-3, rel=1e-9)
    assert worlds["heavy"].violation.max() == pytest.approx(2e-3, rel=1e-9)
    assert worlds["safe"].violation.max() < 1e-6 and not worlds["safe"].falsely_verifiable
    isolated = worlds["isolated"]
    assert isolated.violation.max() == pytest.approx(2e-3, rel=1e-9)
    assert np.count_nonzero(isolated.noise_std > 0.05) == 1  # one noisy grid point
    rng = np.random.default_rng(1)
    growing = worlds["growing"]
    worst = int(np.argmax(growing.violation))
    draws = growing.draws(rng, worst, 20_000)
    assert np.mean(draws) == pytest.approx(growing.mean[worst], abs=0.01)
    assert np.std(draws) == pytest.approx(growing.noise_std[worst], rel=0.03)


def test_the_quick_study_writes_both_tables(tmp_path, capsys):
    folder = tmp_path / "truths"
    rt.save(synthetic_truth(bad_point=40), folder / rt.file_name("case1", "bcmpc"))
    output = tmp_path / "stochastic.md"
    code, _, err = run_cli(stochastic_study_cli, ["--quick", "--ground-truth", str(folder),
                                                  "--output", str(output)], capsys)
    assert code == 0, err
    text = output.read_text(encoding="utf-8")
    for name in ("homo", "het+shape", "gaussian", "growing", "heavy", "rare", "safe", "isolated",
                 "per-point Clopper–Pearson", "uniform random, same budget",
                 "case1 bcmpc safety", "case1 bcmpc mission"):
        assert name in text, name


def test_the_study_refuses_bad_arguments(tmp_path, capsys):
    code, _, err = run_cli(stochastic_study_cli, ["--quick"], capsys)
    assert code == 2 and "--quick" in err and "--output" in err
    code, _, err = run_cli(stochastic_study_cli, ["--cost-only", "--ground-truth",
                                                  str(tmp_path), "--output",
                                                  str(tmp_path / "x.md")], capsys)
    assert code == 2 and "no repeated truth" in err
    code, _, err = run_cli(stochastic_study_cli, ["--calibration-only", "--configurations",
                                                  "nope", "--output", str(tmp_path / "x.md")],
                           capsys)
    assert code == 2 and "unknown configuration(s) nope" in err


def test_a_cached_calibration_cell_is_reused_only_for_its_budget_and_grid(tmp_path):
    cache = tmp_path / "cache.json"
    world = [ss.landscapes(stochastic_study_cli.QUICK_CASE)[0].name]
    deltas = [(0.05, 1)]

    def cells(budget, case):
        stochastic_study_cli.calibration_rows(["homo"], deltas, case, budget, cache, world)
        return len(json.loads(cache.read_text(encoding="utf-8")))

    quick = stochastic_study_cli.QUICK_CASE
    assert cells(20, quick) == 1
    assert cells(20, quick) == 1  # the same cell, from the cache
    assert cells(30, quick) == 2  # another budget: computed anew
    finer = CaseDefinition("synthetic", "synthetic",
                           (ParameterRange("theta", -160, 160, 32, 10, "deg"),), {}, ("safety",))
    assert cells(20, finer) == 3  # another grid: computed anew


@pytest.mark.parametrize("option", ["--output", "--cache"])
def test_an_unwritable_output_or_cache_is_refused_before_any_work(option, tmp_path, capsys):
    world = ss.landscapes()[0].name
    args = ["--calibration-only", "--configurations", "homo", "--worlds", world, "--deltas",
            "0.05", "--trials-05", "1", "--budget", "5", "--tail-draws", "1",
            "--output", str(tmp_path / "x.md"), option, "/proc/autosim_nope/x"]
    code, _, err = run_cli(stochastic_study_cli, args, capsys)
    assert code == 2 and f"{option} /proc/autosim_nope/x" in err, err
    assert "calibration homo" not in err  # refused before the first cell



def test_every_tail_design_reaches_the_information_the_verifier_decides_on():
    for name, design in ss.TAIL_DESIGNS.items():
        assert sum((n - 1) ** 2 for n in design) >= NOISE_SHAPE_INFORMATION, name
    with pytest.raises(ValueError, match=r"tail design '10 × 30' has information 8410 < 10000"):
        ss.tail_power(1, designs={"10 × 30": (30,) * 10})
