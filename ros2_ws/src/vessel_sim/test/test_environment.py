"""Current and wind drift in the motion model (``environment.py``, ``engine.py``)."""
import math

import numpy as np
import pytest

from vessel_sim.core import (ConstantVelocity, Current, Environment, Obstacle, Route, Scenario,
                             SimEnv, Variation, VesselParams, VesselState, Wind)
from vessel_sim.core.environment import DriftField
from vessel_sim.core.seeding import RandomStreams
from vessel_sim.core.setpoint import Setpoint

HULL = VesselParams()


def scenario(environment: Environment | None, target_speed: float = 5.0) -> Scenario:
    own = VesselState("ownship", 0.0, 0.0, 0.0, 10.0, 0.0, HULL.length, HULL.beam)
    target = VesselState("t", 2000.0, 500.0, math.pi / 2, target_speed, 0.0, 20.0, 5.0)
    return Scenario("drift", {}, own, (Obstacle(target, ConstantVelocity()),),
                    Route((0.0, 10000.0), (0.0, 0.0), 10.0), 120.0, environment=environment)


def hold_course(observation):
    return Setpoint(0.0, 10.0)


def run(environment, seed=None, target_speed=5.0):
    return SimEnv().run(scenario(environment, target_speed), hold_course, "r", seed)


def test_a_current_sets_every_vessel_over_ground_and_the_heading_is_what_the_autopilot_holds():
    current = Current(0.5, math.radians(90.0))
    trace = run(Environment(current=current))
    t = trace.t
    # The target holds its heading through the water; over ground it moves at v + current.
    assert trace.obstacles[:, 0, 0] == pytest.approx(2000.0, abs=1e-9)
    assert trace.obstacles[:, 0, 1] == pytest.approx(500.0 + 5.5 * t, rel=1e-12)
    assert trace.obstacles[:, 0, 3] == pytest.approx(5.5)
    # The own ship's autopilot holds heading 0 uncompensated: it is set east by 0.5 m/s,
    # its course over ground is atan(0.5 / 10), its speed over ground hypot(10, 0.5).
    assert trace.ownship[:, 1] == pytest.approx(0.5 * t, rel=1e-9)
    assert trace.ownship[:, 0] == pytest.approx(10.0 * t, rel=1e-9)
    assert trace.ownship[:, 2] == pytest.approx(math.atan2(0.5, 10.0), rel=1e-12)
    assert trace.ownship[:, 3] == pytest.approx(math.hypot(10.0, 0.5), rel=1e-12)


def test_wind_drifts_each_vessel_by_its_leeway_downwind():
    wind = Wind(10.0, math.radians(270.0), leeway=(0.0, 0.04))  # from the west
    trace = run(Environment(wind=wind), target_speed=0.0)
    assert trace.ownship[:, 1] == pytest.approx(0.0, abs=1e-9)  # leeway 0: no drift
    assert trace.obstacles[:, 0, 1] == pytest.approx(500.0 + 0.4 * trace.t, rel=1e-12)
    assert trace.obstacles[:, 0, 0] == pytest.approx(2000.0, abs=1e-9)


def test_a_still_current_changes_nothing_but_rounding():
    still = run(Environment(current=Current(0.0, 0.0)))
    plain = run(None)
    assert np.allclose(still.ownship, plain.ownship, rtol=0, atol=1e-9)
    assert np.allclose(still.obstacles, plain.obstacles, rtol=0, atol=1e-9)


def test_a_varying_current_needs_a_seed_and_repeats_with_it():
    varying = Environment(current=Current(0.5, 1.0, Variation(0.1, math.radians(10.0), 60.0)))
    assert scenario(varying).is_stochastic and not scenario(
        Environment(current=Current(0.5, 1.0))).is_stochastic
    with pytest.raises(ValueError, match="is stochastic"):
        run(varying)
    first, again, other = run(varying, 7), run(varying, 7), run(varying, 8)
    assert np.array_equal(first.ownship, again.ownship)
    assert np.array_equal(first.obstacles, again.obstacles)
    assert not np.array_equal(first.ownship, other.ownship)


def test_the_variation_has_its_standard_deviations_clipped_at_three():
    environment = Environment(current=Current(0.5, 1.0, Variation(0.05, math.radians(5.0),
                                                                  10.0)))
    field = DriftField(environment, 1, 0.1, 200_000, RandomStreams(3)).array[:, 0, :]
    speed = np.hypot(field[:, 0], field[:, 1])
    direction = np.arctan2(field[:, 1], field[:, 0])
    # 20 000 s at τ = 10 s: about 1000 independent values, so the std is known to ~2 %.
    assert np.std(speed) == pytest.approx(0.05, rel=0.08)
    assert np.std(direction) == pytest.approx(math.radians(5.0), rel=0.08)
    assert speed.max() <= 0.5 + 3 * 0.05 + 1e-12 and speed.min() >= 0.5 - 3 * 0.05 - 1e-12
    assert np.mean(speed) == pytest.approx(0.5, abs=0.01)


def test_the_current_draws_from_its_own_stream_whatever_else_is_added():
    current = Current(0.5, 1.0, Variation(0.1, 0.2, 60.0))
    wind = Wind(8.0, 0.0, (0.03, 0.03), Variation(1.0, 0.3, 60.0))
    alone = DriftField(Environment(current=current), 2, 0.1, 1000, RandomStreams(11)).array
    both = DriftField(Environment(current=current, wind=wind), 2, 0.1, 1000,
                      RandomStreams(11)).array
    wind_only = DriftField(Environment(wind=wind), 2, 0.1, 1000, RandomStreams(11)).array
    assert np.allclose(both, alone + wind_only, rtol=0, atol=1e-15)


def test_leeway_must_name_every_vessel():
    with pytest.raises(ValueError, match="one per vessel"):
        scenario(Environment(wind=Wind(5.0, 0.0, (0.03,))))
