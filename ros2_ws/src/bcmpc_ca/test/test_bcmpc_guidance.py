"""LOS guidance: cross-track sign, LOS course, waypoint switching, route checks, convergence."""

import math

import numpy as np
import pytest

from bcmpc_ca.core.config import BCMPCConfigError
from bcmpc_ca.core.guidance import LOSGuidance, Route, RouteError, wrap_angle
from bcmpc_ca.core.planner import BCMPCPlanner

from bcmpc_closed_loop import Ship, step_own_ship


def test_cross_track_is_positive_to_starboard_eq31():
    route = Route.from_waypoints([0.0, 1000.0], [0.0, 0.0])      # heading north
    segment = route.segment(0)
    assert segment.angle == 0.0
    assert float(segment.cross_track(100.0, 30.0)) == pytest.approx(30.0)    # east = starboard
    east_route = Route.from_waypoints([0.0, 0.0], [0.0, 1000.0])  # heading east
    assert float(east_route.segment(0).cross_track(-40.0, 10.0)) == pytest.approx(40.0)  # south


def test_los_course_points_back_to_the_path():
    guidance = LOSGuidance(lookahead=200.0, acceptance_radius=50.0)
    route = Route.from_waypoints([0.0, 5000.0], [0.0, 0.0])
    out = guidance.update(0.0, 200.0, route)
    # 200 m to starboard with a 200 m lookahead: steer 45 deg to port.
    assert out.cross_track == pytest.approx(200.0)
    assert out.course == pytest.approx(-math.pi / 4)
    assert guidance.update(0.0, -200.0, route).course == pytest.approx(math.pi / 4)


def test_waypoint_switch_by_acceptance_radius_and_by_passing():
    route = Route.from_waypoints([0.0, 1000.0, 1000.0], [0.0, 0.0, 1000.0])
    guidance = LOSGuidance(lookahead=200.0, acceptance_radius=50.0)
    assert guidance.update(900.0, 0.0, route).segment_index == 0
    assert guidance.update(960.0, 0.0, route).segment_index == 1          # inside 50 m
    guidance.reset()
    assert guidance.segment_index == 0
    # Passed the waypoint 200 m to the side, outside the circle: still switches.
    out = guidance.update(1010.0, -200.0, route)
    assert out.segment_index == 1
    assert out.segment.angle == pytest.approx(math.pi / 2)
    # After the last waypoint the last segment is extended.
    assert guidance.update(1000.0, 3000.0, route).segment_index == 1


@pytest.mark.parametrize("north, east, message", [
    ([0.0], [0.0], "at least 2 waypoints"),
    ([0.0, 1.0], [0.0], "same length"),
    ([0.0, math.nan], [0.0, 1.0], "waypoint 1 is not finite"),
    ([0.0, 0.0, 5.0], [0.0, 0.0, 5.0], "segment 0 .* shorter than 1e-06 m"),
])
def test_bad_routes_raise(north, east, message):
    with pytest.raises(RouteError, match=message):
        Route.from_waypoints(north, east)


def test_bad_guidance_parameters_raise():
    with pytest.raises(BCMPCConfigError, match="los_lookahead must be finite and > 0"):
        LOSGuidance(lookahead=0.0, acceptance_radius=50.0)
    with pytest.raises(BCMPCConfigError, match="waypoint_acceptance_radius must be finite"):
        LOSGuidance(lookahead=100.0, acceptance_radius=math.nan)


def test_wrap_angle_range():
    np.testing.assert_allclose(wrap_angle(np.array([math.pi, -math.pi, 3 * math.pi, -2.5 * math.pi])),
                               [math.pi, math.pi, math.pi, -0.5 * math.pi])
    in_range = np.array([0.4, -3.0, 0.1 + 0.2])
    np.testing.assert_array_equal(wrap_angle(in_range), in_range)     # untouched, bit for bit


def test_los_converges_to_straight_route_from_200m_offset():
    """Kinematic own ship (independent autopilot model) following the LOS course."""
    planner = BCMPCPlanner()      # only for its dynamic limits
    guidance = LOSGuidance(lookahead=200.0, acceptance_radius=50.0)
    route = Route.from_waypoints([0.0, 10000.0], [0.0, 0.0])
    ship = Ship(north=0.0, east=200.0, course=0.0, speed=10.0)
    errors = []
    for k in range(int(200.0 / 0.05)):
        out = guidance.update(ship.north, ship.east, route)
        errors.append(out.cross_track)
        step_own_ship(ship, out.course, 10.0, planner, 0.05)
    errors = np.array(errors)
    assert abs(errors[-1]) < 1.0
    assert errors.min() > -5.0                     # no significant overshoot to port
    t_half = np.argmax(errors < 100.0) * 0.05      # halfway in well under a minute
    assert 10.0 < t_half < 40.0
