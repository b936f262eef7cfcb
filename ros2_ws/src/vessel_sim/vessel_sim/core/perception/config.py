"""The settings of a perception layer, in SI units (angles in radians), validated on construction.

A scenario file's ``perception:`` block (``docs/scenarios.md``) compiles to
a :class:`PerceptionConfig`; its parts say what each sensor model and the
tracker do (their modules document the models). Defaults here are the
"typical coastal" values (``presets.py`` names their sources); a scenario
file states what it changes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..checks import is_finite_real
from ..errors import ScenarioError

TRANSPONDER_CLASSES = ("A", "B")
TRACKERS = ("kalman", "perfect")


def _check(value: float, name: str, low: float, high: float = math.inf, *,
           low_open: bool = False, high_open: bool = False) -> None:
    ok = (is_finite_real(value) and (value > low if low_open else value >= low)
          and (value < high if high_open else value <= high))
    if not ok:
        interval = (f"{'(' if low_open else '['}{low:g}, "
                    f"{high:g}{')' if high_open else ']'}")
        raise ScenarioError(f"{name} = {value!r} is not allowed: it must be in {interval}")


def _whole(value: int, name: str, low: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ScenarioError(f"{name} = {value!r} is not allowed: it must be a whole number "
                            f">= {low}")


def m_of_n_problem(count: int, scans: int, word: str) -> str | None:
    """What is wrong with a rule of ``count`` ``word`` (hits, misses) in ``scans``
    scans, or None: it can happen only if count <= scans."""
    if count > scans:
        return f"{count} {word} of {scans} scans can never happen; {word} must be <= scans"
    return None


def _m_of_n(count: int, scans: int, rule: str, word: str) -> None:
    _whole(count, f"tracker.{rule}.{word}", 1)
    _whole(scans, f"tracker.{rule}.scans", 1)
    problem = m_of_n_problem(count, scans, word)
    if problem is not None:
        raise ScenarioError(f"tracker.{rule}: {problem}")


@dataclass(frozen=True)
class AISConfig:
    """The AIS transponder of one target (``ais.py``).

    transponder_class: "A" (SOTDMA) or "B" (CS). position_std: the reporting
    ship's GNSS position error, per axis [m]. velocity_std: its GNSS velocity
    error, per axis [m/s] (SOG/COG are derived from it). latency: from the
    position's time to its reception [s]. dropout: probability that a report
    is lost. turning_rate: |rate of turn| at or above which a class A ship
    counts as "changing course" [rad/s]. at_anchor: navigation status
    "at anchor/moored" (class A reports every 3 min below 3 kn). mmsi: its
    9-digit identity.
    """

    transponder_class: str = "A"
    position_std: float = 3.0
    velocity_std: float = 0.05
    latency: float = 2.0
    dropout: float = 0.05
    turning_rate: float = math.radians(0.5)
    at_anchor: bool = False
    mmsi: int = 257_000_001

    def __post_init__(self) -> None:
        if self.transponder_class not in TRANSPONDER_CLASSES:
            raise ScenarioError(f"ais.class = {self.transponder_class!r} is not allowed: it "
                                f"must be one of {', '.join(TRANSPONDER_CLASSES)}")
        _check(self.position_std, "ais.position_std [m]", 0.0, 1000.0)
        _check(self.velocity_std, "ais.velocity_std [m/s]", 0.0, 10.0)
        _check(self.latency, "ais.latency [s]", 0.0, 600.0)
        _check(self.dropout, "ais.dropout", 0.0, 1.0, high_open=True)
        _check(self.turning_rate, "ais.turning_rate [rad/s]", 0.0, math.pi)
        if not isinstance(self.at_anchor, bool):
            raise ScenarioError(f"ais.at_anchor = {self.at_anchor!r} is not allowed: it must "
                                "be true or false")
        _whole(self.mmsi, "ais.mmsi", 1)
        if self.mmsi > 999_999_999:
            raise ScenarioError(f"ais.mmsi = {self.mmsi!r} is not allowed: an MMSI has at "
                                "most 9 digits")


@dataclass(frozen=True)
class RadarConfig:
    """An ARPA-like radar on the own ship (``radar.py``).

    range, min_range: the covered annulus [m]. period: one antenna rotation,
    the time between scans [s]. range_std [m], bearing_std [rad]: the polar
    measurement noise. detection_probability: per target and scan.
    clutter_rate: expected false detections per scan, uniform over the
    covered area.
    """

    range: float = 2000.0
    min_range: float = 40.0
    period: float = 2.0
    range_std: float = 8.0
    bearing_std: float = math.radians(1.0)
    detection_probability: float = 0.95
    clutter_rate: float = 5.0

    def __post_init__(self) -> None:
        _check(self.range, "radar.range [m]", 0.0, 1e5, low_open=True)
        _check(self.min_range, "radar.min_range [m]", 0.0, self.range, high_open=True)
        _check(self.period, "radar.period [s]", 0.0, 60.0, low_open=True)
        _check(self.range_std, "radar.range_std [m]", 0.0, 1000.0)
        _check(self.bearing_std, "radar.bearing_std [rad]", 0.0, math.pi / 4)
        _check(self.detection_probability, "radar.detection_probability", 0.0, 1.0)
        _check(self.clutter_rate, "radar.clutter_rate [1/scan]", 0.0, 1000.0)


@dataclass(frozen=True)
class NavigationConfig:
    """The own ship's navigation sensors (``navigation.py``).

    gnss_position_std [m] per axis, with correlation time gnss_time_constant
    [s] (0: white); gnss_velocity_std [m/s] per axis (COG/SOG); heading_std
    [rad] (gyro compass); rate_std [rad/s] (rate of turn); speed_std [m/s]
    (speed log, through the water). All zero: the own ship's true state.
    """

    gnss_position_std: float = 1.5
    gnss_time_constant: float = 60.0
    gnss_velocity_std: float = 0.05
    heading_std: float = math.radians(0.2)
    rate_std: float = math.radians(0.1)
    speed_std: float = 0.1

    def __post_init__(self) -> None:
        _check(self.gnss_position_std, "navigation.gnss.position_std [m]", 0.0, 1000.0)
        _check(self.gnss_time_constant, "navigation.gnss.time_constant [s]", 0.0, 86400.0)
        _check(self.gnss_velocity_std, "navigation.gnss.velocity_std [m/s]", 0.0, 10.0)
        _check(self.heading_std, "navigation.gyro.heading_std [rad]", 0.0, math.pi / 4)
        _check(self.rate_std, "navigation.gyro.rate_std [rad/s]", 0.0, 1.0)
        _check(self.speed_std, "navigation.log.speed_std [m/s]", 0.0, 10.0)

    @property
    def is_random(self) -> bool:
        return any(value > 0.0 for value in (self.gnss_position_std, self.gnss_velocity_std,
                                             self.heading_std, self.rate_std, self.speed_std))


PERFECT_NAVIGATION = NavigationConfig(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class TrackerConfig:
    """The target tracker (``tracker.py``).

    kind: "kalman" (radar/AIS fusion) or "perfect" (the truth).
    process_noise: q of the constant-velocity model's white acceleration
    [m²/s³]. gate: probability mass of the χ² validation gate, in (0, 1).
    confirm_hits of the first confirm_scans radar scans confirm a track;
    delete_misses of its last delete_scans scans in radar coverage delete a
    confirmed track without AIS; coast_time [s] without any update deletes
    every track. initial_speed_std: the velocity prior of a one-detection
    track, per axis [m/s]. assumed_length, assumed_beam [m]: the hull a CA
    input gives a track without AIS static data.
    """

    kind: str = "kalman"
    process_noise: float = 0.15
    gate: float = 0.99
    confirm_hits: int = 3
    confirm_scans: int = 4
    delete_misses: int = 3
    delete_scans: int = 3
    coast_time: float = 30.0
    initial_speed_std: float = 10.0
    assumed_length: float = 8.45
    assumed_beam: float = 2.71

    def __post_init__(self) -> None:
        if self.kind not in TRACKERS:
            raise ScenarioError(f"tracker.type = {self.kind!r} is not allowed: it must be one "
                                f"of {', '.join(TRACKERS)}")
        _check(self.process_noise, "tracker.process_noise [m^2/s^3]", 0.0, 100.0, low_open=True)
        _check(self.gate, "tracker.gate", 0.0, 1.0, low_open=True, high_open=True)
        _m_of_n(self.confirm_hits, self.confirm_scans, "confirm", "hits")
        _m_of_n(self.delete_misses, self.delete_scans, "delete", "misses")
        _check(self.coast_time, "tracker.coast_time [s]", 0.0, 86400.0, low_open=True)
        _check(self.initial_speed_std, "tracker.initial_speed_std [m/s]", 0.0, 100.0,
               low_open=True)
        _check(self.assumed_length, "tracker.assumed_length [m]", 0.0, 500.0, low_open=True)
        _check(self.assumed_beam, "tracker.assumed_beam [m]", 0.0, 100.0, low_open=True)


@dataclass(frozen=True)
class PerceptionConfig:
    """What stands between the world and the CA system.

    navigation: the own ship's sensors. ais: one entry per obstacle, in
    scenario order (None: that target carries no AIS). radar: None for
    none. tracker: how detections become tracks. A Kalman tracker needs a
    sensor; the perfect tracker reports the truth and takes none.
    """

    navigation: NavigationConfig = NavigationConfig()
    ais: tuple[AISConfig | None, ...] = ()
    radar: RadarConfig | None = None
    tracker: TrackerConfig = TrackerConfig()

    def __post_init__(self) -> None:
        object.__setattr__(self, "ais", tuple(self.ais))
        sensors = self.radar is not None or any(a is not None for a in self.ais)
        if self.tracker.kind == "kalman" and not sensors:
            raise ScenarioError("tracker.type kalman needs a sensor: give radar, or AIS on at "
                                "least one target (or use tracker type perfect)")
        if self.tracker.kind == "perfect" and sensors:
            raise ScenarioError("tracker.type perfect reports the truth and uses no sensor; "
                                "remove ais and radar, or use tracker type kalman")
        mmsis = [a.mmsi for a in self.ais if a is not None]
        if len(set(mmsis)) != len(mmsis):
            raise ScenarioError(f"ais MMSIs {mmsis} are not allowed: they must be unique")

    @property
    def is_random(self) -> bool:
        """True when what the CA receives depends on the run seed."""
        return (self.navigation.is_random or self.radar is not None
                or any(a is not None for a in self.ais))
