"""Scenario files across the bench: the paper's cases from files equal the Python cases
they replace, bit for bit; a three-target Imazu situation runs through BC-MPC and the
monitor; the campaign check builds every corner; check_scenario.py on the command line."""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from stl_monitor.core.requirements import requirements_from_spec
from test_manager.studies import ground_truth as gt
from test_manager.orchestration.composition import check_scenario, complete_parameters
from test_manager.orchestration.direct import simulate
from test_manager.search.case import CampaignError, CaseDefinition, ParameterRange
from vessel_sim.core import (LIBRARY_ENV, SCENARIOS, ConstantVelocity, EndReason,
                             ManoeuvreChange, Obstacle, RangeBelow, Route, Scenario,
                             ScriptedManoeuvre, VesselParams, VesselState,
                             wrap_angle)

ROOT = Path(__file__).resolve().parent.parent
TRUTHS = ROOT / "docs" / "results" / "ground_truth"
CHECK_SCENARIO = ROOT / "scripts" / "check_scenario.py"
HULL = VesselParams()


# --- the Python definitions of the paper's cases that the files replaced ----------
# (vessel_sim/core/scenarios.py before the scenario files, verbatim but for the API
# rename CourseChange -> ManoeuvreChange): the reference the files must reproduce.

def _ownship_and_route(own_speed: float, duration: float) -> tuple[VesselState, Route]:
    ownship = VesselState("ownship", 0.0, 0.0, 0.0, own_speed, 0.0, HULL.length, HULL.beam)
    route = Route(waypoints_north=(0.0, 2.0 * own_speed * duration),
                  waypoints_east=(0.0, 0.0), cruise_speed=own_speed)
    return ownship, route


def reference_case1(p):
    ownship, route = _ownship_and_route(p["own_speed"], p["duration"])
    collision_north, collision_east, time = (p["own_speed"] * p["time_to_collision"], 0.0,
                                             p["time_to_collision"])
    theta = math.radians(p["theta"])
    reach = p["obstacle_speed"] * time
    obstacle = VesselState(
        "obstacle_0", collision_north + reach * math.cos(theta),
        collision_east + reach * math.sin(theta), wrap_angle(math.pi + theta),
        p["obstacle_speed"], 0.0, p["obstacle_length"], p["obstacle_beam"])
    return Scenario("case1_radial", p, ownship, (Obstacle(obstacle, ConstantVelocity()),),
                    route, p["duration"])


def reference_case2(p):
    ownship, route = _ownship_and_route(p["own_speed"], p["duration"])
    manoeuvre = ScriptedManoeuvre(
        changes=(ManoeuvreChange(RangeBelow(p["trigger_range"]), math.radians(p["theta"])),),
        turn_rate=math.radians(p["obstacle_turn_rate"]))
    obstacle = VesselState("obstacle_0", p["start_range"], 0.0, math.pi, p["obstacle_speed"],
                           0.0, p["obstacle_length"], p["obstacle_beam"])
    return Scenario("case2_headon_maneuver", p, ownship, (Obstacle(obstacle, manoeuvre),),
                    route, p["duration"])


REFERENCES = {"case1_radial": reference_case1, "case2_headon_maneuver": reference_case2}


def same_scenario(a: Scenario, b: Scenario) -> bool:
    return (a.name == b.name and dict(a.parameters) == dict(b.parameters)
            and list(a.parameters) == list(b.parameters) and a.ownship == b.ownship
            and a.obstacles == b.obstacles and a.duration == b.duration
            and a.vessel == b.vessel and a.early_stop == b.early_stop
            and np.array_equal(a.route.waypoints_north, b.route.waypoints_north)
            and np.array_equal(a.route.waypoints_east, b.route.waypoints_east)
            and a.route.cruise_speed == b.route.cruise_speed)


@pytest.fixture(scope="module")
def truths() -> dict[str, gt.GroundTruth]:
    return {path.stem: gt.load(path) for path in gt.truth_files(TRUTHS)}


