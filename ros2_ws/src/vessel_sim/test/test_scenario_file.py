"""Scenario files: every initial-state form and behaviour of the schema, expressions,
derived values, vessel parameters, early stop, and where errors point."""
import dataclasses
import math
import textwrap

import numpy as np
import pytest

from scenario_texts import base_scenario
from vessel_sim.core import (ConstantVelocity, EndReason, ManoeuvreChange, RangeBelow,
                             ScenarioFileError, ScriptedManoeuvre, Setpoint, SimEnv, TcpaBelow,
                             VesselParams, WaypointFollower, closest_approach, parse_scenario)
from vessel_sim.core.scenario_file import _VESSEL_FIELDS

BASE = base_scenario("mine")


def build(text, **values):
    spec = parse_scenario(text, "mine.yaml")
    return spec.make(spec.with_defaults(values))


def target_text(initial, behaviour="", extra=""):
    """BASE with one target whose initial block (and behaviour) is given."""
    head = BASE.split("targets:")[0]
    block = "targets:\n  - id: t\n    initial:\n" + textwrap.indent(textwrap.dedent(initial), "      ")
    if behaviour:
        block += "    behaviour:\n" + textwrap.indent(textwrap.dedent(behaviour), "      ")
    return head + extra + block


def line_of(text, fragment):
    return next(i for i, line in enumerate(text.splitlines(), 1) if fragment in line)


def test_relative_and_collision_forms_place_the_targets():
    scenario = build(BASE, theta=30.0, speed=5.0)
    a, b = (o.initial for o in scenario.obstacles)
    # a: at the own ship's keep-course position (1000, 0) at t = 100 s, course 210 deg.
    assert a.course == pytest.approx(math.radians(-150.0))
    assert a.north + 500.0 * math.cos(a.course) == pytest.approx(1000.0, abs=1e-9)
    assert a.east + 500.0 * math.sin(a.course) == pytest.approx(0.0, abs=1e-9)
    approach = closest_approach(scenario.ownship, a)
    assert (approach.tcpa, approach.dcpa) == (pytest.approx(100.0), pytest.approx(0.0, abs=1e-9))
    # b: 1500 m on relative bearing 75 deg, course 270 deg.
    assert (b.north, b.east) == pytest.approx((1500 * math.cos(math.radians(75.0)),
                                               1500 * math.sin(math.radians(75.0))))
    assert b.course == pytest.approx(-math.pi / 2) and b.speed == 5.0
    assert tuple(scenario.parameters.items()) == (("theta", 30.0), ("speed", 5.0))
    assert scenario.obstacle_ids == ("a", "b")
    assert all(isinstance(o.behaviour, ConstantVelocity) for o in scenario.obstacles)


def test_relative_course_and_absolute_positions_follow_the_own_ship():
    text = target_text("type: absolute\nnorth: 500\neast: -300\nrelative_course: 90\n"
                       "speed: 4\n").replace("course: 0\n  speed: 10", "course: 30\n  speed: 10")
    target = build(text).obstacles[0].initial
    assert (target.north, target.east, target.speed) == (500.0, -300.0, 4.0)
    assert target.course == pytest.approx(math.radians(120.0))


@pytest.mark.parametrize("course, speed, cpa, side", [
    (180, 10, 100, "starboard"),   # head-on: +100 passes starboard to starboard
    (180, 10, -100, "port"),
    (270, 10, 150, "starboard"),   # crossing from starboard
    (45, 10 * math.sqrt(2), 80, "ahead"),  # relative motion exactly across the bow
])
def test_signed_cpa_puts_the_target_on_the_stated_side_at_the_stated_time(course, speed, cpa,
                                                                          side):
    text = target_text(f"type: collision\ntime: 100\ncourse: {course}\nspeed: {speed!r}\n"
                       f"cpa: {cpa}\n")
    scenario = build(text)
    own, target = scenario.ownship, scenario.obstacles[0].initial
    approach = closest_approach(own, target)
    assert approach.tcpa == pytest.approx(100.0) and approach.dcpa == pytest.approx(abs(cpa))
    # Relative position at the CPA, in the own ship's frame (own course 000).
    ahead = target.north + 100 * target.speed * math.cos(target.course) - 1000.0
    starboard = target.east + 100 * target.speed * math.sin(target.course)
    if side == "ahead":
        assert (ahead, starboard) == pytest.approx((cpa, 0.0), abs=1e-9)
    else:
        assert math.copysign(1.0, starboard) == (1.0 if side == "starboard" else -1.0)


def test_collision_at_a_given_point_and_from_an_approach_bearing():
    text = target_text("type: collision\ntime: 50\napproach_bearing: 90\nspeed: 6\n"
                       "point: {north: 400, east: 100}\n")
    target = build(text).obstacles[0].initial
    # Comes from the east of the point (bearing 090 from it), so sails west.
    assert (target.north, target.east) == pytest.approx((400.0, 100.0 + 300.0))
    assert target.course == pytest.approx(-math.pi / 2)


