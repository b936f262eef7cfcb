"""Signals: CPA/TCPA, bearing, cross-track, and per-sample == vectorised exactness."""

import math
from dataclasses import dataclass

import numpy as np
import pytest
from autosim_route import MIN_SEGMENT_LENGTH
from hypothesis import example, given, settings
from hypothesis import strategies as st

from stl_monitor.core.signals import (
    CPA_PASSED_SENTINEL,
    OBSTACLE_SIGNAL_NAMES,
    CrossTrack,
    PlannedRoute,
    RouteError,
    SignalInputError,
    cpa,
    cross_track,
    encounter_signal_arrays,
    range_to,
    relative_bearing_deg,
    relative_heading_deg,
    traffic_signals,
    wrap_180_deg,
    wrap_360_deg,
)

NORTH, EAST, SOUTH, WEST = 0.0, math.pi / 2, math.pi, -math.pi / 2


@dataclass
class Vessel:
    north: float
    east: float
    course: float
    speed: float
    length: float = 8.45
    beam: float = 2.71


def own_cpa(obs_north, obs_east, obs_course, obs_speed, own_course=NORTH, own_speed=5.0):
    """CPA of an obstacle seen from own ship at the origin."""
    d_cpa, t_cpa = cpa(0.0, 0.0, own_course, own_speed, obs_north, obs_east, obs_course, obs_speed)
    return float(d_cpa), float(t_cpa)


# --- CPA / TCPA against closed-form encounters --------------------------------


def test_head_on_meets_at_half_range():
    # 1000 m apart, closing at 10 m/s: CPA in 100 s, zero miss distance.
    d_cpa, t_cpa = own_cpa(1000.0, 0.0, SOUTH, 5.0)
    assert t_cpa == pytest.approx(100.0)
    assert d_cpa == pytest.approx(0.0, abs=1e-9)


def test_head_on_with_lateral_offset_misses_by_offset():
    d_cpa, t_cpa = own_cpa(1000.0, 30.0, SOUTH, 5.0)
    assert t_cpa == pytest.approx(100.0)
    assert d_cpa == pytest.approx(30.0)


def test_crossing_at_right_angle():
    # Obstacle from port heading east reaches (500, 0) when own ship does.
    assert own_cpa(500.0, -500.0, EAST, 5.0) == pytest.approx((0.0, 100.0), abs=1e-9)
    # 100 m further west: dp = (500, -600), dv = (-5, 5), t = 5500/50 = 110 s,
    # relative position then (-50, -50), so d_cpa = 50*sqrt(2).
    d_cpa, t_cpa = own_cpa(500.0, -600.0, EAST, 5.0)
    assert t_cpa == pytest.approx(110.0)
    assert d_cpa == pytest.approx(50.0 * math.sqrt(2.0))


def test_parallel_same_speed_has_no_relative_motion():
    d_cpa, t_cpa = own_cpa(0.0, 100.0, NORTH, 5.0)
    assert t_cpa == CPA_PASSED_SENTINEL
    assert d_cpa == 100.0  # the range never changes, so it is the CPA distance


def test_both_stationary_is_no_relative_motion():
    d_cpa, t_cpa = own_cpa(30.0, 40.0, NORTH, 0.0, own_speed=0.0)
    assert (d_cpa, t_cpa) == (50.0, CPA_PASSED_SENTINEL)


def test_stationary_obstacle():
    # dv = (-5, 0): t = 300*5/25 = 60 s, passing 40 m abeam.
    d_cpa, t_cpa = own_cpa(300.0, 40.0, NORTH, 0.0)
    assert t_cpa == pytest.approx(60.0)
    assert d_cpa == pytest.approx(40.0)


def test_passed_cpa_gives_sentinel_for_both():
    # Obstacle astern and opening: t = -(-100 * -10)/100 = -10 s < 0.
    assert own_cpa(-100.0, 0.0, SOUTH, 5.0) == (CPA_PASSED_SENTINEL, CPA_PASSED_SENTINEL)


def test_at_cpa_time_is_zero_and_distance_is_range():
    # Stationary obstacle on the starboard beam: dp . dv = 0 exactly.
    d_cpa, t_cpa = own_cpa(0.0, 50.0, NORTH, 0.0)
    assert t_cpa == 0.0
    assert d_cpa == 50.0


def test_range_is_euclidean():
    assert float(range_to(1.0, 2.0, 4.0, 6.0)) == 5.0
    np.testing.assert_array_equal(range_to(0.0, 0.0, [3.0, -6.0], [4.0, 8.0]), [5.0, 10.0])


# --- bearing conventions -------------------------------------------------------


