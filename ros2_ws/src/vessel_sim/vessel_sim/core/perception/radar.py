"""An ARPA-like radar on the own ship: detections in range and bearing, missed targets, clutter.

Every ``period`` seconds, from a uniformly random phase in the first
period (stream ``radar/scan``), the antenna completes a scan; the whole
scan is taken at that instant (the sweep's 2 s spread over bearings is not
modelled). In a scan:

- each target whose true range from the own ship lies in
  [min_range, range] is detected with probability
  ``detection_probability``; a detection measures range + N(0,
  range_std²) (at least 0) and bearing relative to the own ship's heading
  + N(0, bearing_std²). Targets do not shadow each other.
- clutter: a Poisson(``clutter_rate``) number of false detections, uniform
  over the covered annulus (range² uniform in [min_range², range²],
  bearing uniform), as NTNU's colav-simulator draws its clutter.

Random numbers: per target, stream ``radar/<target id>`` draws 1 uniform
and 2 normals every scan, detected or not; the clutter has stream
``radar/clutter``. Defaults (``config.RadarConfig``) follow colav-simulator:
2000 m, 0.5 Hz, P_D 0.95, 5 clutter detections per scan (its radar
scenario) and its polar noise σ = 8 m, 1 deg.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import RadarConfig
from .truth import TruthSample


@dataclass(frozen=True, eq=False)
class RadarScan:
    """One scan at time t [s]: D detections, ``range`` (D,) [m] and ``bearing``
    (D,) [rad, relative to the own heading, clockwise]; ``origin`` (D,) the
    obstacle index of each detection's target, -1 for clutter (the truth; for
    tests, never for the tracker)."""

    t: float
    range: np.ndarray
    bearing: np.ndarray
    origin: np.ndarray


class Radar:
    """The radar of one run: scan times and scans."""

    def __init__(self, config: RadarConfig, target_rngs: list[np.random.Generator],
                 clutter_rng: np.random.Generator, scan_rng: np.random.Generator) -> None:
        self.config = config
        self._targets = target_rngs
        self._clutter = clutter_rng
        self._phase = scan_rng.random() * config.period
        self._count = 0

    def scan_times(self, until: float) -> list[float]:
        """The scan times up to ``until`` [s] not returned before, in order; scan k
        is at phase + k * period exactly (no drift from repeated addition)."""
        times = []
        while (next_time := self._phase + self._count * self.config.period) <= until:
            times.append(next_time)
            self._count += 1
        return times

    def scan(self, truth: TruthSample) -> RadarScan:
        """The scan at ``truth.t`` of the world ``truth``."""
        config = self.config
        own = truth.position[0]
        offset = truth.position[1:] - own
        true_range = np.hypot(offset[:, 0], offset[:, 1])
        true_bearing = np.arctan2(offset[:, 1], offset[:, 0]) - truth.heading[0]
        draws = np.array([[rng.random(), *rng.standard_normal(2)] for rng in self._targets]
                         ).reshape(len(self._targets), 3)
        seen = ((true_range >= config.min_range) & (true_range <= config.range)
                & (draws[:, 0] < config.detection_probability))
        ranges = np.maximum(true_range + config.range_std * draws[:, 1], 0.0)[seen]
        bearings = (true_bearing + config.bearing_std * draws[:, 2])[seen]
        origin = np.flatnonzero(seen)
        count = self._clutter.poisson(config.clutter_rate)
        uniforms = self._clutter.random((count, 2))
        clutter_range = np.sqrt(config.min_range ** 2 + uniforms[:, 0]
                                * (config.range ** 2 - config.min_range ** 2))
        clutter_bearing = math.pi * (2.0 * uniforms[:, 1] - 1.0)
        return RadarScan(truth.t, np.concatenate((ranges, clutter_range)),
                         np.concatenate((bearings, clutter_bearing)),
                         np.concatenate((origin, np.full(count, -1))))
