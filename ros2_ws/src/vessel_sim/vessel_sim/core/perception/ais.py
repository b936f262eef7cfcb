"""AIS: each equipped target broadcasts position reports on the schedule of ITU-R M.1371.

Report intervals (ITU-R M.1371-5, Annex 1, Tables 1 and 2; SOG in knots):

| class | condition | interval |
|---|---|---|
| A | at anchor or moored, SOG <= 3 kn | 3 min |
| A | at anchor or moored, SOG > 3 kn | 10 s |
| A | under way, SOG <= 14 kn | 10 s (3⅓ s while changing course) |
| A | under way, 14 < SOG <= 23 kn | 6 s (2 s while changing course) |
| A | under way, SOG > 23 kn | 2 s |
| B (CS) | SOG <= 2 kn | 3 min |
| B (CS) | SOG > 2 kn | 30 s |

The interval is chosen at each report from the target's state at that
instant; the next report follows it. M.1371 leaves how a station decides
that it is "changing course" to the equipment; here it is a rate of turn
of at least ``turning_rate`` (default 0.5 deg/s, a sustained turn: the
slowest scripted turn in the library is 1 deg/s). The first report comes at
a uniformly random phase of the first interval *before* t = 0 (the target
has been broadcasting for a long time when the run starts; before t = 0 it
is extrapolated at constant velocity), so the CA system has an AIS picture
from its first decision on, as at sea.

A report carries what the transmitting ship's own GNSS says, then
quantised to the fields' resolution:

- position: truth + N(0, position_std²) per axis, on a grid of 1/10000
  arc-minute = 0.1852 m (of latitude; the grid is taken as square, which is
  coarser than the real one in east away from the equator);
- SOG and COG: of the true velocity over ground + N(0, velocity_std²) per
  axis, SOG rounded to 0.1 kn (0.0514 m/s), COG to 0.1 deg.

It is lost with probability ``dropout`` (a slot collision, a bad frame) and
otherwise received ``latency`` seconds after its position's time. Static
data (message 5 for class A, 24 for class B: length and beam) is broadcast
every 6 minutes; the receiver is taken to have heard it before the run
starts, so every report comes with the target's hull. Reception range is
not limited (VHF reaches 20+ NM, beyond any encounter in the library).

Random numbers: one generator per target (stream ``ais/<target id>``);
each report draws 1 uniform and 4 normals whether it is lost or not, so a
target's reports do not shift when another parameter changes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import AISConfig
from .truth import TruthSample, truth_at

#: One knot [m/s].
KNOT = 1852.0 / 3600.0
#: Resolution of SOG (0.1 kn) [m/s], COG (0.1 deg) [rad] and position (1/10000 arc-minute) [m].
SOG_RESOLUTION = 0.1 * KNOT
COG_RESOLUTION = math.radians(0.1)
POSITION_RESOLUTION = 1852.0 / 10000.0


def report_interval(config: AISConfig, speed: float, rate_of_turn: float) -> float:
    """Seconds to the next report of a target at ``speed`` [m/s] over ground,
    turning at ``rate_of_turn`` [rad/s] (see the module's table)."""
    knots = speed / KNOT
    if config.transponder_class == "B":
        return 180.0 if knots <= 2.0 else 30.0
    if config.at_anchor:
        return 180.0 if knots <= 3.0 else 10.0
    turning = abs(rate_of_turn) >= config.turning_rate
    if knots <= 14.0:
        return 10.0 / 3.0 if turning else 10.0
    if knots <= 23.0:
        return 2.0 if turning else 6.0
    return 2.0


def _quantise(value: float, step: float) -> float:
    return round(value / step) * step


@dataclass(frozen=True, slots=True)
class AISReport:
    """One received position report, its fields as decoded.

    target: the obstacle's index (the truth; for tests, never for the
    tracker). time: the position's time [s]; received: when it arrives [s].
    north, east [m]; sog [m/s]; cog [rad, [0, 2 pi)]; velocity_north,
    velocity_east [m/s] from SOG/COG; length, beam [m] from static data.
    """

    target: int
    mmsi: int
    time: float
    received: float
    north: float
    east: float
    sog: float
    cog: float
    velocity_north: float
    velocity_east: float
    length: float
    beam: float


class AISTransponder:
    """The AIS of obstacle ``target`` (vessel index ``target + 1`` of the truth)."""

    def __init__(self, config: AISConfig, target: int, length: float, beam: float,
                 rng: np.random.Generator, start: TruthSample) -> None:
        self.config, self.target, self.length, self.beam = config, target, length, beam
        self._rng = rng
        vessel = target + 1
        first = report_interval(config, float(start.speed[vessel]),
                                float(start.yaw_rate[vessel]))
        self._next = -rng.random() * first

    def reports(self, before: TruthSample | None, after: TruthSample) -> list[AISReport]:
        """The reports whose positions' times fall after ``before`` (None: any
        time before ``after``) up to ``after.t``, lost ones left out."""
        found = []
        vessel = self.target + 1
        config = self.config
        while self._next <= after.t:
            time = self._next
            truth = truth_at(after, None, time) if before is None else truth_at(before, after,
                                                                                time)
            speed = math.hypot(truth.velocity[vessel, 0], truth.velocity[vessel, 1])
            self._next = time + report_interval(config, speed, float(truth.yaw_rate[vessel]))
            lost = self._rng.random() < config.dropout
            noise = self._rng.standard_normal(4)
            if lost:
                continue
            north = _quantise(truth.position[vessel, 0] + config.position_std * noise[0],
                              POSITION_RESOLUTION)
            east = _quantise(truth.position[vessel, 1] + config.position_std * noise[1],
                             POSITION_RESOLUTION)
            v_north = truth.velocity[vessel, 0] + config.velocity_std * noise[2]
            v_east = truth.velocity[vessel, 1] + config.velocity_std * noise[3]
            sog = _quantise(math.hypot(v_north, v_east), SOG_RESOLUTION)
            cog = _quantise(math.atan2(v_east, v_north) % (2.0 * math.pi),
                            COG_RESOLUTION) % (2.0 * math.pi)
            found.append(AISReport(self.target, config.mmsi, time, time + config.latency,
                                   north, east, sog, cog, sog * math.cos(cog),
                                   sog * math.sin(cog), self.length, self.beam))
        return found


def report_covariance(config: AISConfig, report: AISReport) -> np.ndarray:
    """The 4 x 4 covariance over (north, east, v_north, v_east) of ``report``'s
    state: the GNSS errors plus the fields' uniform quantisation (step² / 12),
    the COG step acting across the velocity with the SOG as its lever."""
    position = config.position_std ** 2 + POSITION_RESOLUTION ** 2 / 12.0
    along = config.velocity_std ** 2 + SOG_RESOLUTION ** 2 / 12.0
    across = config.velocity_std ** 2 + (report.sog * COG_RESOLUTION) ** 2 / 12.0
    c, s = math.cos(report.cog), math.sin(report.cog)
    covariance = np.zeros((4, 4))
    covariance[0, 0] = covariance[1, 1] = position
    covariance[2:, 2:] = [[along * c * c + across * s * s, (along - across) * c * s],
                          [(along - across) * c * s, along * s * s + across * c * c]]
    return covariance
