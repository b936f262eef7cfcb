"""Geographic coordinates in scenario files: the datum's projection, measured, and its refusals.

The projection (``vessel_sim.core.geodesy``) is checked against an
independent computation, ``pyproj.Geod`` (geodesics on WGS 84, Karney's
algorithm): the error bounds docs/scenarios.md states are the ones measured
here. A scenario written in latitude/longitude builds the same scenario as
its twin in local metres, and hostile values are refused in one line naming
the key path.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import Geod

from scenario_texts import base_scenario
from vessel_sim.core import ScenarioFileError
from vessel_sim.core.geodesy import Datum
from vessel_sim.core.scenario_file import parse_scenario, scenario_datum

GEOD = Geod(ellps="WGS84")
# Datums from the equator to the Arctic (Trondheim fjord at 63.4 N, Svalbard at 78 N).
DATUMS = [(0.0, 0.0), (45.0, -63.5), (63.43, 10.39), (78.2, 15.6), (-33.9, 151.2)]
#: Radius of a scenario's extent [m] -> the largest error [m] of the planar distance
#: between two points within it (docs/scenarios.md, "Geographic coordinates").
STATED = {10_000.0: 0.005, 20_000.0: 0.03, 50_000.0: 0.5}


def _points_around(lat0, lon0, radius, count, rng):
    """``count`` geographic points within ``radius`` [m] of the datum, by geodesic."""
    azimuths = rng.uniform(-180.0, 180.0, count)
    distances = radius * np.sqrt(rng.uniform(0.0, 1.0, count))
    lons, lats, _ = GEOD.fwd(np.full(count, lon0), np.full(count, lat0), azimuths, distances)
    return lats, lons, azimuths, distances


@pytest.mark.parametrize("lat0, lon0", DATUMS)
def test_distance_and_azimuth_from_the_datum_are_the_geodesics(lat0, lon0):
    datum = Datum(lat0, lon0)
    lats, lons, azimuths, distances = _points_around(lat0, lon0, 50_000.0, 300,
                                                     np.random.default_rng(1))
    for lat, lon, azimuth, distance in zip(lats, lons, azimuths, distances):
        north, east = datum.to_ned(lat, lon)
        assert math.hypot(north, east) == pytest.approx(distance, abs=1e-6)
        if distance > 1.0:
            grid = math.degrees(math.atan2(east, north))
            assert (grid - azimuth + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-7)
        back = datum.to_geographic(north, east)
        assert back == pytest.approx((lat, lon), abs=1e-10)


@pytest.mark.parametrize("lat0, lon0", DATUMS)
@pytest.mark.parametrize("radius", sorted(STATED))
def test_planar_distances_within_the_extent_err_by_at_most_the_stated_bound(lat0, lon0,
                                                                           radius):
    datum = Datum(lat0, lon0)
    rng = np.random.default_rng(7)
    lats, lons, _, _ = _points_around(lat0, lon0, radius, 400, rng)
    ned = np.array([datum.to_ned(lat, lon) for lat, lon in zip(lats, lons)])
    first, second = slice(0, 200), slice(200, 400)
    planar = np.hypot(*(ned[first] - ned[second]).T)
    _, _, geodesic = GEOD.inv(lons[first], lats[first], lons[second], lats[second])
    error = np.abs(planar - geodesic).max()
    assert error <= STATED[radius], f"{error:.3g} m at {radius:g} m about {lat0}, {lon0}"


#: Radius [m] -> the largest angle [deg] between the frame's north and true north at a
#: point within it, over DATUMS (up to 78.2 N; it grows with the tangent of the latitude).
STATED_CONVERGENCE = {10_000.0: 0.45, 20_000.0: 0.9, 50_000.0: 2.2}


@pytest.mark.parametrize("radius", sorted(STATED_CONVERGENCE))
def test_the_frames_north_departs_from_true_north_by_at_most_the_stated_angle(radius):
    worst = 0.0
    for lat0, lon0 in DATUMS:
        datum = Datum(lat0, lon0)
        lats, lons, _, _ = _points_around(lat0, lon0, radius, 100, np.random.default_rng(3))
        for lat, lon in zip(lats, lons):
            # A 10 m leg due true north, as the frame sees it.
            north_lon, north_lat, _ = GEOD.fwd(lon, lat, 0.0, 10.0)
            (n0, e0), (n1, e1) = datum.to_ned(lat, lon), datum.to_ned(north_lat, north_lon)
            worst = max(worst, abs(math.degrees(math.atan2(e1 - e0, n1 - n0))))
    assert worst <= STATED_CONVERGENCE[radius], f"{worst:.3g} deg within {radius:g} m"


def _geographic(text, datum, positions):
    """``text`` with each local position replaced by its lat/lon (by geodesic, not
    by the bench's projection)."""
    for local, (north, east), template in positions:
        azimuth = math.degrees(math.atan2(east, north))
        lon, lat, _ = GEOD.fwd(datum[1], datum[0], azimuth, math.hypot(north, east))
        text = text.replace(local, template.format(lat=repr(lat), lon=repr(lon)), 1)
    return text


def test_a_scenario_in_latitude_longitude_is_its_twin_in_metres():
    local = base_scenario("local").replace(
        "  course: 0\n  speed: 10\n",
        "  north: 100\n  east: -50\n  course: 0\n  speed: 10\n").replace(
        "waypoints: [[0, 0], [4000, 0]]", "waypoints: [[100, -50], [4000, 300]]").replace(
        "initial: {type: collision, time: 100, course: 180 + theta, speed: speed}",
        "initial: {type: collision, time: 100, course: 180 + theta, speed: speed, "
        "point: {north: 1100, east: -40}}") + (
        "  - id: c\n"
        "    initial: {type: absolute, north: 2500, east: 900, course: 200, speed: 4}\n"
        "    behaviour:\n"
        "      type: waypoints\n"
        "      turn_rate: 3\n"
        "      acceptance_radius: 50\n"
        "      waypoints: [[1500, 600], [500, -800]]\n")
    datum = (63.43, 10.39)
    geographic = _geographic(local.replace("name: local", "name: geographic\norigin: "
                                                          "{lat: 63.43, lon: 10.39}"), datum, [
        ("north: 100\n  east: -50\n", (100, -50), "lat: {lat}\n  lon: {lon}\n"),
        ("[100, -50]", (100, -50), "{{lat: {lat}, lon: {lon}}}"),
        ("[4000, 300]", (4000, 300), "{{lat: {lat}, lon: {lon}}}"),
        ("point: {north: 1100, east: -40}", (1100, -40), "point: {{lat: {lat}, lon: {lon}}}"),
        ("north: 2500, east: 900", (2500, 900), "lat: {lat}, lon: {lon}"),
        ("[1500, 600]", (1500, 600), "{{lat: {lat}, lon: {lon}}}"),
        ("[500, -800]", (500, -800), "{{lat: {lat}, lon: {lon}}}"),
    ])
    assert "north" not in geographic and "[[" not in geographic
    values = {"theta": 20.0, "speed": 6.0}
    twin, built = (parse_scenario(t, "x.yaml").make(values) for t in (local, geographic))
    assert twin.datum is None and built.datum == Datum(*datum)
    for a, b in zip((twin.ownship, *(o.initial for o in twin.obstacles)),
                    (built.ownship, *(o.initial for o in built.obstacles))):
        assert (b.north, b.east) == pytest.approx((a.north, a.east), abs=1e-6)
        assert (b.course, b.speed) == pytest.approx((a.course, a.speed), abs=1e-9)
    assert np.allclose(built.route.waypoints_north, twin.route.waypoints_north, atol=1e-6)
    assert np.allclose(built.route.waypoints_east, twin.route.waypoints_east, atol=1e-6)
    follower, twin_follower = built.obstacles[2].behaviour, twin.obstacles[2].behaviour
    assert np.allclose(np.asarray(follower.waypoints_north),
                       np.asarray(twin_follower.waypoints_north), atol=1e-6)
    assert scenario_datum(geographic) == Datum(*datum) and scenario_datum(local) is None


def test_a_latitude_may_be_an_expression_of_the_parameters():
    text = base_scenario("swept").replace("name: swept", "name: swept\norigin: {lat: 60, lon: 5}")
    text = text.replace("  course: 0\n", "  lat: 60 + theta / 100000\n  lon: 5\n"
                                         "  course: 0\n", 1)
    spec = parse_scenario(text, "x.yaml")
    north = [spec.make(spec.with_defaults({"theta": t})).ownship.north for t in (0.0, 10.0)]
    assert north[0] == pytest.approx(0.0, abs=1e-9)
    # 1e-4 deg of latitude at 60 N: 11.1 m (the meridian arc).
    assert north[1] == pytest.approx(GEOD.inv(5, 60, 5, 60.0001)[2], abs=1e-6)


ORIGIN = "name: hostile\norigin: {lat: 63.43, lon: 10.39}"
FAR = GEOD.inv(10.39, 63.43, 10.39, 40.0)[2]  # [m] along the meridian, south
OWN_AT = "  course: 0\n"


def _origin(datum):
    return base_scenario("hostile").replace("name: hostile", f"name: hostile\norigin: {datum}")


def _own(text_at):
    return base_scenario("hostile").replace("name: hostile", ORIGIN).replace(
        OWN_AT, text_at + OWN_AT, 1)


# name -> (file text, the line's marker, the one-line message's part after "x.yaml:<line>: ")
HOSTILE = {
    "latitude beyond the pole": (_own("  lat: 95\n  lon: 10.39\n"), "lat: 95",
                                 "ownship.lat: 95 deg is not allowed: it must be in [-90, 90] deg"),
    "longitude NaN": (_own("  lat: 63.4\n  lon: .nan\n"), "lon: .nan",
                      "ownship.lon: must be finite, got nan"),
    "no datum": (base_scenario("hostile").replace(OWN_AT, "  lat: 63.4\n  lon: 10\n"
                                                          + OWN_AT), "lat: 63.4",
                 "ownship.lat: a latitude/longitude needs the scenario's datum: give origin: "
                 "{lat, lon} at the top level"),
    "datum beyond the pole": (_origin("{lat: 95, lon: 0}"), "origin:",
        "origin.lat: 95 deg is not allowed: it must be in [-89, 89] deg (the frame's north "
        "is undefined at a pole)"),
    "datum longitude NaN": (_origin("{lat: 60, lon: .nan}"), "origin:",
        "origin.lon: must be a finite number within +-1e+12, got nan"),
    "datum longitude beyond": (_origin("{lat: 60, lon: 181}"), "origin:",
        "origin.lon: 181 deg is not allowed: it must be in [-180, 180] deg"),
    "datum without a longitude": (_origin("{lat: 60}"), "origin:",
        "origin.lon: is required but missing"),
    "datum as an expression": (_origin("{lat: theta, lon: 0}"), "origin:",
        "origin.lat: must be a number, got str 'theta'"),
    "both kinds of position": (_own("  north: 5\n  lat: 63.4\n  lon: 10.39\n"),
                               "north: 5", "ownship.north: give a position as north/east or as "
                                           "lat/lon, not both"),
    "latitude without longitude": (_own("  lat: 63.4\n"), "  lat: 63.4\n",
                                   "ownship.lon: is required but missing"),
    "waypoint without longitude": (base_scenario("hostile").replace("name: hostile", ORIGIN)
                                   .replace("[[0, 0], [4000, 0]]", "[[0, 0], {lat: 63.5}]"),
                                   "waypoints:", "ownship.route.waypoints[1].lon: is required "
                                                 "but missing"),
    "waypoint with another key": (base_scenario("hostile").replace("name: hostile", ORIGIN)
                                  .replace("[[0, 0], [4000, 0]]",
                                           "[[0, 0], {lat: 63.5, lon: 10, alt: 3}]"),
                                  "waypoints:", "ownship.route.waypoints[1].alt: unknown key; "
                                                "allowed here: lat, lon"),
    "position beyond the frame": (_own("  lat: 40\n  lon: 10.39\n"), "lat: 40",
                                  f"ownship.lat: (40, 10.39) deg is ({-FAR:.0f}, 0) m from the "
                                  "datum (origin: 63.43, 10.39); a position must be within "
                                  "[-1e+06, 1e+06] m of it (at the declared defaults)"),
    "lat/lon in a relative initial": (base_scenario("hostile").replace("name: hostile", ORIGIN)
                                      .replace("range: 1500", "range: 1500\n      lat: 63.4"),
                                      "      lat: 63.4\n", "targets[1].initial.lat: unknown key"),
}


@pytest.mark.parametrize("case", HOSTILE)
def test_a_hostile_geographic_value_is_refused_in_one_line_naming_the_key_path(case):
    text, marker, message = HOSTILE[case]
    line = text[:text.index(marker)].count("\n") + 1
    with pytest.raises(ScenarioFileError) as error:
        parse_scenario(text, "x.yaml")
    assert "\n" not in str(error.value)
    assert str(error.value).startswith(f"x.yaml:{line}: {message}"), str(error.value)
