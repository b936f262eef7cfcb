"""Line-of-sight (LOS) path following along a piecewise-linear route.

Frame: NED, x = north, y = east [m]; courses clockwise from north [rad].
The cross-track error follows the paper's eq. 31 (Fossen 2011):
``e = -(N - N_k) sin(alpha_k) + (E - E_k) cos(alpha_k)``, positive when the
vessel is to starboard of the segment. The LOS course is
``chi_d = alpha_k + atan2(-e, Delta)`` with lookahead distance ``Delta``.

The guidance is stateful only in the index of the active segment. A segment
is left when its end waypoint is inside the acceptance radius, or when the
vessel has passed the end along the segment: an avoidance manoeuvre can take
the vessel around the acceptance circle, and without the second test it
would turn back to a waypoint it has already passed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from autosim_route import check_route

from .config import BCMPCConfigError


class RouteError(ValueError):
    """The route given to the planner is unusable (too short, not finite, degenerate)."""


@dataclass(frozen=True, eq=False)
class Route:
    """A validated route: at least two waypoints, no (near) zero-length segment.

    ``north`` and ``east`` are read-only float arrays of waypoint positions [m].
    """

    north: np.ndarray
    east: np.ndarray

    @classmethod
    def from_waypoints(cls, north: Sequence[float], east: Sequence[float]) -> "Route":
        """Validate (``autosim_route.check_route``, the rule of the Route message,
        which the simulator and the monitor apply too) and copy waypoint
        coordinates [m]."""
        n, e = check_route(north, east, RouteError)
        n.setflags(write=False)
        e.setflags(write=False)
        return cls(n, e)

    @property
    def n_segments(self) -> int:
        """Number of straight segments (waypoints - 1)."""
        return self.north.size - 1

    def segment(self, index: int) -> "Segment":
        """The straight segment from waypoint ``index`` to ``index + 1``."""
        n0, e0 = float(self.north[index]), float(self.east[index])
        dn, de = float(self.north[index + 1]) - n0, float(self.east[index + 1]) - e0
        return Segment(n0, e0, float(np.arctan2(de, dn)), float(np.hypot(dn, de)))

    def same_as(self, other: "Route | None") -> bool:
        """True when ``other`` has exactly the same waypoints."""
        return (other is not None and np.array_equal(self.north, other.north)
                and np.array_equal(self.east, other.east))


@dataclass(frozen=True)
class Segment:
    """A route segment: start waypoint [m], path angle alpha [rad], length [m]."""

    north: float
    east: float
    angle: float
    length: float

    def cross_track(self, north: np.ndarray | float, east: np.ndarray | float) -> np.ndarray:
        """Cross-track error (eq. 31) [m] of positions; positive = starboard of the path."""
        return (-(np.asarray(north) - self.north) * np.sin(self.angle)
                + (np.asarray(east) - self.east) * np.cos(self.angle))

    def along_track(self, north: np.ndarray | float, east: np.ndarray | float) -> np.ndarray:
        """Distance travelled along the segment from its start waypoint [m]."""
        return ((np.asarray(north) - self.north) * np.cos(self.angle)
                + (np.asarray(east) - self.east) * np.sin(self.angle))


@dataclass(frozen=True)
class GuidanceOutput:
    """Result of one LOS update."""

    course: float
    """LOS course [rad], clockwise from north, wrapped to (-pi, pi]."""
    cross_track: float
    """Cross-track error to the active segment [m], positive to starboard."""
    segment_index: int
    """Index of the active segment (its start waypoint)."""
    segment: Segment
    """The active segment itself."""


class LOSGuidance:
    """LOS path following with waypoint switching; state = active segment index."""

    def __init__(self, lookahead: float, acceptance_radius: float) -> None:
        """``lookahead`` and ``acceptance_radius`` in metres, both finite and > 0
        (the config fields ``los_lookahead`` and ``waypoint_acceptance_radius``)."""
        for name, value in (("los_lookahead", lookahead),
                            ("waypoint_acceptance_radius", acceptance_radius)):
            if not (np.isfinite(value) and value > 0.0):
                raise BCMPCConfigError(f"{name} must be finite and > 0 m, got {value!r}")
        self.lookahead = float(lookahead)
        self.acceptance_radius = float(acceptance_radius)
        self._segment_index = 0

    @property
    def segment_index(self) -> int:
        """Index of the active segment."""
        return self._segment_index

    def reset(self) -> None:
        """Start again from the first segment (new run or new route)."""
        self._segment_index = 0

    def update(self, north: float, east: float, route: Route) -> GuidanceOutput:
        """Advance the waypoint index if due and return the LOS course at (north, east) [m].

        After the last waypoint the vessel keeps following the extension of
        the last segment.
        """
        index = min(self._segment_index, route.n_segments - 1)
        while index < route.n_segments - 1:
            segment = route.segment(index)
            to_end = np.hypot(route.north[index + 1] - north, route.east[index + 1] - east)
            if to_end > self.acceptance_radius and segment.along_track(north, east) < segment.length:
                break
            index += 1
        self._segment_index = index
        segment = route.segment(index)
        cross_track = float(segment.cross_track(north, east))
        course = segment.angle + np.arctan2(-cross_track, self.lookahead)
        return GuidanceOutput(float(wrap_angle(course)), cross_track, index, segment)


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Wrap angles [rad] to (-pi, pi]; angles already in range are returned bit-identical."""
    angle = np.asarray(angle, dtype=float)
    wrapped = np.mod(angle + np.pi, 2.0 * np.pi) - np.pi
    wrapped = np.where(wrapped <= -np.pi, np.pi, wrapped)
    return np.where((angle > -np.pi) & (angle <= np.pi), angle, wrapped)
