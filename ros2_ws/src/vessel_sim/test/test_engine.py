"""Run engine: lock-step protocol, end reasons, invalid setpoints, determinism, traces."""
import math
import re
from pathlib import Path

import numpy as np
import pytest

from vessel_sim.core import (SCENARIOS, ConstantVelocity, EarlyStop, EndReason, LockStepError,
                             Obstacle,
                             ParamsError, Route, Scenario, ScenarioError, Setpoint, SimConfig,
                             SimEnv, VesselParams, VesselState, hulls_in_contact, make_scenario)

RUN_EVENT_MSG = Path(__file__).resolve().parents[2] / "autosim_msgs" / "msg" / "RunEvent.msg"
HULL = VesselParams()


def hold_course(observation):
    return Setpoint(observation.ownship.course, observation.ownship.speed)


def case(name, **overrides):
    return make_scenario(name, SCENARIOS[name].with_defaults(overrides))


def scenario_with(obstacles, duration=20.0, own_speed=0.0):
    ownship = VesselState("ownship", 0.0, 0.0, 0.0, own_speed, 0.0, HULL.length, HULL.beam)
    route = Route((0.0, 1000.0), (0.0, 0.0), own_speed)
    return Scenario("custom", {}, ownship, tuple(obstacles), route, duration)


def vessel(name, north, east, course, speed):
    return VesselState(name, north, east, course, speed, 0.0, 8.45, 2.71)


def test_end_reasons_match_the_run_event_message_constants():
    constants = dict(re.findall(r"^uint8 REASON_(\w+) = (\d+)", RUN_EVENT_MSG.read_text(), re.M))
    assert {name: int(value) for name, value in constants.items()} == \
        {reason.name: reason.value for reason in EndReason}


def test_samples_are_on_the_grid_and_every_second_one_requests_a_setpoint():
    env = SimEnv()
    observations = [env.reset(case("case1_radial", theta=150.0, obstacle_speed=0.0), "r1")]
    while not observations[-1].done:
        previous = observations[-1]
        observations.append(env.step(hold_course(previous) if previous.setpoint_requested else None))
    assert [o.sample_index for o in observations] == list(range(len(observations)))
    assert all(o.t_ns == o.sample_index * 500_000_000 and o.t == o.sample_index * 0.5
               for o in observations[:-1])
    # The collision ends the run at the contact instant, inside the last sample period.
    assert observations[-2].t < observations[-1].t < observations[-2].t + 0.5
    assert [o.setpoint_requested for o in observations[:5]] == [True, False, True, False, True]
    final = observations[-1]
    assert final.end_reason is EndReason.COLLISION and not final.setpoint_requested
    assert all(o.end_reason is EndReason.NONE and not o.done for o in observations[:-1])
    assert all(o.run_id == "r1" for o in observations)


def test_completed_run_has_duration_over_sample_period_plus_one_samples():
    scenario = case("case2_headon_maneuver", theta=40.0, duration=60.0)
    trace = SimEnv().run(scenario, hold_course, "r")
    assert trace.end_reason is EndReason.COMPLETED
    assert trace.sample_count == 121 and trace.t[-1] == 60.0
    assert trace.ownship.shape == (121, 5) and trace.obstacles.shape == (121, 1, 5)
    assert trace.obstacle_ids == ("obstacle_0",)
    assert trace.setpoint_requested[0] and not trace.setpoint_requested[-1]


def test_lock_step_misuse_raises():
    env = SimEnv()
    with pytest.raises(LockStepError, match="reset"):
        env.step(None)
    first = env.reset(case("case1_radial"), "r")
    assert first.setpoint_requested
    with pytest.raises(LockStepError, match="requested a setpoint"):
        env.step(None)
    second = env.step(Setpoint(0.0, 10.0))
    assert not second.setpoint_requested
    with pytest.raises(LockStepError, match="did not request"):
        env.step(Setpoint(0.0, 10.0))
    with pytest.raises(LockStepError, match="COMPLETED"):
        env.abort(EndReason.COMPLETED, "no")


def test_setpoint_is_held_between_decisions():
    env = SimEnv()
    env.reset(case("case1_radial", theta=100.0), "r")
    turn = Setpoint(math.radians(90.0), 10.0)
    first = env.step(turn)
    second = env.step(None)  # no new setpoint: the turn command stays in force
    assert 0.0 < first.ownship.course < second.ownship.course
    assert second.ownship.yaw_rate > first.ownship.yaw_rate > 0.0


