"""What the CA system receives when perception is on: its measured own state and the tracks.

Flat, frozen records of plain numbers (no numpy), so a node translates
each field 1:1 into a message field. Frame NED (x north, y east), angles in
radians clockwise from north, SI units. "Unknown" is 0 where a message has
no null: ``length``/``beam`` 0 = no AIS static data, ``mmsi`` 0 = no AIS.

Besides the tracks, an input carries the raw sensor data behind it: the AIS
reports received and the radar scans made since the previous input
(:class:`AISReceived`, :class:`RadarPicture`), as the own ship has them
(no record names the target it came from).

``PerceivedInput.obstacles()`` turns the tracks into plain
``VesselState``s, what a CA node that knows only today's ``TrafficState``
reads (ids ``track_<id>``, the tracker's assumed hull where the size is
unknown). The built-in BC-MPC plans on those.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

from ..state import VesselState


class TrackSource(enum.IntEnum):
    """Which sensors have updated a track so far."""

    PERFECT = 0
    """The perfect tracker: the ground truth."""
    AIS = 1
    RADAR = 2
    FUSED = 3
    """Both AIS and radar."""


#: Order of a track's state and of its 4 x 4 covariance (row-major).
TRACK_STATE = ("north", "east", "velocity_north", "velocity_east")


@dataclass(frozen=True, slots=True)
class Track:
    """One confirmed track, predicted to the time of the input.

    id: the tracker's track number (>= 1, never reused in a run).
    north, east [m]; velocity_north, velocity_east [m/s]; course [rad, in
    (-pi, pi]] and speed [m/s] over ground, from the velocity.
    covariance: 16 floats, the 4 x 4 covariance over ``TRACK_STATE``
    (m², m²/s, m²/s²), row-major. age: since the track was started [s].
    time_since_update: since its last measurement [s]. length, beam [m]
    from AIS static data (0: unknown). mmsi: its AIS identity (0: none).
    """

    id: int
    source: TrackSource
    north: float
    east: float
    velocity_north: float
    velocity_east: float
    course: float
    speed: float
    covariance: tuple[float, ...]
    age: float
    time_since_update: float
    length: float
    beam: float
    mmsi: int

    def vessel_state(self, assumed_length: float, assumed_beam: float) -> VesselState:
        """The track as a VesselState (yaw rate 0: a constant-velocity track)."""
        known = self.length > 0.0 and self.beam > 0.0
        return VesselState(f"track_{self.id}", self.north, self.east, self.course, self.speed,
                           0.0, self.length if known else assumed_length,
                           self.beam if known else assumed_beam)


@dataclass(frozen=True, slots=True)
class MeasuredOwnShip:
    """The own ship as its navigation sensors report it.

    north, east [m]: GNSS position. course, speed: course [rad] and speed
    [m/s] over ground from the GNSS velocity. heading [rad]: gyro compass.
    yaw_rate [rad/s]: rate of turn. speed_through_water [m/s]: speed log.
    length, beam [m]: its own hull (known).
    """

    id: str
    north: float
    east: float
    course: float
    speed: float
    heading: float
    yaw_rate: float
    speed_through_water: float
    length: float
    beam: float

    def vessel_state(self) -> VesselState:
        """The measured own ship as a VesselState (over ground, as the contract says)."""
        return VesselState(self.id, self.north, self.east, self.course, self.speed,
                           self.yaw_rate, self.length, self.beam)


@dataclass(frozen=True, slots=True)
class AISReceived:
    """One AIS position report as received: ``mmsi``; ``time`` of its position
    and ``received`` [s]; ``north``, ``east`` [m]; ``sog`` [m/s]; ``cog`` [rad,
    [0, 2 pi)]; ``length``, ``beam`` [m] from static data."""

    mmsi: int
    time: float
    received: float
    north: float
    east: float
    sog: float
    cog: float
    length: float
    beam: float


@dataclass(frozen=True, slots=True)
class RadarPicture:
    """One radar scan as the own ship has it: at ``t`` [s], its GNSS fix
    (``own_north``, ``own_east`` [m]) and gyro heading ``own_heading`` [rad],
    and the detections' ``range`` [m] and ``bearing`` [rad, relative to the
    heading, clockwise], targets and clutter alike."""

    t: float
    own_north: float
    own_east: float
    own_heading: float
    range: tuple[float, ...]
    bearing: tuple[float, ...]


@dataclass(frozen=True, slots=True)
class PerceivedInput:
    """The CA system's input at one decision sample: t [s], the measured own
    ship and the confirmed tracks (by id); assumed_length/beam [m] stand in
    for a track's unknown hull in :meth:`obstacles`. ``ais_reports`` and
    ``radar_scans``: the sensor data since the previous input (the first
    input: since the run started), in time order."""

    t: float
    ownship: MeasuredOwnShip
    tracks: tuple[Track, ...]
    assumed_length: float
    assumed_beam: float
    ais_reports: tuple[AISReceived, ...] = ()
    radar_scans: tuple[RadarPicture, ...] = ()

    def obstacles(self) -> tuple[VesselState, ...]:
        """The tracks as VesselStates, in track order."""
        return tuple(track.vessel_state(self.assumed_length, self.assumed_beam)
                     for track in self.tracks)

