"""What the planner sees of the obstacles: range, blind sector, velocity gate, prediction,
and how it reads a track from one decision to the next.

Frame: NED [m]; bearings clockwise from the own ship's course [rad]; time [s].

The planner's input is a track list: the truth (perfect perception) or a
tracker's tracks (a scenario's ``perception:`` block). :func:`perceive`
applies the limits of a sensor suite that :class:`BCMPCConfig` describes
(``detection_range``, ``blind_sector_deg``, ``max_tracked_speed``,
``obstacle_prediction``). :class:`TrackHistory` remembers each track's
fix at the previous decision, for the plausibility checks that read a
track against its past (``max_track_jump``, ``max_speed_change``,
``distrust_time``). Perfect tracks pass them (a vessel at constant speed
is exactly where its last fix and velocity put it); a tracker's tracks
jump at each measurement update. With the defaults the input is used
unchanged and nothing is remembered, so the unflawed planner is unaffected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .colreg import ObstacleArrays
from .config import BCMPCConfig
from .guidance import wrap_angle


def visible(own_north: float, own_east: float, own_course: float, obstacles: ObstacleArrays,
            config: BCMPCConfig) -> np.ndarray:
    """Which obstacles the sensors see (bool, shape (n_obstacles,)).

    Own position [m] and course [rad]. An obstacle is seen inside
    ``detection_range`` [m], outside ``blind_sector_deg`` and at speeds up to
    ``max_tracked_speed`` [m/s].
    """
    d_north, d_east = obstacles.north - own_north, obstacles.east - own_east
    seen = ((np.hypot(d_north, d_east) <= config.detection_range)
            & (obstacles.speed <= config.max_tracked_speed))
    if config.blind_sector_deg:
        start, end = config.blind_sector_deg
        bearing = np.degrees(wrap_angle(np.arctan2(d_east, d_north) - own_course))
        seen &= np.mod(bearing - start, 360.0) > np.mod(end - start, 360.0)
    return seen


def perceive(own_north: float, own_east: float, own_course: float, obstacles: ObstacleArrays,
             config: BCMPCConfig) -> ObstacleArrays:
    """The obstacles as the planner knows them: only the visible ones, at rest
    if ``obstacle_prediction`` is "stationary" (their course is kept)."""
    seen = visible(own_north, own_east, own_course, obstacles, config)
    speed = obstacles.speed[seen]
    if config.obstacle_prediction == "stationary":
        speed = np.zeros_like(speed)
    return ObstacleArrays(north=obstacles.north[seen], east=obstacles.east[seen],
                          course=obstacles.course[seen], speed=speed,
                          length=obstacles.length[seen], beam=obstacles.beam[seen])


def remembers_tracks(config: BCMPCConfig) -> bool:
    """Whether ``config`` reads a track against its fix at the previous decision."""
    return math.isfinite(config.max_track_jump) or math.isfinite(config.max_speed_change)


@dataclass(frozen=True)
class _Fix:
    t: float
    north: float
    east: float
    velocity_north: float
    velocity_east: float
    speed: float
    jumped: float
    """Time of the track's last jump beyond ``max_track_jump`` [s] (-inf: none)."""
    changed: float
    """Time of its last speed change beyond ``max_speed_change`` [s] (-inf: none)."""


class TrackHistory:
    """Each track's fix (position, velocity) at the previous decision, by track id.

    A track is an id seen at the previous decision; an id seen for the first
    time, or again after a decision without it, has no history and is taken as
    the input gives it.
    """

    def __init__(self) -> None:
        self._fixes: dict[str, _Fix] = {}
        self._t: float | None = None

    def reset(self) -> None:
        """Forget every fix (a new run starts)."""
        self._fixes, self._t = {}, None

    def check_time(self, t: float) -> None:
        """Raise ValueError unless ``t`` [s] is after the previous decision's time."""
        if self._t is not None and not t > self._t:
            raise ValueError(f"t = {t!r} s is not after the previous decision's "
                             f"t = {self._t!r} s")

    def apply(self, t: float, ids: list[str], obstacles: ObstacleArrays,
              config: BCMPCConfig) -> ObstacleArrays:
        """The obstacles at decision time ``t`` [s] as the planner reads them, and
        remember their fixes (``ids``: their track ids, in order; call
        :meth:`check_time` first).

        ``max_track_jump``: a track whose position is
        more than that [m] from where its previous position and velocity put it
        now is left out at this decision, and for ``distrust_time`` [s] after it.
        ``max_speed_change``: a track whose speed changed by more than that [m/s]
        since the previous decision is predicted at rest, for as long.
        """
        velocity_north = obstacles.speed * np.cos(obstacles.course)
        velocity_east = obstacles.speed * np.sin(obstacles.course)
        kept = np.ones(obstacles.size, dtype=bool)
        speed = obstacles.speed.copy()
        fixes = {}
        for i, track in enumerate(ids):
            before = self._fixes.get(track)
            jumped = changed = -math.inf
            if before is not None:
                dt = t - before.t
                d_north = obstacles.north[i] - before.north
                d_east = obstacles.east[i] - before.east
                jump = math.hypot(d_north - before.velocity_north * dt,
                                  d_east - before.velocity_east * dt)
                jumped = t if jump > config.max_track_jump else before.jumped
                changed = (t if abs(obstacles.speed[i] - before.speed) > config.max_speed_change
                           else before.changed)
            kept[i] = not _distrusted(t, jumped, config)
            if _distrusted(t, changed, config):
                speed[i] = 0.0
            fixes[track] = _Fix(t, float(obstacles.north[i]), float(obstacles.east[i]),
                                float(velocity_north[i]), float(velocity_east[i]),
                                float(obstacles.speed[i]), jumped, changed)
        self._fixes, self._t = fixes, t
        return ObstacleArrays(north=obstacles.north[kept], east=obstacles.east[kept],
                              course=obstacles.course[kept], speed=speed[kept],
                              length=obstacles.length[kept], beam=obstacles.beam[kept])


def _distrusted(t: float, failed: float, config: BCMPCConfig) -> bool:
    """Whether a check that a track last failed at ``failed`` [s] still holds at ``t``."""
    return failed == t or t - failed < config.distrust_time
