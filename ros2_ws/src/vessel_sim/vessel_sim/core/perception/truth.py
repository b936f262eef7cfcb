"""The true world as the sensor models sample it: every vessel at one instant, and between samples.

The engine hands the perception layer one :class:`TruthSample` per
simulation sample (every 0.5 s). Sensor events fall between samples (a
radar scan every 2 s from a random phase, AIS reports on their own
schedules), so :func:`truth_at` interpolates linearly between the two
samples around an event: positions and velocities linearly, headings
along the shorter arc. A vessel turning at 12 deg/s at 10 m/s departs from
the chord by 6 cm over a 0.5 s sample, far below any sensor's noise.
Before the first sample (an AIS report sent before t = 0) the vessels are
extrapolated at constant velocity.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..state import VesselState


@dataclass(frozen=True, eq=False)
class TruthSample:
    """Every vessel at time ``t`` [s]; index 0 is the own ship, then the obstacles.

    position (V, 2) [m] north/east; velocity (V, 2) [m/s] over ground;
    heading (V,) [rad]; yaw_rate (V,) [rad/s]; speed_through_water (V,) [m/s].
    states: the engine's over-ground VesselStates at a sample (None between
    samples), from which the perfect tracker and error-free sensors copy the
    truth exactly.
    """

    t: float
    position: np.ndarray
    velocity: np.ndarray
    heading: np.ndarray
    yaw_rate: np.ndarray
    speed_through_water: np.ndarray
    states: tuple[VesselState, ...] | None = None

    @property
    def speed(self) -> np.ndarray:
        """(V,) speed over ground [m/s]."""
        return np.hypot(self.velocity[:, 0], self.velocity[:, 1])


def truth_at(before: TruthSample, after: TruthSample | None, t: float) -> TruthSample:
    """The world at ``t`` [s], between ``before`` and ``after`` (None: extrapolate
    ``before`` at constant velocity, also backwards)."""
    if after is None or after.t == before.t:
        return TruthSample(t, before.position + (t - before.t) * before.velocity,
                           before.velocity, before.heading, before.yaw_rate,
                           before.speed_through_water)
    w = (t - before.t) / (after.t - before.t)
    turn = np.remainder(after.heading - before.heading + np.pi, 2.0 * np.pi) - np.pi
    return TruthSample(
        t, before.position + w * (after.position - before.position),
        before.velocity + w * (after.velocity - before.velocity),
        before.heading + w * turn,
        before.yaw_rate + w * (after.yaw_rate - before.yaw_rate),
        before.speed_through_water + w * (after.speed_through_water
                                          - before.speed_through_water))
