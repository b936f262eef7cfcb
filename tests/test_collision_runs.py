"""Runs that end in a collision: where they end, what they score, what is journaled.

Case 1 at theta = 4 deg with the own ship keeping its course and speed: the
obstacle comes almost head-on and the hulls meet shortly before the 120 s
time to collision. The run ends at the first contact (docs/requirements.md,
"Runs that end early").
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from stl_monitor.core.requirements import BUILTIN_REQUIREMENTS, requirement_from_text
from stl_monitor.core.scoring import RunScorer, score_trace
from stl_monitor.core.signals import PlannedRoute

from test_manager.runs.journal import Journal, RunRecord, read_journal
from vessel_sim.core import SCENARIOS, EndReason, Setpoint, SimEnv, VesselState, hulls_in_contact
from vessel_sim.core import make_scenario

# An event required between 150 and 200 s: after the collision, so its window is empty.
LATE = requirement_from_text("late", "eventually[150, 200] (d >= 50)", {"d": 100.0})
REQUIREMENTS = [BUILTIN_REQUIREMENTS["safety"], LATE]


def keep_course(observation):
    return Setpoint(observation.ownship.course, observation.ownship.speed)


@pytest.fixture(scope="module")
def collision():
    scenario = make_scenario("case1_radial", SCENARIOS["case1_radial"].with_defaults({"theta": 4.0}))
    return scenario, SimEnv().run(scenario, keep_course, "case1-0001")


def _state(row: np.ndarray, hull: VesselState) -> VesselState:
    return VesselState(hull.id, *row.tolist(), hull.length, hull.beam)


def touching_distance(own: VesselState, obstacle: VesselState) -> float:
    """Centre distance [m] at which the hulls touch, the obstacle moved along the line of
    centres (its bearing and both courses kept), by bisection on hulls_in_contact."""
    bearing = math.atan2(obstacle.east - own.east, obstacle.north - own.north)

    def at(distance: float) -> VesselState:
        return VesselState(obstacle.id, own.north + distance * math.cos(bearing),
                           own.east + distance * math.sin(bearing), obstacle.course,
                           obstacle.speed, obstacle.yaw_rate, obstacle.length, obstacle.beam)

    inside, outside = 0.0, 0.5 * (math.hypot(own.length, own.beam)
                                  + math.hypot(obstacle.length, obstacle.beam)) + 1.0
    while outside - inside > 1e-12:
        middle = 0.5 * (inside + outside)
        inside, outside = (middle, outside) if hulls_in_contact(own, at(middle)) \
            else (inside, middle)
    return inside


def test_the_run_ends_with_the_hulls_touching_not_overlapping(collision):
    scenario, trace = collision
    assert trace.end_reason is EndReason.COLLISION
    own = _state(trace.ownship[-1], scenario.ownship)
    obstacle = _state(trace.obstacles[-1, 0], scenario.obstacles[0].initial)
    d_contact = math.hypot(obstacle.north - own.north, obstacle.east - own.east)
    # The contact instant is found to 1 ns; at the ~20 m/s closing speed the hulls
    # then overlap by at most 2e-8 m. (Before: the run ended at t = 120 s, at 0 m.)
    assert hulls_in_contact(own, obstacle)
    assert d_contact == pytest.approx(touching_distance(own, obstacle), abs=1e-7)
    assert 8.45 < d_contact < 8.6  # bow to bow, nearly head-on: about one hull length
    assert 119.5 < trace.t[-1] < 120.0 and trace.t[-1] % 0.5 != 0.0  # off the sample grid
    assert trace.t[-1] == trace.t_ns[-1] / 1e9  # one time base: integer nanoseconds
    # The safety robustness is that of the contact distance: min d is the last sample's.
    final = RunScorer(REQUIREMENTS, scenario.route.waypoints_north,
                      scenario.route.waypoints_east)
    for t, own_row, obstacle_rows in zip(trace.t, trace.ownship, trace.obstacles):
        final.update(float(t), _state(own_row, scenario.ownship),
                     [_state(obstacle_rows[0], scenario.obstacles[0].initial)])
    assert final.finish()["safety"] == pytest.approx((d_contact - 50.0) / 100.0, abs=1e-12)


def test_a_window_past_the_end_of_a_collision_run_scores_minus_one_and_is_journaled(
        collision, tmp_path):
    scenario, trace = collision
    route = scenario.route
    scorer = RunScorer(REQUIREMENTS, route.waypoints_north, route.waypoints_east)
    online = []
    for t, own_row, obstacle_rows in zip(trace.t, trace.ownship, trace.obstacles):
        results = scorer.update(float(t), _state(own_row, scenario.ownship),
                                [_state(obstacle_rows[0], scenario.obstacles[0].initial)])
        online.append([v for name in ("safety", "late") for v in results[name]])
    # The window [150, 200] s holds no sample of a run that ended at ~119.6 s: eventually
    # over an empty set is -inf in STL, clipped to -1 like every value of the scale.
    final = scorer.finish()
    assert final["late"] == -1.0
    assert np.all(np.abs(online) <= 1.0)
    names = ("north", "east", "course", "speed")
    offline = score_trace(REQUIREMENTS, trace.t,
                          dict(zip(names, trace.ownship[:, :4].T)),
                          [dict(zip(names, trace.obstacles[:, 0, :4].T))],
                          PlannedRoute(route.waypoints_north, route.waypoints_east))
    assert offline == final
    with Journal.open(tmp_path / "journal.jsonl", "sha256:test", campaign="test") as journal:
        journal.append(RunRecord(run_id="case1-0001", case="case1", run_key="case1",
                                 parameters={"theta": 4.0}, robustness=final, status="valid",
                                 end_reason="collision", samples=trace.sample_count))
    assert read_journal(tmp_path / "journal.jsonl").records[0].robustness == final
