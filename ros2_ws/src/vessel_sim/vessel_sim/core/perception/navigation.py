"""The own ship's navigation sensors: GNSS position and velocity, gyro compass, speed log.

What the CA system is told about its own ship (``MeasuredOwnShip``):

- position: truth + the GNSS error, a first-order Gauss–Markov process per
  axis (``gauss_markov.py``) with std ``gnss_position_std`` and correlation
  time ``gnss_time_constant`` (0: white, a new error every fix);
- course and speed over ground: of the true ground velocity + white
  N(0, gnss_velocity_std²) per axis (Doppler velocity);
- heading: truth + white N(0, heading_std²) (gyro compass); rate of turn:
  truth + white N(0, rate_std²);
- speed through the water: truth + white N(0, speed_std²), at least 0
  (speed log).

The radar's detections are placed in NED with a GNSS fix and a gyro
heading taken at the scan (``fix``), so navigation errors carry into
every radar track, as on a real ship. Typical figures: GNSS σ 1–3 m, gyro
σ 0.1–0.5 deg (REFERENCE.md); a Doppler velocity of 0.05 m/s. Streams:
``gnss``, ``gyro``, ``log``; every call draws the same count of numbers.
"""
from __future__ import annotations

import numpy as np

from ..cpa import course_speed
from ..gauss_markov import GaussMarkov
from ..seeding import RandomStreams
from ..state import wrap_angle
from .config import NavigationConfig
from .truth import TruthSample
from .types import MeasuredOwnShip


class Navigation:
    """The navigation sensors of the own ship ``own_id`` (hull length x beam [m])."""

    def __init__(self, config: NavigationConfig, own_id: str, length: float, beam: float,
                 streams: RandomStreams) -> None:
        self.config = config
        self._id, self._length, self._beam = own_id, length, beam
        self._gnss_rng = streams.generator("gnss")
        self._gnss = GaussMarkov(config.gnss_position_std, config.gnss_time_constant,
                                 self._gnss_rng, 2)
        self._gyro = streams.generator("gyro")
        self._log = streams.generator("log")

    def fix(self, truth: TruthSample) -> tuple[np.ndarray, float]:
        """A GNSS position (2,) [m] and a gyro heading [rad] at ``truth.t``."""
        position = truth.position[0] + self._gnss.at(truth.t)
        heading = truth.heading[0] + self.config.heading_std * self._gyro.standard_normal()
        return position, heading

    def measure(self, truth: TruthSample) -> MeasuredOwnShip:
        """Everything the sensors report at ``truth.t``."""
        config = self.config
        position = truth.position[0] + self._gnss.at(truth.t)
        velocity = truth.velocity[0] + config.gnss_velocity_std * self._gnss_rng.standard_normal(2)
        if config.gnss_velocity_std == 0.0 and truth.states is not None:
            # Exact velocity: the engine's own course and speed, not atan2 of their product.
            course, speed = truth.states[0].course, truth.states[0].speed
        else:
            course, speed = course_speed(float(velocity[0]), float(velocity[1]))
        gyro = self._gyro.standard_normal(2)
        log = self._log.standard_normal()
        return MeasuredOwnShip(
            self._id, float(position[0]), float(position[1]), course, speed,
            wrap_angle(float(truth.heading[0]) + config.heading_std * float(gyro[0])),
            float(truth.yaw_rate[0]) + config.rate_std * float(gyro[1]),
            max(float(truth.speed_through_water[0]) + config.speed_std * float(log), 0.0),
            self._length, self._beam)