def test_scripted_course_and_speed_changes_with_every_trigger():
    behaviour = """\
        type: scripted
        turn_rate: 2 * 1.5
        acceleration: 0.25
        changes:
          - when: {tcpa_below: 40}
            course_change: -theta - 20
          - when: {after_previous: 15}
            speed: speed / 2
          - when: {range_below: 300}
            course_change: 20
            speed: speed
          - when: {at_time: 180}
            speed: 0
        """
    text = target_text("type: relative\nbearing: 0\nrange: 2000\ncourse: 180\nspeed: speed\n",
                       behaviour)
    manoeuvre = build(text, theta=10.0, speed=6.0).obstacles[0].behaviour
    assert manoeuvre == ScriptedManoeuvre((
        ManoeuvreChange(TcpaBelow(40.0), math.radians(-30.0)),
        ManoeuvreChange(manoeuvre.changes[1].trigger, 0.0, speed=3.0),
        ManoeuvreChange(RangeBelow(300.0), math.radians(20.0), speed=6.0),
        ManoeuvreChange(manoeuvre.changes[3].trigger, 0.0, speed=0.0),
    ), math.radians(3.0), 0.25)
    assert type(manoeuvre.changes[1].trigger).__name__ == "AfterPrevious"
    assert manoeuvre.changes[1].trigger.delay == 15.0
    assert manoeuvre.changes[3].trigger.time == 180.0


def test_waypoint_behaviour_and_derived_values():
    extra = "derived:\n  leg: 2 * 250\n  far: leg + 100\n"
    behaviour = """\
        type: waypoints
        waypoints: [[far, 0], [far, leg]]
        turn_rate: 5
        acceptance_radius: 40
        """
    text = target_text("type: absolute\nnorth: 0\neast: 500\ncourse: 0\nspeed: 5\n",
                       behaviour, extra)
    follower = build(text).obstacles[0].behaviour
    assert isinstance(follower, WaypointFollower)
    assert (follower.waypoints_north, follower.waypoints_east) == ((600.0, 600.0), (0.0, 500.0))
    assert (follower.turn_rate, follower.acceptance_radius) == (math.radians(5.0), 40.0)


def test_own_vessel_parameters_early_stop_and_route_speed_reach_the_scenario():
    text = BASE.replace("  speed: 10\n  route:", "  speed: 10\n  vessel: {max_speed: 12, "
                        "max_yaw_rate: 6, length: 10, beam: 3}\n  route:")
    text = text.replace("duration: 200\n", "duration: 200\nearly_stop: {opening_range: 500}\n")
    scenario = build(text)
    assert scenario.vessel.max_speed == 12.0
    assert scenario.vessel.max_yaw_rate == pytest.approx(math.radians(6.0))
    assert (scenario.ownship.length, scenario.ownship.beam) == (10.0, 3.0)
    assert scenario.route.cruise_speed == 10.0  # defaults to the own ship's speed
    assert scenario.early_stop.opening_range == 500.0
    trace = SimEnv().run(scenario, lambda o: Setpoint(0.0, 15.0), "r")
    assert trace.ownship[:, 3].max() == pytest.approx(12.0, abs=1e-6)  # its own top speed


def test_every_vessel_parameter_can_be_set_from_a_file():
    assert set(_VESSEL_FIELDS) == {f.name for f in dataclasses.fields(VesselParams)}


def test_early_stop_from_a_file_ends_the_run_completed():
    text = BASE.replace("duration: 200\n", "duration: 400\nearly_stop: {opening_range: 800}\n")
    text = text.replace("course: 180 + theta, speed: speed}",
                        "course: 180 + theta, speed: speed, cpa: 60}")
    text = text.split("  - id: b")[0]
    trace = SimEnv().run(build(text), lambda o: Setpoint(0.0, 10.0), "r")
    # Passes 60 m abeam at t = 100 s; 800 m apart again at 100 + sqrt(800^2 - 60^2) / 18.
    assert trace.end_reason is EndReason.COMPLETED and "early stop" in trace.detail
    assert trace.t[-1] == pytest.approx(100 + math.sqrt(800**2 - 60**2) / 18, abs=0.5)


def test_errors_name_the_file_line_and_key_path():
    text = BASE.replace("bearing: 45 + theta", "bearing: 45 + thetta")
    with pytest.raises(ScenarioFileError) as error:
        parse_scenario(text, "scenarios/x.yaml")
    line = line_of(text, "thetta")
    assert str(error.value) == (f"scenarios/x.yaml:{line}: targets[1].initial.bearing: "
                                "unknown parameter 'thetta'; declared: theta, speed")
    assert (error.value.line, error.value.path) == (line, "targets[1].initial.bearing")


def test_geometry_is_checked_at_every_build_not_only_at_the_defaults():
    text = BASE.replace("duration: 200\n", "duration: 200\nmin_start_range: 1200\n")
    spec = parse_scenario(text, "mine.yaml")  # b starts 1500 m away at the defaults
    spec.make(spec.defaults())
    with pytest.raises(ScenarioFileError) as error:
        spec.make(spec.with_defaults({"speed": 1.0}))  # a starts 1000 + 100 m ahead
    assert str(error.value).startswith(f"mine.yaml:{line_of(text, '- id: a')}: targets[0]: "
                                       "starts 1100 m from ownship, closer than "
                                       "min_start_range = 1200 m")


def test_a_file_builds_the_same_scenario_every_time():
    spec = parse_scenario(BASE, "mine.yaml")
    first, second = (spec.make({"theta": -12.5, "speed": 9.0}) for _ in range(2))
    assert first.obstacles == second.obstacles and first.ownship == second.ownship
    assert np.array_equal(first.route.waypoints_north, second.route.waypoints_north)
