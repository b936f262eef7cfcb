"""What a valid planned route is: the one rule for ``autosim_msgs/Route``.

The simulator builds routes, the CA system under test follows them and the
STL monitor measures the cross-track error to them; all three check a route
with :func:`check_route`, so none accepts a route another refuses. It lives
with the messages because the CA system must stay independent of the
monitor (and of the simulator): this package is the one all of them
already depend on.

A route is two 1-D sequences of equal length (waypoints north and east [m],
NED), at least two waypoints, every coordinate finite, and no segment
shorter than :data:`MIN_SEGMENT_LENGTH`: a segment's direction is the path
angle alpha of the cross-track error (eq. 31) and of LOS guidance, and of a
shorter one it would be rounding noise, so such waypoints count as repeated.

Pure Python and numpy, no ROS import: the cores use it too.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

MIN_SEGMENT_LENGTH = 1e-6
"""Shortest allowed route segment [m]; a shorter one repeats a waypoint."""


def first_short_segment(north: Sequence[float], east: Sequence[float]) -> int | None:
    """Index of the first segment shorter than :data:`MIN_SEGMENT_LENGTH` (its end
    waypoint repeats its start), or None; waypoints [m] as for :func:`check_route`."""
    short = np.flatnonzero(np.hypot(np.diff(north), np.diff(east)) < MIN_SEGMENT_LENGTH)
    return int(short[0]) if short.size else None


def check_route(north: Sequence[float], east: Sequence[float],
                error: type[Exception] = ValueError) -> tuple[np.ndarray, np.ndarray]:
    """The waypoints as two new float64 arrays, or ``error`` naming what is wrong."""
    n = np.array(north, dtype=np.float64)
    e = np.array(east, dtype=np.float64)
    if n.ndim != 1 or e.shape != n.shape:
        raise error(f"route waypoints must be two 1-D sequences of the same length, got "
                    f"shapes {n.shape} (north) and {e.shape} (east)")
    if n.size < 2:
        raise error(f"route must have at least 2 waypoints, got {n.size}")
    bad = np.flatnonzero(~(np.isfinite(n) & np.isfinite(e)))
    if bad.size:
        raise error(f"route waypoint {int(bad[0])} is not finite: ({n[bad[0]]}, {e[bad[0]]})")
    k = first_short_segment(n, e)
    if k is not None:
        raise error(f"route segment {k} (waypoints {k} and {k + 1}) is shorter than "
                    f"{MIN_SEGMENT_LENGTH:g} m; repeated waypoints are not allowed")
    return n, e
