"""Closest point of approach (CPA) between two vessels holding course and speed.

Used by the TCPA trigger of scripted manoeuvres, the early-stop rule, the
scenario-file collision geometry and the pictures of ``check_scenario.py``.
Positions in NED [m], velocities from course [rad, clockwise from north] and
speed [m/s]; the relative motion is ``other`` seen from ``ownship``.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from .state import VesselState


class Approach(NamedTuple):
    """tcpa: time from now to the CPA [s]; negative once it has passed, inf
    without relative motion. dcpa: distance at the CPA [m] (the current
    range without relative motion)."""

    tcpa: float
    dcpa: float


def velocity(course: float, speed: float) -> tuple[float, float]:
    """(north, east) velocity [m/s] of course [rad] and speed [m/s]."""
    return speed * math.cos(course), speed * math.sin(course)


def course_speed(velocity_north: float, velocity_east: float) -> tuple[float, float]:
    """Course [rad, (-pi, pi]] and speed [m/s] of a velocity (north, east) [m/s];
    course 0 at rest. The inverse of :func:`velocity`."""
    speed = math.hypot(velocity_north, velocity_east)
    course = math.atan2(velocity_east, velocity_north) if speed > 0.0 else 0.0
    return (math.pi if course == -math.pi else course), speed


def closest_approach(ownship: VesselState, other: VesselState) -> Approach:
    """CPA of ``other`` relative to ``ownship``, both at constant velocity."""
    own_north, own_east = velocity(ownship.course, ownship.speed)
    other_north, other_east = velocity(other.course, other.speed)
    return closest_approach_of(other.north - ownship.north, other.east - ownship.east,
                               other_north - own_north, other_east - own_east)


def closest_approach_of(d_north: float, d_east: float, v_north: float,
                        v_east: float) -> Approach:
    """CPA of a relative position (d_north, d_east) [m] moving at relative
    velocity (v_north, v_east) [m/s]."""
    v_squared = v_north * v_north + v_east * v_east
    if v_squared == 0.0:
        return Approach(math.inf, math.hypot(d_north, d_east))
    tcpa = -(d_north * v_north + d_east * v_east) / v_squared
    return Approach(tcpa, math.hypot(d_north + tcpa * v_north, d_east + tcpa * v_east))
