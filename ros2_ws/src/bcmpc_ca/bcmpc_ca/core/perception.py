"""What the planner sees of the obstacles: range, blind sector, velocity gate, prediction.

Frame: NED [m]; bearings clockwise from the own ship's course [rad].

The planner's input is the bench's perfect track list. A real CA system
sees it through sensors and a tracker; :func:`perceive` applies the
limits of those that :class:`BCMPCConfig` describes (``detection_range``,
``blind_sector_deg``, ``max_tracked_speed``, ``obstacle_prediction``). With the defaults it
returns its input unchanged, so the unflawed planner is unaffected.
"""

from __future__ import annotations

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
