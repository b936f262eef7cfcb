"""RunScorer (streamed) against score_trace (offline): exact equality, bookkeeping, errors."""

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stl_monitor.core.colreg import Situation
from stl_monitor.core.online import OnlineResult
from stl_monitor.core.requirements import BUILTIN_REQUIREMENTS, RequirementError, requirement_from_text
from stl_monitor.core.scoring import (RunScorer, ScoringError, minimum_obstacle,
                                      overall_robustness, score_trace, score_trace_by_obstacle,
                                      trace_signals)
from stl_monitor.core.signals import PlannedRoute, SignalInputError

REQUIREMENTS = list(BUILTIN_REQUIREMENTS.values()) + [
    requirement_from_text("approach", "eventually[0, 35] (d <= 400 and abs(e) <= 300)", {"d": 100.0, "e": 400.0}),
]
ROUTE = ([0.0, 1500.0, 1500.0], [0.0, 0.0, 1500.0])


@dataclass
class Vessel:
    north: float
    east: float
    course: float
    speed: float


@dataclass
class Scenario:
    times: np.ndarray
    own: list[Vessel]
    obstacles: list[list[Vessel]]  # per obstacle, per sample

    def arrays(self, vessels):
        return {name: np.array([getattr(v, name) for v in vessels]) for name in ("north", "east", "course", "speed")}

    def stream(self, requirements=REQUIREMENTS, route=ROUTE):
        scorer = RunScorer(requirements, *route)
        online = [
            scorer.update(t, own, [trace[k] for trace in self.obstacles])
            for k, (t, own) in enumerate(zip(self.times, self.own))
        ]
        return scorer, online, scorer.finish()

    def offline(self, requirements=REQUIREMENTS, route=ROUTE, samples=None):
        k = len(self.times) if samples is None else samples
        return score_trace(
            requirements, self.times[:k], self.arrays(self.own[:k]),
            [self.arrays(trace[:k]) for trace in self.obstacles], PlannedRoute(*route),
        )


def simulate(dt, samples, own_speed, own_turn_step, own_turn_deg, encounters):
    """Own ship north from the origin, turning once; obstacles aimed at a collision.

    Each encounter: (relative course [deg], time to collision [s], miss [m], speed [m/s]).
    """
    own = Vessel(0.0, 0.0, 0.0, own_speed)
    obstacles = []
    for theta, ttc, miss, speed in encounters:
        course = math.radians(theta)
        meet_n, meet_e = own_speed * ttc, miss
        obstacles.append(Vessel(meet_n - speed * ttc * math.cos(course), meet_e - speed * ttc * math.sin(course),
                                course, speed))
    own_trace, obstacle_traces = [], [[] for _ in obstacles]
    for k in range(samples):
        own_trace.append(own)
        for trace, vessel in zip(obstacle_traces, obstacles):
            trace.append(vessel)
        course = math.radians(own_turn_deg) if k >= own_turn_step else own.course
        own = Vessel(own.north + dt * own.speed * math.cos(course), own.east + dt * own.speed * math.sin(course),
                     course, own.speed)
        obstacles = [Vessel(v.north + dt * v.speed * math.cos(v.course), v.east + dt * v.speed * math.sin(v.course),
                            v.course, v.speed) for v in obstacles]
    return Scenario(np.arange(samples) * dt, own_trace, obstacle_traces)


HEAD_ON_AND_CROSSING = simulate(
    0.5, 400, 5.0, 120, 35.0, [(180.0, 80.0, -20.0, 5.0), (-90.0, 90.0, 40.0, 6.0), (0.0, 70.0, 10.0, 2.0)]
)


def test_streamed_equals_offline_on_a_three_obstacle_encounter():
    scorer, _, streamed = HEAD_ON_AND_CROSSING.stream()
    assert streamed == HEAD_ON_AND_CROSSING.offline()
    # The encounter exercises the FSM, so the colreg score is not vacuous.
    assert {Situation.HEAD_ON, Situation.GIVE_WAY, Situation.OVERTAKING} <= set(sum(scorer.situations, []))
    assert streamed["colreg"] < 1.0


def test_per_obstacle_values_streamed_and_offline_and_the_obstacle_that_made_the_minimum():
    scenario = HEAD_ON_AND_CROSSING
    scorer = RunScorer(REQUIREMENTS, *ROUTE)
    for k, (t, own) in enumerate(zip(scenario.times, scenario.own)):
        scorer.update(t, own, [trace[k] for trace in scenario.obstacles])
    streamed = scorer.finish_by_obstacle()
    offline = score_trace_by_obstacle(
        REQUIREMENTS, scenario.times, scenario.arrays(scenario.own),
        [scenario.arrays(trace) for trace in scenario.obstacles], PlannedRoute(*ROUTE))
    assert streamed == offline
    assert overall_robustness(streamed) == scenario.offline()
    ids = ("head_on", "crossing", "slow")
    for requirement in REQUIREMENTS:
        values = streamed[requirement.name]
        assert len(values) == (3 if requirement.per_obstacle else 1)
        blamed = minimum_obstacle(requirement, values, ids)
        if requirement.per_obstacle:
            # Scored alone, the blamed obstacle gives the run's value.
            k = ids.index(blamed)
            alone = score_trace([requirement], scenario.times, scenario.arrays(scenario.own),
                                [scenario.arrays(scenario.obstacles[k])], PlannedRoute(*ROUTE))
            assert alone[requirement.name] == min(values)
        else:
            assert blamed is None
    # The three obstacles come closest at different depths, so the blame is not trivial.
    assert len(set(streamed["safety"])) == 3
    with pytest.raises(ScoringError, match="3 per-obstacle values of 'safety' for 2 obstacle ids"):
        minimum_obstacle(REQUIREMENTS[0], streamed["safety"], ids[:2])


