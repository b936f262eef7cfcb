"""The flawed variants' switches: perception limits, the mirrored Rule 14, the registry.

Each switch is checked on a hand-made geometry against the unflawed planner;
that every variant is *caught* by the bench is tests/test_flaws_caught.py.
"""

import math
import re

import numpy as np
import pytest

from bcmpc_ca.core.colreg import ObstacleArrays
from bcmpc_ca.core.config import BCMPCConfig
from bcmpc_ca.core.perception import TrackHistory, perceive, visible
from bcmpc_ca.core.planner import BCMPCPlanner, PlannerInputError
from bcmpc_ca.core.variants import (UNFLAWED, VARIANTS, UnknownVariantError, make_planner,
                                    variant_config)

from bcmpc_closed_loop import Obstacle, Ship, collision_course_obstacle, run_encounter

ROUTE = ([-1000.0, 20000.0], [0.0, 0.0])
SPEED = 10.0


def _at_bearings(bearings_deg, ranges_m):
    """Obstacles at these relative bearings [deg] and ranges [m] from a ship at the
    origin on course 030 (so bearings are not absolute directions), all at 10 m/s."""
    bearing = np.radians(np.asarray(bearings_deg, dtype=float)) + math.radians(30.0)
    ranges = np.asarray(ranges_m, dtype=float)
    ones = np.ones_like(ranges)
    return ObstacleArrays(ranges * np.cos(bearing), ranges * np.sin(bearing), 0.5 * ones,
                          10.0 * ones, 8.45 * ones, 2.71 * ones)