@pytest.mark.parametrize("setpoint, pieces", [
    (Setpoint(math.nan, 5.0), ["course", "nan"]),
    (Setpoint(math.inf, 5.0), ["course", "inf"]),
    (Setpoint(0.0, math.nan), ["speed", "nan", "[0, 36] m/s"]),
    (Setpoint(0.0, -math.inf), ["speed", "-inf"]),
    (Setpoint(0.0, -0.5), ["speed", "-0.5", "[0, 36] m/s"]),
    (Setpoint(0.0, 40.0), ["speed", "40"]),
    (Setpoint(0.0, "fast"), ["speed", "'fast'", "real number"]),
    (Setpoint("1.5", 5.0), ["course", "'1.5'", "real number"]),
    (Setpoint(0.0, True), ["speed", "True"]),
])
def test_invalid_setpoint_ends_the_run_without_advancing(setpoint, pieces):
    env = SimEnv()
    env.reset(case("case1_radial"), "r")
    env.step(Setpoint(0.0, 10.0))
    requested = env.step(None)
    assert requested.setpoint_requested and requested.sample_index == 2
    final = env.step(setpoint)
    assert final.done and final.end_reason is EndReason.INVALID_SETPOINT
    assert final.sample_index == 2 and final.ownship == requested.ownship
    for piece in pieces:
        assert piece in final.detail
    with pytest.raises(LockStepError):
        env.step(None)


def test_run_with_an_invalid_setpoint_gives_a_trace_without_duplicate_samples():
    answers = iter([Setpoint(0.0, 10.0), Setpoint(0.0, -1.0)])
    trace = SimEnv().run(case("case1_radial"), lambda observation: next(answers), "r")
    assert trace.end_reason is EndReason.INVALID_SETPOINT
    assert trace.sample_count == 3 and list(trace.t) == [0.0, 0.5, 1.0]


@pytest.mark.parametrize("reason", [EndReason.CA_TIMEOUT, EndReason.FAULT, EndReason.ABORTED])
def test_driver_abort_ends_at_the_current_sample(reason):
    env = SimEnv()
    env.reset(case("case1_radial"), "r")
    current = env.step(Setpoint(0.0, 10.0))
    final = env.abort(reason, "no setpoint within 5 s")
    assert final.done and final.end_reason is reason and final.detail == "no setpoint within 5 s"
    assert final.sample_index == current.sample_index == 1 and not final.setpoint_requested


def test_a_collision_ends_at_the_first_contact_with_the_hulls_touching():
    # A 30 m/s obstacle crosses the bow of a stopped own ship. At the sample
    # times (east -7.5 m, +7.5 m) the hulls are clear (contact needs |east| <= 5.58 m,
    # half the length plus half the beam); the integration steps in between
    # would overlap. The run ends where the hulls first touch: east = -5.58 m,
    # t = (37.5 - 5.58) / 30 s, found to 1 ns.
    crossing = vessel("obstacle_0", 0.0, -37.5, math.pi / 2, 30.0)
    env = SimEnv()
    observations = [env.reset(scenario_with([Obstacle(crossing, ConstantVelocity())]), "r")]
    while not observations[-1].done:
        observations.append(env.step(hold_course(observations[-1])
                                     if observations[-1].setpoint_requested else None))
    final = observations[-1]
    touching = 0.5 * (8.45 + 2.71)
    assert final.end_reason is EndReason.COLLISION and final.sample_index == 3
    assert [o.t_ns for o in observations[:-1]] == [0, 500_000_000, 1_000_000_000]
    assert isinstance(final.t_ns, int) and final.t == final.t_ns / 1e9
    assert final.t == pytest.approx((37.5 - touching) / 30.0, abs=2e-9)
    obstacle = final.obstacles[0]
    assert obstacle.east == pytest.approx(-touching, abs=30.0 * 1e-9 + 1e-12)
    # Touching, not overlapping: in contact now, clear 1 ns (3e-8 m of travel) earlier.
    assert hulls_in_contact(final.ownship, obstacle)
    earlier = VesselState("obstacle_0", 0.0, obstacle.east - 30.0 * 1e-9, math.pi / 2, 30.0,
                          0.0, 8.45, 2.71)
    assert not hulls_in_contact(final.ownship, earlier)
    assert f"t = {final.t:.3f} s" in final.detail


