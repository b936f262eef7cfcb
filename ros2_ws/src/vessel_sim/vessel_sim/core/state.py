"""Vessel state and angle convention shared by every part of the simulator.

Frame: local NED tangent plane, x = north, y = east, origin at the scenario
origin. Angles are in radians, clockwise from north, wrapped to (-pi, pi].
Course equals heading (no sideslip, no current), as the paper assumes,
unless a scenario's environment sets the vessels off (``environment.py``):
then the engine's observations give course and speed over ground.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

# Column order of one vessel's row in a Trace (numpy arrays).
STATE_FIELDS: tuple[str, ...] = ("north", "east", "course", "speed", "yaw_rate")

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, slots=True)
class VesselState:
    """Kinematic state of one vessel; field names match ``autosim_msgs/VesselState``.

    id: vessel identifier, e.g. ``"ownship"`` or ``"obstacle_0"``.
    north, east: position [m] in NED. course: course over ground [rad],
    clockwise from north, in (-pi, pi]. speed: speed over ground [m/s], >= 0.
    yaw_rate: rate of turn [rad/s], positive to starboard; without current
    or wind also the rate of change of course.
    length, beam: hull dimensions [m], used for contact detection.
    """

    id: str
    north: float
    east: float
    course: float
    speed: float
    yaw_rate: float
    length: float
    beam: float

    def row(self) -> tuple[float, float, float, float, float]:
        """The kinematic fields in ``STATE_FIELDS`` order (for trace arrays)."""
        return (self.north, self.east, self.course, self.speed, self.yaw_rate)


def wrap_angle(angle: float) -> float:
    """Wrap an angle [rad] to (-pi, pi].

    ``math.remainder`` is exact (no rounding drift over long runs) and maps
    to [-pi, pi]; only -pi itself needs moving to the closed end.
    """
    wrapped = math.remainder(angle, _TWO_PI)
    return math.pi if wrapped == -math.pi else wrapped