@pytest.mark.parametrize(
    ("obs_north", "obs_east", "expected"),
    [
        (100.0, 0.0, 0.0),  # dead ahead
        (0.0, 100.0, 90.0),  # starboard beam: positive
        (0.0, -100.0, -90.0),  # port beam: negative
        (-100.0, 0.0, 180.0),  # astern
        (-100.0, -0.0, 180.0),  # atan2 gives -180 here; the wrap maps it to +180
        (100.0, -100.0, -45.0),  # port bow
    ],
)
def test_bearing_own_ship_north(obs_north, obs_east, expected):
    assert float(relative_bearing_deg(0.0, 0.0, NORTH, obs_north, obs_east)) == pytest.approx(expected)


def test_bearing_is_relative_to_own_course_and_wrapped():
    # Heading east, an obstacle due north is on the port beam.
    assert float(relative_bearing_deg(0.0, 0.0, EAST, 100.0, 0.0)) == pytest.approx(-90.0)
    # Course -170 deg, obstacle on true bearing 170 deg: 340 deg wraps to -20 deg.
    true_bearing = math.radians(170.0)
    beta = float(relative_bearing_deg(0.0, 0.0, math.radians(-170.0), math.cos(true_bearing), math.sin(true_bearing)))
    assert beta == pytest.approx(-20.0)


def test_bearing_range_is_half_open():
    courses = np.linspace(-4 * math.pi, 4 * math.pi, 2001)
    beta = relative_bearing_deg(0.0, 0.0, courses, 100.0, 30.0)
    assert np.all(beta > -180.0) and np.all(beta <= 180.0)


def test_relative_heading_in_full_circle():
    assert float(relative_heading_deg(math.radians(-10.0), math.radians(10.0))) == pytest.approx(20.0)
    assert float(relative_heading_deg(math.radians(10.0), math.radians(-10.0))) == pytest.approx(340.0)
    assert float(relative_heading_deg(NORTH, SOUTH)) == pytest.approx(180.0)
    assert wrap_360_deg(720.0) == 0.0


def test_wraps_stay_in_range_at_the_last_bits_of_the_boundaries():
    assert wrap_360_deg(-1e-15) == 0.0  # 360 - 1e-15 rounds to 360.0, folded back to 0
    assert wrap_360_deg(-5e-324) == 0.0  # x / 360 underflows to -0
    assert 359.99 < wrap_360_deg(-1e-13) < 360.0
    assert wrap_180_deg(-180.0) == 180.0 and wrap_180_deg(180.0) == 180.0
    # Already in range; x - 180 rounds to -360 here, and unguarded the result was 180.00000000000003.
    just_above = math.nextafter(-180.0, 0.0)
    assert wrap_180_deg(just_above) == just_above
    for centre in (-540.0, -180.0, 0.0, 180.0, 360.0, 540.0):
        x = centre
        for _ in range(200):
            x = math.nextafter(x, -math.inf)
        for _ in range(400):
            assert -180.0 < wrap_180_deg(x) <= 180.0 and 0.0 <= wrap_360_deg(x) < 360.0, x
            x = math.nextafter(x, math.inf)


# --- cross-track error -----------------------------------------------------------


TWO_LEGS = ([0.0, 1000.0, 1000.0], [0.0, 0.0, 1000.0])  # north 1000 m, then east 1000 m


def test_cross_track_sign_is_starboard_positive():
    ct = CrossTrack(*TWO_LEGS)
    assert ct.update(100.0, 25.0) == 25.0  # east of a northbound leg = starboard
    assert ct.update(200.0, -40.0) == -40.0


def test_cross_track_switches_inside_acceptance_radius():
    ct = CrossTrack(*TWO_LEGS, acceptance_radius=50.0)
    assert ct.update(940.0, 0.0) == 0.0 and ct.segment == 0  # 60 m short: still leg 0
    # 40 m short and 30 m east: 50 m from the waypoint -> eastbound leg, 40 m south of it.
    assert ct.update(960.0, 30.0) == pytest.approx(40.0)
    assert ct.segment == 1


def test_cross_track_switches_when_passed_along_track():
    ct = CrossTrack(*TWO_LEGS, acceptance_radius=50.0)
    assert ct.update(900.0, -300.0) == -300.0 and ct.segment == 0
    # Wide of the circle but abeam of the waypoint: along-track 1000 m = leg length.
    assert ct.update(1000.0, -300.0) == pytest.approx(0.0, abs=1e-9)
    assert ct.segment == 1
    # On the east leg, 20 m north of it = port side.
    assert ct.update(1020.0, 400.0) == pytest.approx(-20.0)


def test_cross_track_never_switches_back_and_extends_last_leg():
    ct = CrossTrack(*TWO_LEGS)
    ct.update(1000.0, 10.0)
    assert ct.segment == 1
    assert ct.update(800.0, 10.0) == pytest.approx(200.0)  # south of the east leg, still leg 1
    assert ct.update(1000.0, 5000.0) == pytest.approx(0.0, abs=1e-9)  # beyond the last waypoint
    assert ct.segment == 1


