"""Reading a scenario file's YAML tree: located problems, numeric fields with units and ranges.

The pieces every part of a scenario file is read with (``scenario_file.py``
for the encounter, ``scenario_blocks.py`` for its ``perception:`` and
``environment:`` blocks): :class:`Problem` (a problem at a line and key
path; the caller adds the file), :class:`Kind` (a unit and plausible
range), :class:`Field` (a number or expression of the declared parameters,
checked against its kind when evaluated) and :class:`Reader` (mappings,
lists, text, numbers and choices of the loaded tree, with the key paths
of its messages).
"""
from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .expressions import Expression, ExpressionError, compile_expression, constant
from .geodesy import Datum
from .strict_yaml import LocatedDict, LocatedList, describe, join_path, shown

#: Most points of one list of [north, east] pairs (or {lat, lon} points).
MAX_WAYPOINTS = 1000


class Problem(Exception):
    """Internal: a problem at (line, path), given its source by the caller."""

    def __init__(self, line: int | None, path: str, problem: str) -> None:
        super().__init__(problem)
        self.line = line
        self.path = path
        self.problem = problem


# --- numeric fields -------------------------------------------------------------

@dataclass(frozen=True)
class Kind:
    """What a numeric field holds: its unit and plausible range (an open end exclusive)."""

    unit: str
    low: float
    high: float
    low_open: bool = False
    high_open: bool = False

    def allowed(self) -> str:
        return (f"{'(' if self.low_open else '['}{self.low:g}, {self.high:g}"
                f"{')' if self.high_open else ']'} {self.unit}").rstrip()

    def contains(self, value: float) -> bool:
        return ((value > self.low if self.low_open else value >= self.low)
                and (value < self.high if self.high_open else value <= self.high))


POSITION = Kind("m", -1e6, 1e6)
ANGLE = Kind("deg", -720.0, 720.0)
SPEED = Kind("m/s", 0.0, 50.0)
DISTANCE = Kind("m", 0.0, 1e6, low_open=True)
SIGNED_DISTANCE = Kind("m", -1e5, 1e5)
TIME = Kind("s", 0.0, 86400.0)
DURATION = Kind("s", 0.0, 86400.0, low_open=True)
HULL_LENGTH = Kind("m", 0.0, 500.0, low_open=True)
HULL_BEAM = Kind("m", 0.0, 100.0, low_open=True)
TURN_RATE = Kind("deg/s", 0.0, 90.0, low_open=True)
ACCELERATION = Kind("m/s^2", 0.0, 10.0, low_open=True)
MIN_RANGE = Kind("m", 0.0, 1e6)
ANY = Kind("", -1e12, 1e12)
LATITUDE = Kind("deg", -90.0, 90.0)
LONGITUDE = Kind("deg", -180.0, 180.0)


@dataclass(frozen=True)
class Field:
    """A numeric field of the file: where it is, its expression and its kind."""

    line: int
    path: str
    expression: Expression
    kind: Kind

    def value(self, env: Mapping[str, float]) -> float:
        try:
            value = self.expression.evaluate(env)
        except ExpressionError as error:
            raise Problem(self.line, self.path, str(error)) from None
        kind = self.kind
        if not kind.contains(value):
            shown = f"{value:g} {kind.unit}".strip()
            if self.expression.names:
                shown = f"{self.expression.text!r} = {shown}"
            self.fail(f"{shown} is not allowed: it must be in {kind.allowed()}")
        return value

    def fail(self, problem: str) -> None:
        raise Problem(self.line, self.path, problem)


@dataclass(frozen=True)
class GeoField:
    """One NED coordinate (``axis`` 0: north, 1: east) [m] of a position given as
    latitude/longitude [deg] (two fields), projected with the scenario's datum;
    it reads like a :class:`Field` (``line``, ``path``, ``value``, ``fail``)."""

    lat: Field
    lon: Field
    datum: Datum
    axis: int

    @property
    def line(self) -> int:
        return (self.lat, self.lon)[self.axis].line

    @property
    def path(self) -> str:
        return (self.lat, self.lon)[self.axis].path

    def value(self, env: Mapping[str, float]) -> float:
        lat, lon = self.lat.value(env), self.lon.value(env)
        position = self.datum.to_ned(lat, lon)
        if not all(POSITION.contains(v) for v in position):
            self.lat.fail(f"({lat:g}, {lon:g}) deg is ({position[0]:.0f}, {position[1]:.0f}) "
                          f"m from the datum (origin: {self.datum.lat:g}, {self.datum.lon:g}); "
                          f"a position must be within {POSITION.allowed()} of it")
        return position[self.axis]

    def fail(self, problem: str) -> None:
        raise Problem(self.line, self.path, problem)


Position = tuple["Field | GeoField", "Field | GeoField"]
#: The keys of a position: local metres, or latitude/longitude with a datum.
POSITION_KEYS = ("north", "east", "lat", "lon")


# --- the structure reader -------------------------------------------------------

