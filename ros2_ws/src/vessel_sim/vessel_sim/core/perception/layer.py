"""The perception layer of one run: sensors and tracker between the true world and the CA system.

    layer = PerceptionLayer(config, scenario, streams, truth_at_0)
    layer.advance(truth)                 # every simulation sample, in order
    perceived = layer.perceive(truth)    # at a decision sample, after advance

``advance`` processes every sensor event since the previous sample in time
order: AIS reports arrive (``received``), radar scans happen; the world at
an event between samples is interpolated (``truth.py``). AIS reports sent
before t = 0 are generated at construction. ``perceive`` gives the
CA system's input at the sample: the measured own ship and the confirmed
tracks predicted to that time (Kalman tracker), or the truth as tracks
(perfect tracker), with the AIS reports received and the radar scans made
since the previous input (what the recording keeps beside the truth).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ..seeding import RandomStreams
from .ais import AISReport, AISTransponder
from .config import PerceptionConfig
from .navigation import Navigation
from .radar import Radar
from .tracker import KalmanTracker, radar_measurements
from .truth import TruthSample, truth_at
from .types import AISReceived, PerceivedInput, RadarPicture, Track, TrackSource

if TYPE_CHECKING:  # the scenario module imports the perception settings
    from ..scenario import Scenario

_ZERO_COVARIANCE = (0.0,) * 16


class PerceptionLayer:
    """Sensors and tracker of one run of ``scenario`` (see the module docstring)."""

    def __init__(self, config: PerceptionConfig, scenario: Scenario, streams: RandomStreams,
                 start: TruthSample) -> None:
        self.config = config
        own = scenario.ownship
        self._navigation = Navigation(config.navigation, own.id, own.length, own.beam, streams)
        ids = scenario.obstacle_ids
        self._transponders = [
            AISTransponder(ais, index, obstacle.initial.length, obstacle.initial.beam,
                           streams.generator(f"ais/{ids[index]}"), start)
            for index, (ais, obstacle) in enumerate(zip(config.ais, scenario.obstacles))
            if ais is not None]
        self._radar = None
        if config.radar is not None:
            self._radar = Radar(config.radar, [streams.generator(f"radar/{i}") for i in ids],
                                streams.generator("radar/clutter"),
                                streams.generator("radar/scan"))
        self._tracker = None
        if config.tracker.kind == "kalman":
            self._tracker = KalmanTracker(config.tracker, config.radar, config.navigation,
                                          {a.mmsi: a for a in config.ais if a is not None})
        self._pending: list[AISReport] = []
        self._previous: TruthSample | None = None
        self._received: list[AISReceived] = []  # since the previous input
        self._scans: list[RadarPicture] = []
        self.advance(start)

    def advance(self, truth: TruthSample) -> None:
        """Process the sensor events after the previous sample up to ``truth.t``
        (kept for the next input: :meth:`perceive`)."""
        before = self._previous
        for transponder in self._transponders:
            self._pending.extend(transponder.reports(before, truth))
        events: list[tuple[float, int, int, object]] = []
        arrived = [r for r in self._pending if r.received <= truth.t]
        if arrived:
            self._pending = [r for r in self._pending if r.received > truth.t]
            events.extend((r.received, 0, r.mmsi, r) for r in arrived)
        if self._radar is not None:
            events.extend((t, 1, 0, None) for t in self._radar.scan_times(truth.t))
        for time, kind, _, report in sorted(events, key=lambda e: e[:3]):
            if kind == 0:
                if self._tracker is not None:
                    self._tracker.ais_report(report)
                self._received.append(AISReceived(
                    report.mmsi, report.time, report.received, report.north, report.east,
                    report.sog, report.cog, report.length, report.beam))
                continue
            world = truth_at(truth, None, time) if before is None else truth_at(before, truth,
                                                                                time)
            scan = self._radar.scan(world)
            position, heading = self._navigation.fix(world)
            if self._tracker is not None:
                z, r = radar_measurements(scan, position, heading, self.config.radar,
                                          self.config.navigation)
                self._tracker.radar_scan(time, z, r, position)
            self._scans.append(RadarPicture(time, float(position[0]), float(position[1]),
                                            float(heading), tuple(scan.range.tolist()),
                                            tuple(scan.bearing.tolist())))
        self._previous = truth

    def perceive(self, truth: TruthSample) -> PerceivedInput:
        """The CA system's input at ``truth.t``, the sample last given to ``advance``."""
        tracker = self.config.tracker
        own = self._navigation.measure(truth)
        if self._tracker is not None:
            tracks = self._tracker.tracks(truth.t)
        else:
            tracks = tuple(Track(k, TrackSource.PERFECT, s.north, s.east,
                                 s.speed * math.cos(s.course), s.speed * math.sin(s.course),
                                 s.course, s.speed, _ZERO_COVARIANCE, truth.t, 0.0, s.length,
                                 s.beam, 0)
                           for k, s in enumerate(truth.states[1:], start=1))
        received, scans = tuple(self._received), tuple(self._scans)
        self._received, self._scans = [], []
        return PerceivedInput(truth.t, own, tracks, tracker.assumed_length, tracker.assumed_beam,
                              received, scans)