def grid_parameters(truth: gt.GroundTruth, index: int) -> dict[str, float]:
    case = truth.case
    point = {name: float(value) for name, value in zip(case.names, case.grid[index])}
    return complete_parameters(case, {**case.fixed, **point})


def test_paper_case_files_build_the_python_cases_at_every_ground_truth_point(truths):
    assert set(truths) >= {"case1", "case2"}
    # The paper's cases (of every CA system); ground truths of Imazu files have no
    # Python original to compare with.
    for truth in (t for t in truths.values() if t.case.scenario in REFERENCES):
        case, reference = truth.case, REFERENCES[truth.case.scenario]
        spec = SCENARIOS[case.scenario]  # looked up once: a lookup lists the library
        for point in case.grid:
            parameters = spec.with_defaults({**case.fixed, **dict(zip(case.names, point))})
            built = spec.make(parameters)
            assert same_scenario(built, reference(parameters)), (case.name, parameters)


def test_paper_case_files_reproduce_the_committed_robustness_exactly(truths):
    """Four points: per case, the worst point of safety and of colreg (the ones whose
    runs come closest, where a changed bit would show first)."""
    for name in ("case1", "case2"):
        truth = truths[name]
        requirements = requirements_from_spec(list(truth.requirements))
        points = sorted({int(np.nanargmin(truth.values(r))) for r in ("safety", "colreg")})
        for index in points:
            result = simulate(truth.case.scenario, grid_parameters(truth, index), requirements,
                              **truth.metadata["sim"])
            assert result.valid == bool(truth.valid[index]) and result.samples == truth.samples[index]
            assert [result.robustness[r] for r in truth.requirements] == \
                list(truth.robustness[:, index]), (name, index)


def test_a_three_target_imazu_situation_runs_through_bcmpc_and_the_monitor():
    spec = SCENARIOS["imazu_14"]
    requirements = requirements_from_spec(["safety", "mission", "colreg"])
    result = simulate("imazu_14", spec.defaults(), requirements)
    assert result.valid, result.reason
    assert result.trace.obstacle_ids == ("ts1", "ts2", "ts3")
    assert result.trace.obstacles.shape[1:] == (3, 5)
    assert set(result.robustness) == {"safety", "mission", "colreg"}
    assert all(math.isfinite(value) for value in result.robustness.values())
    assert result.end_reason is EndReason.COMPLETED
    # The monitor scored every target: safety (always d > 50 m, nu = 100 m) is the
    # closest any of the three came, over the whole trace.
    offsets = result.trace.obstacles[:, :, :2] - result.trace.ownship[:, None, :2]
    closest = np.hypot(offsets[..., 0], offsets[..., 1]).min(axis=0)
    assert result.robustness["safety"] == pytest.approx(
        float(np.clip((closest.min() - 50.0) / 100.0, -1.0, 1.0)), abs=1e-9)


# --- the campaign check: every corner of the swept box ---------------------------

CORNER_SCENARIO = """\
name: corner
parameters:
  a: {unit: m, range: [0, 100], default: 0, description: shifts the target east}
  b: {unit: m, range: [0, 100], default: 0, description: shifts the target west}
duration: 100
min_start_range: 150
ownship:
  course: 0
  speed: 5
  route: {waypoints: [[0, 0], [1000, 0]]}
targets:
  - initial: {type: absolute, north: 0, east: 200 + 2 * a - 2 * b, course: 0, speed: 1}
"""


def case_over(names: list[str]) -> CaseDefinition:
    parameters = tuple(ParameterRange(n, 0.0, 100.0, 50.0, 10.0, "m") for n in names)
    return CaseDefinition("c", "corner", parameters, {}, ("safety",))