def test_cross_track_can_pass_several_short_legs_in_one_sample():
    ct = CrossTrack([0.0, 10.0, 20.0, 30.0, 30.0], [0.0, 0.0, 0.0, 0.0, 100.0], acceptance_radius=0.0)
    # Along-track past legs 0, 1 and 2 at once; 5 m north of the eastbound last leg = port.
    assert ct.update(35.0, 5.0) == pytest.approx(-5.0)
    assert ct.segment == 3


def test_cross_track_offline_equals_stream_on_two_legs():
    north = np.array([0.0, 500.0, 900.0, 960.0, 1000.0, 1010.0, 980.0])
    east = np.array([5.0, -20.0, -300.0, 30.0, 300.0, 600.0, 900.0])
    ct = CrossTrack(*TWO_LEGS)
    streamed = np.array([ct.update(n, e) for n, e in zip(north, east)])
    offline = cross_track(PlannedRoute(*TWO_LEGS), north, east)
    assert streamed.tobytes() == offline.tobytes()


@st.composite
def route_and_trace(draw):
    count = draw(st.integers(2, 5))
    coordinate = st.floats(-2000.0, 2000.0, allow_nan=False)
    waypoints_n = [draw(coordinate) for _ in range(count)]
    waypoints_e = [draw(coordinate) for _ in range(count)]
    for k in range(1, count):  # a valid route (autosim_route) repeats no waypoint
        if math.hypot(waypoints_n[k] - waypoints_n[k - 1],
                      waypoints_e[k] - waypoints_e[k - 1]) < MIN_SEGMENT_LENGTH:
            waypoints_e[k] += 10.0
    samples = draw(st.integers(1, 60))
    north = [draw(coordinate) for _ in range(samples)]
    east = [draw(coordinate) for _ in range(samples)]
    radius = draw(st.sampled_from([0.0, 50.0, 400.0]))
    return waypoints_n, waypoints_e, radius, np.array(north), np.array(east)


@settings(max_examples=60, deadline=None)
@given(route_and_trace())
def test_cross_track_offline_equals_stream_random(case):
    waypoints_n, waypoints_e, radius, north, east = case
    ct = CrossTrack(waypoints_n, waypoints_e, acceptance_radius=radius)
    streamed = np.array([ct.update(float(n), float(e)) for n, e in zip(north, east)])
    offline = cross_track(PlannedRoute(waypoints_n, waypoints_e, acceptance_radius=radius), north, east)
    assert streamed.tobytes() == offline.tobytes()


@pytest.mark.parametrize(
    ("north", "east", "radius", "match"),
    [
        ([0.0], [0.0], 50.0, "at least 2 waypoints"),
        ([0.0, 1.0], [0.0], 50.0, "same length"),
        ([0.0, 100.0, 100.0], [0.0, 0.0, 0.0], 50.0, r"segment 1 \(waypoints 1 and 2\) is shorter"),
        ([0.0, math.nan], [0.0, 0.0], 50.0, "finite"),
        ([0.0, 100.0], [0.0, 0.0], -1.0, "acceptance_radius"),
    ],
)
def test_bad_route_is_rejected(north, east, radius, match):
    with pytest.raises(RouteError, match=match):
        PlannedRoute(north, east, acceptance_radius=radius)


# --- per-sample path == vectorised path, bit for bit -------------------------------


angle = st.floats(-math.pi, math.pi, allow_nan=False)
speed = st.floats(0.0, 20.0, allow_nan=False)
position = st.floats(-3000.0, 3000.0, allow_nan=False)


@st.composite
def traffic_trace(draw):
    samples = draw(st.integers(1, 30))
    obstacles = draw(st.integers(0, 3))
    own = [Vessel(draw(position), draw(position), draw(angle), draw(speed)) for _ in range(samples)]
    traces = []
    for _ in range(obstacles):
        trace = []
        for vessel in own:
            if draw(st.booleans()) and draw(st.booleans()):
                # Same course and speed as own ship: the dv = 0 branch.
                trace.append(Vessel(draw(position), draw(position), vessel.course, vessel.speed))
            else:
                trace.append(Vessel(draw(position), draw(position), draw(angle), draw(speed)))
        traces.append(trace)
    return own, traces


def column(vessels, name):
    return np.array([getattr(v, name) for v in vessels])