@pytest.mark.parametrize("field, value, message", [
    ("detection_range", 0.0, "detection_range must be > 0"),
    ("detection_range", math.nan, "detection_range must be finite or inf"),
    ("detection_range", -math.inf, "detection_range must be finite or inf"),
    ("blind_sector_deg", (20.0,), "blind_sector_deg must be () or a tuple (from, to)"),
    ("blind_sector_deg", [20.0, 100.0], "blind_sector_deg must be () or a tuple (from, to)"),
    ("blind_sector_deg", (20.0, 200.0), "blind_sector_deg must be () or a tuple (from, to)"),
    ("blind_sector_deg", (-180.0, 180.0), "blind_sector_deg must span more than 0"),
    ("obstacle_prediction", "ballistic", "obstacle_prediction must be one of "
                                         "'constant_velocity', 'stationary'"),
    ("head_on_passing_side", "either", "head_on_passing_side must be one of 'port', "
                                       "'starboard'"),
    ("max_track_jump", 0.0, "max_track_jump must be > 0"),
    ("max_speed_change", -1.0, "max_speed_change must be > 0"),
    ("distrust_time", -1.0, "distrust_time must be >= 0"),
])
def test_bad_perception_values_raise_naming_the_field(field, value, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        BCMPCConfig(**{field: value})


def test_defaults_see_every_obstacle_exactly_as_given():
    obstacles = _at_bearings([0.0, 90.0, -170.0, 180.0], [10.0, 1e4, 300.0, 5e5])
    seen = perceive(0.0, 0.0, math.radians(30.0), obstacles, BCMPCConfig())
    for name in ("north", "east", "course", "speed", "length", "beam"):
        np.testing.assert_array_equal(getattr(seen, name), getattr(obstacles, name))


def test_detection_range_hides_farther_obstacles():
    obstacles = _at_bearings([0.0, 0.0, 45.0], [149.0, 151.0, 150.0])
    assert visible(0.0, 0.0, math.radians(30.0), obstacles,
                   BCMPCConfig(detection_range=150.0)).tolist() == [True, False, True]


@pytest.mark.parametrize("sector, hidden", [
    ((20.0, 100.0), [False, True, True, True, False, False]),
    ((170.0, -170.0), [False, False, False, False, True, True]),   # across the stern
])
def test_blind_sector_hides_relative_bearings_from_the_course(sector, hidden):
    bearings = [10.0, 21.0, 60.0, 99.0, 175.0, -175.0]
    seen = visible(0.0, 0.0, math.radians(30.0), _at_bearings(bearings, [500.0] * 6),
                   BCMPCConfig(blind_sector_deg=sector))
    assert (~seen).tolist() == hidden


def test_stationary_prediction_zeroes_speed_only():
    obstacles = _at_bearings([0.0], [500.0])
    seen = perceive(0.0, 0.0, 0.0, obstacles, BCMPCConfig(obstacle_prediction="stationary"))
    assert seen.speed.tolist() == [0.0] and seen.course.tolist() == obstacles.course.tolist()


def test_an_unseen_obstacle_is_planned_for_as_if_it_were_absent():
    own = Ship(0.0, 0.0, 0.0, SPEED)
    threat = collision_course_obstacle(60.0, SPEED, SPEED, 60.0)
    blind = BCMPCPlanner(BCMPCConfig(blind_sector_deg=(20.0, 100.0)))
    decision = blind.plan(own, [threat], *ROUTE, SPEED)
    assert decision.chosen == BCMPCPlanner().plan(own, [], *ROUTE, SPEED).chosen
    assert "1 of 1 obstacles not seen" in decision.detail
    assert BCMPCPlanner().plan(own, [threat], *ROUTE, SPEED).chosen != decision.chosen


def _track_at(t: float, north_offset: float = 0.0, speed: float = SPEED) -> ObstacleArrays:
    """One track heading south from 1000 m north at ``speed`` [m/s], at time ``t`` [s]
    (``north_offset`` [m]: off where constant velocity puts it)."""
    return ObstacleArrays(np.array([1000.0 - SPEED * t + north_offset]), np.array([0.0]),
                          np.array([math.pi]), np.array([speed]), np.array([8.45]),
                          np.array([2.71]))


def test_perfect_tracks_pass_the_plausibility_checks():
    config = BCMPCConfig(max_track_jump=0.01, max_speed_change=0.01, distrust_time=10.0)
    history = TrackHistory()
    for t in np.arange(0.0, 30.0, 1.0):
        read = history.apply(float(t), ["track_1"], _track_at(float(t)), config)
        assert read.size == 1 and read.speed[0] == SPEED


def test_a_track_that_jumps_is_unseen_for_the_distrust_time():
    config = BCMPCConfig(max_track_jump=3.0, distrust_time=10.0)
    history = TrackHistory()
    seen = [history.apply(float(t), ["track_1"],
                          _track_at(float(t), 4.0 if t >= 5 else 0.0), config).size
            for t in range(30)]
    # the jump at t = 5 s; after it the track is consistent again, and trusted at 15 s
    assert seen == [1] * 5 + [0] * 10 + [1] * 15
    # a 2.9 m jump passes a 3 m gate
    history.reset()
    assert [history.apply(float(t), ["track_1"], _track_at(float(t), 2.9 if t >= 5 else 0.0),
                          config).size for t in range(10)] == [1] * 10


def test_a_track_whose_speed_changes_is_predicted_at_rest_for_the_distrust_time():
    config = BCMPCConfig(max_speed_change=0.2, distrust_time=10.0)
    history = TrackHistory()
    speeds = [float(history.apply(float(t), ["track_1"],
                                  _track_at(float(t), speed=SPEED + (0.3 if t == 5 else 0.0)),
                                  config).speed[0]) for t in range(20)]
    # changed at 5 s (+0.3) and back at 6 s (-0.3): at rest until 16 s
    assert speeds == [SPEED] * 5 + [0.0] * 11 + [SPEED] * 4


def test_a_new_id_has_no_history_and_the_planner_needs_the_time_and_ids():
    config = BCMPCConfig(max_track_jump=3.0, distrust_time=10.0)
    history = TrackHistory()
    history.apply(0.0, ["track_1"], _track_at(0.0), config)
    assert history.apply(1.0, ["track_2"], _track_at(1.0, 100.0), config).size == 1
    planner = BCMPCPlanner(config)
    own = Ship(0.0, 0.0, 0.0, SPEED)
    with pytest.raises(PlannerInputError, match="t \\(the decision's time\\) is needed"):
        planner.plan(own, [], *ROUTE, SPEED)
    with pytest.raises(PlannerInputError, match="obstacles\\[0\\] has no track id"):
        planner.plan(own, [Ship(500.0, 0.0, math.pi, SPEED)], *ROUTE, SPEED, t=0.0)
    planner.plan(own, [], *ROUTE, SPEED, t=1.0)
    with pytest.raises(PlannerInputError, match="is not after the previous decision's"):
        planner.plan(own, [], *ROUTE, SPEED, t=1.0)
    planner.reset()
    planner.plan(own, [], *ROUTE, SPEED, t=0.0)


def _passing_side(planner: BCMPCPlanner) -> tuple[float, float]:
    """First course offset [deg] and the obstacle's side at CPA (> 0 starboard) head-on."""
    result = run_encounter(planner, Ship(0.0, 0.0, 0.0, SPEED),
                           [Obstacle(Ship(1000.0, 0.0, math.pi, SPEED))], *ROUTE, SPEED, 120.0)
    offsets = [math.degrees(math.remainder(d.course - d.los_course, 2.0 * math.pi))
               for d in result.decisions]
    first = next(o for o in offsets if abs(o) > 0.5)
    k = int(result.ranges()[0].argmin())
    relative = result.obstacles[0, k] - result.own[k, :2]
    course = float(result.own[k, 2])
    return first, math.cos(course) * relative[1] - math.sin(course) * relative[0]


def test_mirrored_rule_14_turns_to_port_and_passes_starboard_to_starboard():
    turn, side = _passing_side(BCMPCPlanner(BCMPCConfig(head_on_passing_side="starboard")))
    assert turn < 0.0 and side > 0.0
    turn, side = _passing_side(BCMPCPlanner())
    assert turn > 0.0 and side < 0.0


def test_every_variant_is_a_validated_config_that_differs_from_the_planner():
    assert len(VARIANTS) >= 6
    for name, variant in VARIANTS.items():
        assert variant.name == name and variant.flaw
        assert variant.config != BCMPCConfig()
        assert make_planner(name).config is variant.config
    assert variant_config(UNFLAWED) == BCMPCConfig()


def test_unknown_variant_is_refused_listing_the_known_ones():
    with pytest.raises(UnknownVariantError, match="unknown BC-MPC variant 'late'; known "
                                                  "variants: " + ", ".join(VARIANTS)):
        make_planner("late")