def test_the_campaign_check_builds_the_scenario_at_every_corner(tmp_path, monkeypatch):
    (tmp_path / "corner.yaml").write_text(CORNER_SCENARIO)
    monkeypatch.setenv(LIBRARY_ENV, str(tmp_path))
    # The target starts 200 m east at all-low (a = b = 0) and at all-high (a = b = 100),
    # the two corners checked before; only the corner a = 0, b = 100 puts it on the own ship.
    check_scenario(case_over(["a"]))
    with pytest.raises(CampaignError) as error:
        check_scenario(case_over(["a", "b"]))
    assert error.value.path == "scenario"
    assert error.value.problem.startswith("at the corner a = 0, b = 100 of the swept box: ")
    assert "targets[0]: starts with its hull touching ownship's" in str(error.value)


def test_more_swept_parameters_than_the_corner_cap_are_refused(tmp_path, monkeypatch):
    declared = "".join(f"  p{k}: {{unit: '-', range: [0, 1], default: 0, description: d}}\n"
                       for k in range(11))
    text = CORNER_SCENARIO.replace("parameters:\n", "parameters:\n" + declared)
    (tmp_path / "corner.yaml").write_text(text)
    monkeypatch.setenv(LIBRARY_ENV, str(tmp_path))
    case = CaseDefinition("c", "corner", tuple(ParameterRange(f"p{k}", 0.0, 1.0, 1.0, 1.0, "-")
                                               for k in range(11)), {}, ("safety",))
    with pytest.raises(CampaignError, match=r"parameters: the case sweeps 11 parameters; .* "
                                            r"2\^11 = 2,048 of them, and at most 10 parameters "
                                            r"\(1,024 corners\)"):
        check_scenario(case)


# --- check_scenario.py on the command line ---------------------------------------

def check(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(CHECK_SCENARIO), *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


def test_check_scenario_prints_the_parameters_and_draws_the_geometry(tmp_path):
    png = tmp_path / "pictures" / "imazu_14.png"
    png.parent.mkdir()
    result = check(str(ROOT / "scenarios" / "imazu" / "imazu_14.yaml"), "--set", "t_cpa=120",
                   "--set", "cpa_2=-80", "--png", str(png), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "scenario 'imazu_14' is valid: 3 target(s), duration 270 s" in out
    assert "t_cpa = 120 s  (--set)" in out and "cpa_2 = -80 m  (--set)" in out
    assert "target ts2:" in out and "nominal CPA 80.0 m at t = 120 s" in out
    assert out.endswith(f"picture: {png}\n")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["imazu_14.png", "pictures"]


def test_check_scenario_draws_nothing_unless_asked(tmp_path):
    """Without --png no picture is left behind (e.g. in the repository when run from it)."""
    result = check(str(ROOT / "scenarios" / "imazu" / "imazu_14.yaml"), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "scenario 'imazu_14' is valid" in result.stdout and "picture" not in result.stdout
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("content, args, message", [
    ("name: x\nduration: 10\nownship: {course: 0, speed: 5, route: {waypoints: [[0, 0], "
     "[0, 0]]}}\n", [], ":3: ownship.route.waypoints[1]: waypoint (0, 0) m repeats the one "
                        "before it"),
    (None, ["--set", "t_cpa=1000"], "parameter 't_cpa' = 1000.0 of scenario 'imazu_01' is not "
                                    "allowed: it must be a finite number in [90, 240] s"),
    (None, ["--set", "theta"], "--set theta: expected NAME=VALUE"),
    (None, ["--set", "t_cpa=1e400"], "--set t_cpa=1e400: '1e400' is not a finite number"),
])
def test_check_scenario_refuses_bad_input_in_one_line_without_a_picture(content, args,
                                                                         message, tmp_path):
    path = ROOT / "scenarios" / "imazu" / "imazu_01.yaml"
    if content is not None:
        path = tmp_path / "bad.yaml"
        path.write_text(content)
    result = check(str(path), "--png", str(tmp_path / "out.png"), *args, cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.startswith("check_scenario: ") and message in result.stderr
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert result.stdout == "" and not list(tmp_path.glob("*.png"))