def test_online_value_is_the_offline_score_of_the_prefix():
    _, online, streamed = HEAD_ON_AND_CROSSING.stream()
    for k in (1, 2, 57, 160, 161, 300):
        prefix = HEAD_ON_AND_CROSSING.offline(samples=k)
        assert {name: result.value for name, result in online[k - 1].items()} == prefix
    for results in online:
        for name, result in results.items():
            assert result.lower <= result.value <= result.upper
            assert result.lower <= streamed[name] <= result.upper


def test_situation_history_matches_the_offline_fsm():
    scorer, _, _ = HEAD_ON_AND_CROSSING.stream()
    scenario = HEAD_ON_AND_CROSSING
    offline = trace_signals(
        scenario.arrays(scenario.own), [scenario.arrays(t) for t in scenario.obstacles], PlannedRoute(*ROUTE)
    )
    assert [list(history) for history in offline.situations] == scorer.situations
    assert scorer.samples == len(scenario.times) and scorer.times == scenario.times.tolist()


@settings(max_examples=20, deadline=None)
@given(
    dt=st.sampled_from([0.2, 0.5, 1.0]),
    turn_step=st.integers(0, 150),
    turn_deg=st.floats(-90.0, 90.0),
    encounters=st.lists(
        st.tuples(st.floats(-170.0, 170.0), st.floats(20.0, 140.0), st.floats(-150.0, 150.0), st.floats(0.0, 15.0)),
        min_size=0, max_size=3,
    ),
)
def test_streamed_equals_offline_on_random_encounters(dt, turn_step, turn_deg, encounters):
    scenario = simulate(dt, 150, 5.0, turn_step, turn_deg, encounters)
    _, _, streamed = scenario.stream()
    assert streamed == scenario.offline()


def test_no_obstacles_gives_vacuous_per_obstacle_results():
    scenario = simulate(1.0, 20, 5.0, 5, 30.0, [])
    _, online, streamed = scenario.stream()
    assert all(r["safety"] == OnlineResult(1.0, 1.0, 1.0) == r["colreg"] for r in online)
    assert streamed["safety"] == streamed["colreg"] == 1.0
    assert streamed == scenario.offline()


def test_a_rejected_sample_leaves_the_scorer_unchanged():
    scenario = HEAD_ON_AND_CROSSING
    scorer = RunScorer(REQUIREMENTS, *ROUTE)
    for k in range(len(scenario.times)):
        obstacles = [trace[k] for trace in scenario.obstacles]
        if k == 100:
            with pytest.raises(ScoringError, match="not after the previous sample time"):
                scorer.update(scenario.times[k - 1], scenario.own[k], obstacles)
            with pytest.raises(ScoringError, match="has 2 obstacles; the run started with 3"):
                scorer.update(scenario.times[k], scenario.own[k], obstacles[:2])
            with pytest.raises(SignalInputError, match=r"obstacle 1\.speed = nan"):
                scorer.update(scenario.times[k], scenario.own[k], [obstacles[0], Vessel(0.0, 0.0, 0.0, math.nan),
                                                                   obstacles[2]])
        scorer.update(scenario.times[k], scenario.own[k], obstacles)
    assert scorer.finish() == scenario.offline()


def test_lifecycle_errors():
    scorer = RunScorer(REQUIREMENTS, *ROUTE)
    with pytest.raises(ScoringError, match="without samples"):
        scorer.finish()
    scorer.update(0.0, Vessel(0.0, 0.0, 0.0, 1.0), [])
    scorer.finish()
    with pytest.raises(ScoringError, match="after finish"):
        scorer.update(1.0, Vessel(0.0, 0.0, 0.0, 1.0), [])
    with pytest.raises(ScoringError, match="must be finite"):
        RunScorer(REQUIREMENTS, *ROUTE).update(math.inf, Vessel(0.0, 0.0, 0.0, 1.0), [])


def test_requirement_set_is_checked():
    with pytest.raises(RequirementError, match="at least one requirement"):
        RunScorer([], *ROUTE)
    with pytest.raises(RequirementError, match="repeated: safety"):
        RunScorer([BUILTIN_REQUIREMENTS["safety"]] * 2, *ROUTE)


def test_score_trace_rejects_bad_arrays():
    scenario = simulate(1.0, 10, 5.0, 0, 0.0, [(180.0, 50.0, 0.0, 5.0)])
    own = scenario.arrays(scenario.own)
    obstacle = scenario.arrays(scenario.obstacles[0])
    route = PlannedRoute(*ROUTE)
    with pytest.raises(SignalInputError, match="obstacle 0 has no 'speed' array"):
        score_trace(REQUIREMENTS, scenario.times, own, [{k: v for k, v in obstacle.items() if k != "speed"}], route)
    with pytest.raises(SignalInputError, match=r"obstacle 0\['east'\] has shape \(9,\); expected shape \(10,\)"):
        score_trace(REQUIREMENTS, scenario.times, own, [{**obstacle, "east": obstacle["east"][:9]}], route)
    with pytest.raises(SignalInputError, match=r"ownship\['speed'\] contains negative values"):
        score_trace(REQUIREMENTS, scenario.times, {**own, "speed": -own["speed"]}, [], route)
    with pytest.raises(ScoringError, match="times has 9 samples; the vessel arrays have 10"):
        score_trace(REQUIREMENTS, scenario.times[:9], own, [obstacle], route)
