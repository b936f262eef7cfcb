"""One rule for a valid route (autosim_route.check_route): the simulator builds routes
with it, the CA system under test follows them with it, the monitor measures the
cross-track error with it; none accepts a route another refuses."""
from __future__ import annotations

import math

import pytest
from autosim_route import MIN_SEGMENT_LENGTH
from bcmpc_ca.core.guidance import Route as GuidanceRoute
from bcmpc_ca.core.guidance import RouteError as GuidanceRouteError
from stl_monitor.core.signals import PlannedRoute
from stl_monitor.core.signals import RouteError as SignalRouteError

from vessel_sim.core import Route as ScenarioRoute
from vessel_sim.core import ScenarioError

USERS = {
    "simulator": (lambda n, e: ScenarioRoute(n, e, 5.0), ScenarioError),
    "CA system": (GuidanceRoute.from_waypoints, GuidanceRouteError),
    "monitor": (PlannedRoute, SignalRouteError),
}


@pytest.mark.parametrize("north, east, message", [
    ([0.0, 100.0, 100.0 + 0.5 * MIN_SEGMENT_LENGTH], [0.0, 0.0, 0.0],
     "route segment 1 (waypoints 1 and 2) is shorter than 1e-06 m; repeated waypoints"),
    ([0.0, 0.0], [5.0, 5.0], "route segment 0 (waypoints 0 and 1) is shorter than 1e-06 m"),
    ([0.0], [0.0], "route must have at least 2 waypoints, got 1"),
    ([0.0, 1.0], [0.0], "route waypoints must be two 1-D sequences of the same length"),
    ([[0.0, 1.0]], [[0.0, 1.0]], "route waypoints must be two 1-D sequences"),
    ([0.0, math.inf], [0.0, 1.0], "route waypoint 1 is not finite"),
])
@pytest.mark.parametrize("user", USERS)
def test_every_user_refuses_a_bad_route_with_the_same_words(user, north, east, message):
    make, error = USERS[user]
    with pytest.raises(error) as refused:
        make(north, east)
    assert message in str(refused.value)


@pytest.mark.parametrize("user", USERS)
def test_every_user_accepts_a_short_but_real_segment(user):
    make, _ = USERS[user]
    make([0.0, 100.0, 100.0 + 2.0 * MIN_SEGMENT_LENGTH], [0.0, 0.0, 0.0])