def test_initial_contact_ends_the_run_at_reset():
    overlapping = vessel("obstacle_0", 3.0, 0.0, 0.0, 1.0)
    observation = SimEnv().reset(scenario_with([Obstacle(overlapping, ConstantVelocity())]), "r")
    assert observation.done and observation.end_reason is EndReason.COLLISION
    assert observation.sample_index == 0 and not observation.setpoint_requested


def test_obstacle_order_does_not_change_the_motion():
    a = Obstacle(vessel("obstacle_a", 500.0, 0.0, math.pi, 5.0), ConstantVelocity())
    b = Obstacle(vessel("obstacle_b", 0.0, 400.0, -math.pi / 2, 7.0), ConstantVelocity())
    forward = SimEnv().run(scenario_with([a, b], own_speed=3.0), hold_course, "r")
    backward = SimEnv().run(scenario_with([b, a], own_speed=3.0), hold_course, "r")
    assert np.array_equal(forward.obstacles[:, ::-1], backward.obstacles)
    assert np.array_equal(forward.ownship, backward.ownship)


def test_scenario_without_obstacles_has_empty_obstacle_arrays():
    trace = SimEnv().run(scenario_with([], duration=5.0, own_speed=4.0), hold_course, "r")
    assert trace.end_reason is EndReason.COMPLETED
    assert trace.obstacles.shape == (11, 0, 5)
    assert trace.ownship[-1, 0] == pytest.approx(20.0)


def weaving_ca(observation):
    """A state-dependent CA: steer away from the obstacle's bearing, slower when close."""
    own, other = observation.ownship, observation.obstacles[0]
    bearing = math.atan2(other.east - own.east, other.north - own.north)
    distance = math.hypot(other.east - own.east, other.north - own.north)
    return Setpoint(bearing + math.radians(60.0), min(15.0, distance / 60.0))


def test_same_scenario_and_setpoints_give_bit_identical_traces():
    scenario = case("case2_headon_maneuver", theta=-24.0, obstacle_speed=18.0)
    env = SimEnv()
    first = env.run(scenario, weaving_ca, "r")
    second = env.run(scenario, weaving_ca, "r")  # reused engine
    third = SimEnv().run(case("case2_headon_maneuver", theta=-24.0, obstacle_speed=18.0),
                         weaving_ca, "r")
    for other in (second, third):
        for name in ("t", "ownship", "obstacles", "setpoint_requested"):
            assert np.array_equal(getattr(first, name), getattr(other, name))
        assert (other.end_reason, other.detail) == (first.end_reason, first.detail)
    assert np.ptp(first.ownship[:, 2]) > 0.5  # the CA really steered


@pytest.mark.parametrize("kwargs, item", [
    ({"dt": 0.0}, "dt"),
    ({"sample_period": 0.55}, "sample_period"),
    ({"sample_period": 0.25}, "sample_period"),
    ({"sample_period": 4e-10, "ca_period": 4e-10, "dt": 1e-9}, "sample_period"),
    ({"ca_period": 0.75}, "ca_period"),
    ({"ca_period": 0.25}, "ca_period"),
    ({"max_setpoint_speed": math.nan}, "max_setpoint_speed"),
])
def test_bad_configuration_is_rejected_by_name(kwargs, item):
    with pytest.raises(ParamsError, match=item) as refused:
        SimConfig(**kwargs)
    assert refused.value.field == item


@pytest.mark.parametrize("kwargs, item", [
    ({"dt": 0.7, "sample_period": 0.7, "ca_period": 0.7}, "dt = 0.7 s .* < 0.7 s"),
    ({"max_setpoint_speed": 10.0}, "max_setpoint_speed = 10.0 m/s .* max_speed 18"),
])
def test_configuration_that_cannot_simulate_the_scenarios_vessel_is_rejected_at_reset(
        kwargs, item):
    env = SimEnv(SimConfig(**kwargs))
    with pytest.raises(ParamsError, match=item):
        env.reset(case("case1_radial"), "r")


