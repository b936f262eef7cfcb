"""Runs with perception and disturbances through the direct backend, and runs without them.

- Without a perception: block nothing changes: committed ground-truth points re-simulate to
  exactly their robustness through the seeded path too, and the perfect tracker with exact
  navigation hands the planner the truth, so its runs are the same bit for bit.
- With noise on, BC-MPC plans on what it perceives: no kinematic field of its input equals
  the truth, while the monitor scores the truth.
- The same run seed gives the same run; another seed another one.
- check_scenario.py refuses a hostile block with one line and exit status 2.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bcmpc_ca.core.planner import BCMPCPlanner
from test_manager.cli import check_scenario
from stl_monitor.core.requirements import requirements_from_spec
from test_manager.studies import ground_truth as gt
from test_manager.orchestration.composition import complete_parameters
from test_manager.orchestration.direct import simulate
from vessel_sim.core import ParamsError, parse_scenario, run_seed

ROOT = Path(__file__).resolve().parent.parent
TRUTH = ROOT / "docs" / "results" / "ground_truth" / "case1.npz"
CASE1 = (ROOT / "scenarios" / "paper" / "case1_radial.yaml").read_text()
COASTAL = CASE1 + "\nperception: {preset: typical_coastal}\nenvironment: {preset: typical_coastal}\n"
REQUIREMENTS = requirements_from_spec(["safety", "mission", "colreg"])
#: A short Case 1 run: the encounter at 60 s, the CA system's manoeuvre and its recovery.
SHORT = {"theta": 60.0, "time_to_collision": 60.0, "duration": 100.0}
#: A brief one: the first 40 s of an encounter at 30 s.
BRIEF = {"theta": 60.0, "time_to_collision": 30.0, "duration": 40.0}


@pytest.fixture(scope="module")
def truth() -> gt.GroundTruth:
    return gt.load(TRUTH)


def test_committed_ground_truth_points_resimulate_exactly_with_a_seed_and_a_perfect_tracker(
        truth):
    """The worst safety point of the committed Case 1 truth (where a changed bit shows
    first; tests/test_scenario_files.py re-simulates it and others without a seed)."""
    requirements = requirements_from_spec(list(truth.requirements))
    perfect = CASE1 + "\nperception: {tracker: {type: perfect}}\n"
    case = truth.case
    index = int(np.nanargmin(truth.values("safety")))
    parameters = complete_parameters(case, {**case.fixed, **dict(zip(
        case.names, map(float, case.grid[index])))})
    committed = list(truth.robustness[:, index])
    seeded = simulate(case.scenario, parameters, requirements, seed=12345,
                      **truth.metadata["sim"])
    perceived = simulate(case.scenario, parameters, requirements, seed=12345,
                         scenario_source=perfect, **truth.metadata["sim"])
    for result in (seeded, perceived):
        assert [result.robustness[r] for r in truth.requirements] == committed
        assert result.samples == truth.samples[index]


def test_a_perfect_tracker_with_exact_navigation_gives_the_truths_trace_bit_for_bit():
    plain = simulate("case1_radial", complete(SHORT), REQUIREMENTS)
    perfect = simulate("case1_radial", complete(SHORT), REQUIREMENTS,
                       scenario_source=CASE1 + "\nperception: {tracker: {type: perfect}}\n")
    for name in ("t_ns", "ownship", "obstacles", "setpoint_requested"):
        assert np.array_equal(getattr(plain.trace, name), getattr(perfect.trace, name)), name
    assert plain.robustness == perfect.robustness


def complete(values: dict[str, float]) -> dict[str, float]:
    from vessel_sim.core import SCENARIOS
    return SCENARIOS["case1_radial"].with_defaults(values)


class RecordingPlanner(BCMPCPlanner):
    """The real planner, keeping what it was given at each decision."""

    def __init__(self) -> None:
        super().__init__()
        self.inputs = []

    def plan_or_fallback(self, ownship, obstacles, *args, **kwargs):
        self.inputs.append((ownship, tuple(obstacles)))
        return super().plan_or_fallback(ownship, obstacles, *args, **kwargs)


def test_with_noise_on_the_planner_gets_no_kinematic_field_of_the_truth():
    planner = RecordingPlanner()
    seed = run_seed(0, "case1", {"theta": 60.0}, 0)
    result = simulate("case1_radial", complete(SHORT), REQUIREMENTS, scenario_source=COASTAL,
                      planner=planner, seed=seed)
    assert result.valid, result.reason
    trace = result.trace
    decisions = np.flatnonzero(trace.setpoint_requested)
    assert len(planner.inputs) == len(decisions) == len(result.perceived) == 100
    tracked = 0
    for (own, obstacles), sample in zip(planner.inputs, decisions):
        true_own = trace.ownship[sample]
        assert all(getattr(own, f) != true_own[i] for i, f in
                   enumerate(("north", "east", "course", "speed", "yaw_rate"))), sample
        true_target = trace.obstacles[sample, 0]
        for track in obstacles:
            tracked += 1
            assert track.id.startswith("track_")
            # The hull is AIS static data (exact) and a constant-velocity track turns at 0,
            # like this target: those two are the truth by design.
            assert all(getattr(track, f) != true_target[i] for i, f in
                       enumerate(("north", "east", "course", "speed"))), sample
    assert tracked >= len(decisions)  # the target is tracked from the first decision on
    # The monitor scored the truth: safety is the true closest range (nu = 100 m).
    offsets = trace.obstacles[:, 0, :2] - trace.ownship[:, :2]
    closest = np.hypot(offsets[:, 0], offsets[:, 1]).min()
    assert result.robustness["safety"] == pytest.approx(
        float(np.clip((closest - 50.0) / 100.0, -1.0, 1.0)), abs=1e-9)


def test_the_same_seed_gives_the_same_run_and_another_seed_another():
    runs = [simulate("case1_radial", complete(BRIEF), REQUIREMENTS, scenario_source=COASTAL,
                     seed=seed)
            for seed in (5, 5, 6)]
    first, again, other = (r.trace for r in runs)
    for name in ("t_ns", "ownship", "obstacles"):
        assert np.array_equal(getattr(first, name), getattr(again, name)), name
    assert runs[0].robustness == runs[1].robustness
    assert not np.array_equal(first.ownship, other.ownship)
    assert runs[0].robustness != runs[2].robustness


def test_a_stochastic_scenario_without_a_seed_is_refused_by_name():
    with pytest.raises(ParamsError, match="is stochastic .* needs the run seed"):
        simulate("case1_radial", complete(SHORT), REQUIREMENTS, scenario_source=COASTAL)


def test_check_scenario_refuses_a_hostile_block_in_one_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(CASE1 + "\nperception:\n  radar: {detection_probability: 1.5}\n")
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "check_scenario.py"),
                             str(path), "--png", str(tmp_path / "out.png")], cwd=tmp_path,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    line = CASE1.count("\n") + 3
    assert result.stderr == (f"check_scenario: {path}:{line}: perception.radar."
                             "detection_probability: 1.5 is not allowed: it must be in [0, 1] "
                             "(at the declared defaults)\n")
    assert result.stdout == "" and not list(tmp_path.glob("*.png"))


def test_check_scenario_describes_and_draws_the_perception_and_the_environment(tmp_path):
    text = CASE1 + ("\nperception: {preset: typical_coastal}\n"
                    "environment:\n  preset: typical_coastal\n"
                    "  wind: {speed: 8, direction: 300, leeway: 0.03}\n")
    spec = parse_scenario(text, "coastal.yaml")
    scenario = spec.make(spec.defaults())
    described = check_scenario.describe(spec, scenario, {})
    for fragment in ("perception: own ship GNSS 1.5 m (correlated 60 s)",
                     "AIS on obstacle_0: class A, MMSI 257000001",
                     "radar: 40-2000 m, a scan every 2 s, P_D 0.95, 5 clutter/scan",
                     "tracker: Kalman (q 0.15 m^2/s^3, gate 0.99, confirm 3 of 4",
                     "current: 0.5 m/s setting towards 090.0 deg, varying by 0.05 m/s and 5 deg",
                     "wind: 8 m/s from 300.0 deg, leeway 0.03, 0.03",
                     "stochastic: each run draws from its seed"):
        assert fragment in described, described
    assert "perception: none" in check_scenario.describe(spec, parse_scenario(
        CASE1, "case1.yaml").make(spec.defaults()), {})
    png = tmp_path / "coastal.png"
    check_scenario.write_png(scenario, png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
