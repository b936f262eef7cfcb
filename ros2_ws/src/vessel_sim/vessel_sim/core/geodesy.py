"""A scenario's datum: geographic coordinates (WGS 84) to the simulator's local NED frame and back.

A scenario that gives ``origin: {lat, lon}`` (degrees, WGS 84) may give
positions as latitude/longitude; the simulator's frame stays local NED
(x north, y east, metres) with its origin at the datum. The projection is
the azimuthal equidistant one centred on the datum, on the WGS 84
ellipsoid (PROJ's ``aeqd``, through ``pyproj``): the distance and the
azimuth from the datum to any point are the geodesic's exactly, and the
planar distance between two points within r of the datum differs from the
geodesic distance by at most about 3 mm for r = 10 km, 2 cm for 20 km and
0.4 m for 50 km (docs/scenarios.md, "Geographic coordinates";
``vessel_sim/test/test_geodesy.py`` measures it against ``pyproj.Geod``).
Courses in a scenario stay grid courses, clockwise from the frame's north
(the datum's meridian).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pyproj import Transformer

#: The latitudes [deg] a datum may have: the frame's north is undefined at a pole.
MAX_DATUM_LATITUDE = 89.0
#: The projection, for records (MCAP metadata) and messages.
PROJECTION = "azimuthal equidistant (PROJ aeqd) on WGS 84, centred on the datum"


@dataclass(frozen=True)
class Datum:
    """The geographic position of the NED frame's origin: lat, lon [deg], WGS 84."""

    lat: float
    lon: float

    def __post_init__(self) -> None:
        if not (isinstance(self.lat, float) and math.isfinite(self.lat)
                and abs(self.lat) <= MAX_DATUM_LATITUDE):
            raise ValueError(f"latitude {self.lat!r} deg is not allowed: it must be in "
                             f"[-{MAX_DATUM_LATITUDE:g}, {MAX_DATUM_LATITUDE:g}]")
        if not (isinstance(self.lon, float) and math.isfinite(self.lon)
                and abs(self.lon) <= 180.0):
            raise ValueError(f"longitude {self.lon!r} deg is not allowed: it must be in "
                             "[-180, 180]")

    def to_ned(self, lat: float, lon: float) -> tuple[float, float]:
        """(north, east) [m] of the point at ``lat``, ``lon`` [deg]."""
        east, north = _forward(self.lat, self.lon).transform(lon, lat, errcheck=True)
        return float(north), float(east)

    def to_geographic(self, north: float, east: float) -> tuple[float, float]:
        """(lat, lon) [deg] of the point ``north``, ``east`` [m] of the frame."""
        lon, lat = _forward(self.lat, self.lon).transform(east, north, direction="INVERSE",
                                                           errcheck=True)
        return float(lat), float(lon)

    def record(self) -> dict[str, str]:
        """The datum as text, for a run file's metadata (``autosim.datum``)."""
        return {"lat": repr(self.lat), "lon": repr(self.lon), "frame": "ned",
                "projection": PROJECTION}


@lru_cache(maxsize=16)
def _forward(lat: float, lon: float) -> "Transformer":
    # Imported here: pyproj takes 0.4 s to import, and most scenarios have no datum.
    from pyproj import CRS, Transformer

    crs = CRS.from_proj4(f"+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +datum=WGS84 +units=m "
                         "+no_defs")
    return Transformer.from_crs("EPSG:4326", crs, always_xy=True)


__all__ = ["Datum", "MAX_DATUM_LATITUDE", "PROJECTION"]