def test_the_engine_simulates_the_scenarios_own_vessel():
    # A slower speed response and a lower top speed: the same 18 m/s demand
    # accelerates the own ship less and saturates at the scenario's max_speed.
    sluggish = VesselParams(max_speed=12.0, speed_time_constant=8.0)
    own = VesselState("ownship", 0.0, 0.0, 0.0, 5.0, 0.0, HULL.length, HULL.beam)
    route = Route((0.0, 1000.0), (0.0, 0.0), 5.0)
    default = Scenario("s", {}, own, (), route, 60.0)
    custom = Scenario("s", {}, own, (), route, 60.0, vessel=sluggish)
    full_ahead = lambda observation: Setpoint(0.0, 18.0)  # noqa: E731
    fast, slow = SimEnv().run(default, full_ahead, "r"), SimEnv().run(custom, full_ahead, "r")
    assert fast.ownship[-1, 3] == pytest.approx(18.0, abs=1e-3)
    assert slow.ownship[-1, 3] == pytest.approx(12.0, abs=1e-2)
    assert slow.ownship[10, 3] < fast.ownship[10, 3]
    # The setpoint limit follows the vessel too: twice its max_speed.
    assert SimEnv().run(custom, lambda o: Setpoint(0.0, 24.5), "r").end_reason \
        is EndReason.INVALID_SETPOINT
    assert SimEnv().run(default, lambda o: Setpoint(0.0, 24.5), "r").end_reason \
        is EndReason.COMPLETED


def test_early_stop_ends_the_run_completed_once_every_obstacle_is_past_and_far():
    # Head-on at 10 + 10 m/s from 1000 m: CPA (a near miss 20 m abeam) at t = 50 s;
    # the range is 290.7 m at t = 64.5 s and 300.7 m at 65 s.
    passing = vessel("obstacle_0", 1000.0, 20.0, math.pi, 10.0)
    own = VesselState("ownship", 0.0, 0.0, 0.0, 10.0, 0.0, HULL.length, HULL.beam)
    scenario = Scenario("s", {}, own, (Obstacle(passing, ConstantVelocity()),),
                        Route((0.0, 5000.0), (0.0, 0.0), 10.0), 300.0,
                        early_stop=EarlyStop(300.0))
    trace = SimEnv().run(scenario, hold_course, "r")
    assert trace.end_reason is EndReason.COMPLETED
    assert trace.t[-1] == 65.0
    assert "early stop at t = 65 s" in trace.detail and "300 m" in trace.detail
    plain = SimEnv().run(Scenario("s", {}, own, scenario.obstacles, scenario.route, 300.0),
                         hold_course, "r")
    assert plain.t[-1] == 300.0 and np.array_equal(plain.ownship[:131], trace.ownship)


def test_custom_periods_change_substeps_and_decision_rate():
    config = SimConfig(dt=0.05, sample_period=0.2, ca_period=0.6)
    assert (config.substeps, config.samples_per_decision) == (4, 3)
    env = SimEnv(config)
    observations = [env.reset(case("case1_radial"), "r")]
    for _ in range(6):
        previous = observations[-1]
        observations.append(env.step(hold_course(previous) if previous.setpoint_requested else None))
    assert [o.setpoint_requested for o in observations] == [True, False, False, True, False, False, True]
    assert observations[-1].t == pytest.approx(1.2, abs=1e-12)


def test_a_scenario_refuses_an_ownship_its_vessel_cannot_be():
    with pytest.raises(ScenarioError, match="speed"):
        Scenario("custom", {}, VesselState("ownship", 0.0, 0.0, 0.0, 20.0, 0.0, 8.45, 2.71),
                 (), Route((0.0, 1.0), (0.0, 0.0), 20.0), 10.0)
    with pytest.raises(ScenarioError, match="hull"):
        Scenario("custom", {}, VesselState("ownship", 0.0, 0.0, 0.0, 5.0, 0.0, 20.0, 5.0),
                 (), Route((0.0, 1.0), (0.0, 0.0), 5.0), 10.0)
    with pytest.raises(ScenarioError, match="yaw_rate"):
        Scenario("custom", {}, VesselState("ownship", 0.0, 0.0, 0.0, 5.0, 1.0, 8.45, 2.71),
                 (), Route((0.0, 1.0), (0.0, 0.0), 5.0), 10.0)