class Reader:
    """Reads the loaded YAML tree; knows the names an expression may use."""

    def __init__(self) -> None:
        self.parameters: list[str] = []
        self.derived: list[str] = []
        self.datum: Datum | None = None  # the scenario's origin: {lat, lon}, if any

    def mapping(self, value: object, line: int, path: str, required: Sequence[str],
                optional: Sequence[str] = ()) -> LocatedDict:
        if not isinstance(value, LocatedDict):
            subject = "must" if path else "the scenario must"
            raise Problem(line, path, f"{subject} be a mapping, got {describe(value)}")
        allowed = tuple(required) + tuple(optional)
        for key in value:
            if key not in allowed:
                raise Problem(value.line_of(key), join_path(path, key),
                               f"unknown key; allowed here: {', '.join(allowed)}")
        for key in required:
            if key not in value:
                raise Problem(value.line, join_path(path, key), "is required but missing")
        return value

    def sequence(self, value: object, line: int, path: str, *, minimum: int,
                 maximum: int) -> LocatedList:
        if not isinstance(value, LocatedList):
            raise Problem(line, path, f"must be a list, got {describe(value)}")
        if not minimum <= len(value) <= maximum:
            wanted = f"at least {minimum}" if len(value) < minimum else f"at most {maximum}"
            raise Problem(line, path, f"has {len(value)} items; {wanted} are allowed")
        return value

    def text(self, data: LocatedDict, key: str, path: str, *, pattern: re.Pattern | None = None,
             default: str | None = None) -> str:
        if key not in data:
            return default  # type: ignore[return-value]
        value = data[key]
        if not isinstance(value, str) or not value.strip():
            raise Problem(data.line_of(key), join_path(path, key),
                           f"must be non-empty text, got {describe(value)}")
        if pattern is not None and not pattern.fullmatch(value):  # match() takes a final \n
            raise Problem(data.line_of(key), join_path(path, key),
                           f"{shown(value)} is not allowed: it must match {pattern.pattern}")
        return value

    def number(self, data: LocatedDict | LocatedList, key: Any, path: str, kind: Kind,
               default: float | None = None) -> Field:
        """The numeric field ``data[key]`` (an optional one takes ``default``)."""
        key_path = f"{path}[{key}]" if isinstance(key, int) else join_path(path, key)
        line = data.line_of(key)
        if isinstance(data, LocatedDict) and key not in data:
            if default is None:
                raise Problem(data.line, key_path, "is required but missing")
            return Field(line, key_path, constant(default), kind)
        return Field(line, key_path, self.expression(data[key], line, key_path), kind)

    def expression(self, value: object, line: int, path: str) -> Expression:
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise Problem(line, path, f"must be a number or an expression, got {describe(value)}")
        if isinstance(value, (int, float)):
            try:
                number = float(value)
            except OverflowError:
                raise Problem(line, path, f"the number {describe(value)} is too large") from None
            if not math.isfinite(number):
                raise Problem(line, path, f"must be finite, got {number}")
            return constant(number)
        try:
            expression = compile_expression(value)
        except ExpressionError as error:
            raise Problem(line, path, str(error)) from None
        known = set(self.parameters) | set(self.derived)
        for name in sorted(expression.names - known):
            raise Problem(line, path, f"unknown parameter {name!r}; declared: "
                                       f"{self._declared()}")
        return expression

    def _declared(self) -> str:
        listing = ", ".join(self.parameters) or "(none)"
        if self.derived:
            listing += f" (derived: {', '.join(self.derived)})"
        return listing

    def choice(self, data: LocatedDict, key: str, path: str, options: Sequence[str]) -> str:
        value = data[key]
        if value not in options:
            raise Problem(data.line_of(key), join_path(path, key),
                          f"{shown(value)} is not allowed; it must be one of: "
                          f"{', '.join(options)}")
        return value

    def exactly_one(self, data: LocatedDict, path: str, options: Sequence[str]) -> str:
        given = [key for key in options if key in data]
        if len(given) != 1:
            found = f"got {', '.join(given)}" if given else "got none"
            raise Problem(data.line, path, f"needs exactly one of {', '.join(options)}; {found}")
        return given[0]

    def position(self, data: LocatedDict, path: str, *,
                 default: float | None = None) -> Position:
        """The position in ``data``: ``north``/``east`` [m] (each taking ``default`` if
        missing, None: required), or ``lat``/``lon`` [deg], projected with the datum."""
        geographic = [key for key in ("lat", "lon") if key in data]
        if not geographic:
            return (self.number(data, "north", path, POSITION, default=default),
                    self.number(data, "east", path, POSITION, default=default))
        local = [key for key in ("north", "east") if key in data]
        if local:
            raise Problem(data.line_of(local[0]), join_path(path, local[0]),
                           "give a position as north/east or as lat/lon, not both")
        if self.datum is None:
            raise Problem(data.line_of(geographic[0]), join_path(path, geographic[0]),
                           "a latitude/longitude needs the scenario's datum: give "
                           "origin: {lat, lon} at the top level")
        lat = self.number(data, "lat", path, LATITUDE)
        lon = self.number(data, "lon", path, LONGITUDE)
        return GeoField(lat, lon, self.datum, 0), GeoField(lat, lon, self.datum, 1)

    def points(self, data: LocatedDict, key: str, path: str, *, minimum: int) -> list[Position]:
        """A list of [north, east] pairs [m] or, with a datum, {lat, lon} points [deg]."""
        key_path = join_path(path, key)
        items = self.sequence(data[key], data.line_of(key), key_path, minimum=minimum,
                              maximum=MAX_WAYPOINTS)
        pairs = []
        for index, item in enumerate(items):
            item_path = f"{key_path}[{index}]"
            if isinstance(item, LocatedDict):
                self.mapping(item, items.line_of(index), item_path, ("lat", "lon"))
                pairs.append(self.position(item, item_path))
                continue
            if not isinstance(item, LocatedList) or len(item) != 2:
                raise Problem(items.line_of(index), item_path,
                               f"must be a [north, east] pair in m or a {{lat, lon}} point, "
                               f"got {describe(item)}")
            pairs.append((self.number(item, 0, item_path, POSITION),
                          self.number(item, 1, item_path, POSITION)))
        return pairs
