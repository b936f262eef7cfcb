"""A scenario: everything one simulation run needs, fixed before it starts.

A Scenario holds the initial own ship, the obstacles (initial state plus
behaviour), the own ship's planned route and the run duration. It is built
by the test-case functions in ``scenarios.py`` or directly by user traffic
scripts; construction validates it, so the engine never meets a bad one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np
from autosim_route import check_route

from .checks import is_finite_real
from .errors import ScenarioError
from .obstacles import ObstacleBehaviour
from .state import VesselState


def check_vessel_state(state: VesselState, where: str) -> None:
    """Raise ScenarioError unless ``state`` is a finite, physical vessel state.

    Allowed: finite position, course in (-pi, pi], speed >= 0, finite yaw
    rate, length > 0 and beam > 0. ``where`` names the vessel in the message.
    """
    if not (isinstance(state.id, str) and state.id):
        raise ScenarioError(f"{where}.id = {state.id!r} is not allowed: it must be a non-empty string")
    for name in ("north", "east", "course", "speed", "yaw_rate", "length", "beam"):
        value = getattr(state, name)
        if not is_finite_real(value):
            raise ScenarioError(f"{where}.{name} = {value!r} is not allowed: it must be a finite real number")
    if not -math.pi < state.course <= math.pi:
        raise ScenarioError(
            f"{where}.course = {state.course!r} rad is not allowed: it must be in (-pi, pi]")
    for name, minimum_text, ok in (("speed", ">= 0", state.speed >= 0.0),
                                   ("length", "> 0", state.length > 0.0),
                                   ("beam", "> 0", state.beam > 0.0)):
        if not ok:
            raise ScenarioError(
                f"{where}.{name} = {getattr(state, name)!r} is not allowed: it must be {minimum_text}")


@dataclass(frozen=True, eq=False)
class Route:
    """The own ship's planned piecewise-linear path; duck-types ``autosim_msgs/Route``.

    waypoints_north, waypoints_east: waypoint positions [m], NED, in order
    (read-only float arrays), a valid route by ``autosim_route.check_route``,
    the rule the CA system and the monitor apply too. cruise_speed: nominal
    speed along the route [m/s].
    """

    waypoints_north: np.ndarray
    waypoints_east: np.ndarray
    cruise_speed: float

    def __post_init__(self) -> None:
        north, east = check_route(self.waypoints_north, self.waypoints_east, ScenarioError)
        north.setflags(write=False)
        east.setflags(write=False)
        if not (is_finite_real(self.cruise_speed) and self.cruise_speed >= 0.0):
            raise ScenarioError(
                f"route.cruise_speed = {self.cruise_speed!r} m/s is not allowed: "
                "it must be finite and >= 0")
        object.__setattr__(self, "waypoints_north", north)
        object.__setattr__(self, "waypoints_east", east)


@dataclass(frozen=True)
class Obstacle:
    """One obstacle: its state at t = 0 and the behaviour that moves it."""

    initial: VesselState
    behaviour: ObstacleBehaviour


@dataclass(frozen=True, eq=False)
class Scenario:
    """One fully specified simulation run.

    name: scenario (test case) name, e.g. ``"case1_radial"``.
    parameters: the parameter values it was made from, in the scenario's
        declared units (deg, m/s, ...), in declaration order (read-only).
    ownship: own ship at t = 0. obstacles: every other vessel, in a fixed
        order. route: the own ship's planned path. duration: run length [s].
    Vessel ids must be unique.
    """

    name: str
    parameters: Mapping[str, float]
    ownship: VesselState
    obstacles: tuple[Obstacle, ...]
    route: Route
    duration: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "parameters", MappingProxyType(dict(self.parameters)))
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        check_vessel_state(self.ownship, "ownship")
        for index, obstacle in enumerate(self.obstacles):
            check_vessel_state(obstacle.initial, f"obstacles[{index}]")
        ids = (self.ownship.id,) + tuple(o.initial.id for o in self.obstacles)
        if len(set(ids)) != len(ids):
            raise ScenarioError(f"vessel ids {list(ids)} are not allowed: they must be unique")
        if not (is_finite_real(self.duration) and self.duration > 0.0):
            raise ScenarioError(
                f"duration = {self.duration!r} s is not allowed: it must be finite and > 0")

    @property
    def obstacle_ids(self) -> tuple[str, ...]:
        """Ids of the obstacles, in their fixed order."""
        return tuple(obstacle.initial.id for obstacle in self.obstacles)