@settings(max_examples=60, deadline=None)
@given(traffic_trace())
@example(([Vessel(0.0, 0.0, 0.0, 0.0)], [[Vessel(0.0, 0.0, -0.0, 0.0)]]))  # found: a -0.0 course
def test_traffic_signals_equal_vectorised_signals_exactly(trace):
    own, obstacle_traces = trace
    route = ([0.0, 1500.0, 1500.0], [0.0, 0.0, 2000.0])
    ct = CrossTrack(*route)
    samples = [traffic_signals(o, [tr[i] for tr in obstacle_traces], ct) for i, o in enumerate(own)]
    own_cols = [column(own, name) for name in ("north", "east", "course", "speed")]
    e_offline = cross_track(PlannedRoute(*route), own_cols[0], own_cols[1])
    assert np.array([s.e for s in samples]).tobytes() == e_offline.tobytes()
    for j, obstacle_trace in enumerate(obstacle_traces):
        obs_cols = [column(obstacle_trace, name) for name in ("north", "east", "course", "speed")]
        arrays = encounter_signal_arrays(*own_cols, *obs_cols)
        for name in OBSTACLE_SIGNAL_NAMES:
            streamed = np.array([getattr(s.obstacles[j], name) for s in samples])
            assert streamed.tobytes() == arrays[name].tobytes(), name
        # The single-purpose functions agree with the bundle.
        d_cpa, t_cpa = cpa(*own_cols, *obs_cols)
        assert d_cpa.tobytes() == arrays["d_cpa"].tobytes()
        assert t_cpa.tobytes() == arrays["t_cpa"].tobytes()
        assert range_to(own_cols[0], own_cols[1], obs_cols[0], obs_cols[1]).tobytes() == arrays["d"].tobytes()
        beta = relative_bearing_deg(own_cols[0], own_cols[1], own_cols[2], obs_cols[0], obs_cols[1])
        assert beta.tobytes() == arrays["beta_r"].tobytes()
        assert relative_heading_deg(own_cols[2], obs_cols[2]).tobytes() == arrays["rel_heading"].tobytes()


def test_traffic_signals_values_and_count():
    ct = CrossTrack([0.0, 2000.0], [0.0, 0.0])
    own = Vessel(0.0, 12.0, NORTH, 5.0)
    sample = traffic_signals(own, [Vessel(1000.0, 12.0, SOUTH, 5.0), Vessel(0.0, 112.0, NORTH, 5.0)], ct)
    assert sample.e == 12.0
    head_on, abeam = sample.obstacles
    assert head_on.d == 1000.0 and head_on.t_cpa == pytest.approx(100.0) and head_on.beta_r == 0.0
    assert head_on.rel_heading == pytest.approx(180.0)
    assert (abeam.d, abeam.d_cpa, abeam.t_cpa, abeam.beta_r) == (100.0, 100.0, CPA_PASSED_SENTINEL, 90.0)
    assert traffic_signals(own, [], ct).obstacles == ()


def test_integer_and_numpy_states_take_the_float_path():
    own_f, obstacle_f = Vessel(10.0, -20.0, 0.0, 5.0), Vessel(900.0, 40.0, 3.0, 4.0)
    own_i, obstacle_i = Vessel(10, -20, 0, 5), Vessel(np.float64(900.0), np.int64(40), np.float64(3.0), 4)
    route = ([0.0, 2000.0], [0.0, 0.0])
    assert traffic_signals(own_i, [obstacle_i], CrossTrack(*route)) == traffic_signals(
        own_f, [obstacle_f], CrossTrack(*route)
    )


@pytest.mark.parametrize(
    ("own", "obstacle", "match"),
    [
        (Vessel(math.nan, 0.0, 0.0, 1.0), Vessel(0.0, 0.0, 0.0, 1.0), r"ownship\.north = nan"),
        (Vessel(0.0, 0.0, 0.0, 1.0), Vessel(0.0, 0.0, math.inf, 1.0), r"obstacle 0\.course = inf"),
        (Vessel(0.0, 0.0, 0.0, 1.0), Vessel(0.0, 0.0, 0.0, -1.0), r"obstacle 0\.speed = -1\.0"),
        (Vessel(0.0, 0.0, 0.0, 1.0), object(), r"obstacle 0 lacks attribute 'north'"),
        (Vessel(0.0, "x", 0.0, 1.0), Vessel(0.0, 0.0, 0.0, 1.0), r"ownship has a non-numeric state"),
    ],
)
def test_traffic_signals_rejects_bad_vessels(own, obstacle, match):
    with pytest.raises(SignalInputError, match=match):
        traffic_signals(own, [obstacle], CrossTrack([0.0, 1.0], [0.0, 0.0]))


def test_vectorised_rejects_non_finite_and_negative_speed():
    with pytest.raises(SignalInputError, match="obs_north"):
        range_to(0.0, 0.0, [1.0, math.nan], 0.0)
    with pytest.raises(SignalInputError, match="own_speed"):
        cpa(0.0, 0.0, 0.0, -1.0, 1.0, 1.0, 0.0, 1.0)
