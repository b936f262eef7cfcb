"""A scenario file's ``perception:`` and ``environment:`` blocks, read and built.

    perception:
      preset: typical_coastal          # optional: start from a named preset
      radar: {clutter_rate: p_clutter} # then change what differs (any number may be
                                       # an expression of the declared parameters)
    environment:
      current: {speed: 0.5, direction: 90}

The schema, units and defaults are in ``docs/scenarios.md`` ("perception"
and "environment"). Reading checks the structure (unknown, missing and
mis-typed keys, unknown target ids) and compiles every number; building, at
every run's parameter values, checks each value against its range and the
settings against each other (a minimum radar range inside the range, M of N
with M <= N, a current slower than the own ship's cruise speed) and gives
the SI settings (``perception/config.py``, ``environment.py``). Angles in
the file are degrees. Problems are ``Problem``s at the offending line and
key path, as everywhere in the file.

Presets (``presets.py``) are mappings in the file's own terms laid under
the block: a key the file gives replaces the preset's (mappings merge key
by key; ``false`` removes a preset's sensor or disturbance), and a problem
in a value the preset supplied is reported at the ``preset:`` line.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Callable

from .environment import Current, Environment, Variation, Wind, check_current
from .errors import ScenarioError
from .file_reader import Field, Kind, Problem, Reader
from .perception.config import (TRACKERS, TRANSPONDER_CLASSES, AISConfig, NavigationConfig,
                                PERFECT_NAVIGATION, PerceptionConfig, RadarConfig, TrackerConfig,
                                m_of_n_problem)
from .presets import ENVIRONMENT_PRESETS, PERCEPTION_PRESETS
from .strict_yaml import LocatedDict, describe, join_path

#: The first MMSI of a scenario's targets (257: Norway's MID); target k gets this + k.
FIRST_MMSI = 257_000_001

_STD_M = Kind("m", 0.0, 1000.0)
_STD_MS = Kind("m/s", 0.0, 10.0)
_PROBABILITY = Kind("", 0.0, 1.0)
_COUNT = Kind("", 1.0, 1000.0)

#: file key -> (kind, file value -> SI value, settings field); every key optional.
_Leaves = Mapping[str, tuple[Kind, Callable[[float], Any], str]]

_GNSS: _Leaves = {
    "position_std": (_STD_M, float, "gnss_position_std"),
    "time_constant": (Kind("s", 0.0, 86400.0), float, "gnss_time_constant"),
    "velocity_std": (_STD_MS, float, "gnss_velocity_std")}
_GYRO: _Leaves = {
    "heading_std": (Kind("deg", 0.0, 45.0), math.radians, "heading_std"),
    "rate_std": (Kind("deg/s", 0.0, 57.0), math.radians, "rate_std")}
_LOG: _Leaves = {"speed_std": (_STD_MS, float, "speed_std")}
_NAVIGATION = {"gnss": _GNSS, "gyro": _GYRO, "log": _LOG}

_AIS: _Leaves = {
    "position_std": (_STD_M, float, "position_std"),
    "velocity_std": (_STD_MS, float, "velocity_std"),
    "latency": (Kind("s", 0.0, 600.0), float, "latency"),
    "dropout": (Kind("", 0.0, 1.0, high_open=True), float, "dropout"),
    "turning_rate": (Kind("deg/s", 0.0, 180.0), math.radians, "turning_rate")}
_AIS_TARGET: _Leaves = {**_AIS, "mmsi": (Kind("", 1.0, 999_999_999.0), int, "mmsi")}
_AIS_OTHER = ("class", "at_anchor")

_RADAR: _Leaves = {
    "range": (Kind("m", 0.0, 1e5, low_open=True), float, "range"),
    "min_range": (Kind("m", 0.0, 1e5), float, "min_range"),
    "period": (Kind("s", 0.0, 60.0, low_open=True), float, "period"),
    "range_std": (_STD_M, float, "range_std"),
    "bearing_std": (Kind("deg", 0.0, 45.0), math.radians, "bearing_std"),
    "detection_probability": (_PROBABILITY, float, "detection_probability"),
    "clutter_rate": (Kind("1/scan", 0.0, 1000.0), float, "clutter_rate")}

_TRACKER: _Leaves = {
    "process_noise": (Kind("m^2/s^3", 0.0, 100.0, low_open=True), float, "process_noise"),
    "gate": (Kind("", 0.0, 1.0, low_open=True, high_open=True), float, "gate"),
    "coast_time": (Kind("s", 0.0, 86400.0, low_open=True), float, "coast_time"),
    "initial_speed_std": (Kind("m/s", 0.0, 100.0, low_open=True), float, "initial_speed_std"),
    "assumed_length": (Kind("m", 0.0, 500.0, low_open=True), float, "assumed_length"),
    "assumed_beam": (Kind("m", 0.0, 100.0, low_open=True), float, "assumed_beam")}
_CONFIRM: _Leaves = {"hits": (_COUNT, int, "confirm_hits"),
                     "scans": (_COUNT, int, "confirm_scans")}
_DELETE: _Leaves = {"misses": (_COUNT, int, "delete_misses"),
                    "scans": (_COUNT, int, "delete_scans")}
_COUNTS = {"confirm": _CONFIRM, "delete": _DELETE}

_CURRENT: _Leaves = {"speed": (Kind("m/s", 0.0, 10.0), float, "speed"),
                     "direction": (Kind("deg", -720.0, 720.0), math.radians, "direction")}
_WIND: _Leaves = {"speed": (Kind("m/s", 0.0, 60.0), float, "speed"),
                  "direction": (Kind("deg", -720.0, 720.0), math.radians, "direction")}
_VARIATION: _Leaves = {
    "speed_std": (_STD_MS, float, "speed_std"),
    "direction_std": (Kind("deg", 0.0, 180.0), math.radians, "direction_std"),
    "time_constant": (Kind("s", 0.0, 86400.0, low_open=True), float, "time_constant")}
_LEEWAY = Kind("", 0.0, 0.5)


# --- compiled numbers ------------------------------------------------------------

@dataclass(frozen=True)
class _Leaf:
    """A compiled number of a block: its field, its SI conversion and settings name."""

    field: Field
    convert: Callable[[float], Any]
    name: str

    def value(self, env: Mapping[str, float]) -> Any:
        value = self.field.value(env)
        if self.convert is int:
            if not float(value).is_integer():
                self.field.fail(f"{value:g} is not allowed: it must be a whole number")
            return int(value)
        return self.convert(value)


@dataclass(frozen=True)
class _Group:
    """The given numbers of one mapping, plus its fixed (non-numeric) settings."""

    line: int
    path: str
    leaves: tuple[_Leaf, ...]
    fixed: Mapping[str, Any]

    def values(self, env: Mapping[str, float]) -> dict[str, Any]:
        return {**self.fixed, **{leaf.name: leaf.value(env) for leaf in self.leaves}}

    def make(self, settings: type, env: Mapping[str, float], **extra: Any) -> Any:
        """``settings(**values)``; its own checks (relations between values) become
        a problem at this mapping."""
        try:
            return settings(**self.values(env), **extra)
        except ScenarioError as error:
            raise Problem(self.line, self.path, str(error)) from None


def _leaves(reader: Reader, data: LocatedDict, path: str, spec: _Leaves,
            other: Sequence[str] = ()) -> tuple[_Leaf, ...]:
    """Every given key of ``data``, all in ``spec`` (or ``other``, read by the caller)."""
    reader.mapping(data, data.line, path, (), tuple(spec) + tuple(other))
    return tuple(_Leaf(reader.number(data, key, path, spec[key][0]), spec[key][1], spec[key][2])
                 for key in spec if key in data)


# --- presets ----------------------------------------------------------------------

def _located(value: object, line: int) -> object:
    """A preset's plain value as the YAML reader would give it, every item at ``line``."""
    if not isinstance(value, Mapping):
        return value
    result = LocatedDict(line)
    for key, item in value.items():
        result[key] = _located(item, line)
        result.key_lines[key] = line
    return result


def _overlay(under: LocatedDict, over: LocatedDict) -> LocatedDict:
    """``over`` laid on ``under``: mappings merge key by key, anything else replaces."""
    result = LocatedDict(over.line)
    for source in (under, over):
        for key, value in source.items():
            if isinstance(value, LocatedDict) and isinstance(result.get(key), LocatedDict):
                value = _overlay(result[key], value)
            result[key] = value
            result.key_lines[key] = source.line_of(key)
    return result


def _with_preset(reader: Reader, value: object, line: int, path: str,
                 presets: Mapping[str, Mapping[str, object]], keys: Sequence[str]
                 ) -> LocatedDict:
    """The block ``value`` (at ``line``) laid over its preset, if it names one."""
    data = reader.mapping(value, line, path, (), ("preset",) + tuple(keys))
    if "preset" not in data:
        return data
    name = reader.choice(data, "preset", path, tuple(presets))
    return _overlay(_located(presets[name], data.line_of("preset")), _without(data, ("preset",)))


def _without(data: LocatedDict, keys: Sequence[str]) -> LocatedDict:
    """``data`` less ``keys``, lines kept."""
    result = LocatedDict(data.line)
    for key, value in data.items():
        if key not in keys:
            result[key] = value
            result.key_lines[key] = data.line_of(key)
    return result


def _part(reader: Reader, data: LocatedDict, key: str, path: str) -> LocatedDict | None:
    """``data[key]`` as a mapping, or None if absent or ``false``."""
    if key not in data or data[key] is False:
        return None
    value = data[key]
    if value is None:
        value = LocatedDict(data.line_of(key))
    return reader.mapping(value, data.line_of(key), join_path(path, key), (),
                          tuple(value) if isinstance(value, LocatedDict) else ())


# --- perception --------------------------------------------------------------------

@dataclass(frozen=True)
class _AISBlock:
    """The AIS settings common to all targets and each target's own."""

    common: _Group
    targets: Mapping[str, _Group | None]


@dataclass(frozen=True)
class PerceptionBlock:
    """A compiled ``perception:`` block; ``build`` makes the settings of one run."""

    line: int
    navigation: _Group | None
    navigation_parts: tuple[_Group, ...]
    ais: _AISBlock | None
    radar: _Group | None
    tracker: _Group
    tracker_parts: tuple[_Group, ...]

    def build(self, env: Mapping[str, float], target_ids: Sequence[str]) -> PerceptionConfig:
        navigation = PERFECT_NAVIGATION
        if self.navigation is not None:
            values = {}
            for group in self.navigation_parts:
                values.update(group.values(env))
            navigation = _make(NavigationConfig, values, self.navigation.line,
                               self.navigation.path)
        ais = tuple(self._ais(env, index, target) for index, target in enumerate(target_ids))
        radar = None
        if self.radar is not None:
            values = self.radar.values(env)
            low = values.get("min_range", RadarConfig.min_range)
            high = values.get("range", RadarConfig.range)
            if low >= high:
                raise Problem(self.radar.line, self.radar.path, f"min_range {low:g} m is not "
                                                                f"allowed: it must be below the "
                                                                f"range {high:g} m")
            radar = self.radar.make(RadarConfig, env)
        values = self.tracker.values(env)
        for group in self.tracker_parts:
            counts = group.values(env)
            values.update(counts)
            (word, field), (_, scans_field) = ((key, spec[2]) for key, spec in
                                               _COUNTS[group.path.rsplit(".", 1)[1]].items())
            problem = m_of_n_problem(counts.get(field, getattr(TrackerConfig, field)),
                                     counts.get(scans_field, getattr(TrackerConfig, scans_field)),
                                     word)
            if problem is not None:
                raise Problem(group.line, group.path, problem)
        tracker = _make(TrackerConfig, values, self.tracker.line, self.tracker.path)
        try:
            return PerceptionConfig(navigation, ais, radar, tracker)
        except ScenarioError as error:
            raise Problem(self.line, "perception", str(error)) from None

    def _ais(self, env: Mapping[str, float], index: int, target: str) -> AISConfig | None:
        if self.ais is None:
            return None
        values = {"mmsi": FIRST_MMSI + index, **self.ais.common.values(env)}
        group = self.ais.common
        if target in self.ais.targets:
            group = self.ais.targets[target]
            if group is None:
                return None
            values.update(group.values(env))
        return _make(AISConfig, values, group.line, group.path)


def _make(settings: type, values: dict[str, Any], line: int, path: str) -> Any:
    try:
        return settings(**values)
    except ScenarioError as error:
        raise Problem(line, path, str(error)) from None


def read_perception(reader: Reader, top: LocatedDict, target_ids: Sequence[str]
                    ) -> PerceptionBlock | None:
    """The ``perception:`` block of the file's ``top`` mapping, or None."""
    if "perception" not in top:
        return None
    data = _with_preset(reader, top["perception"], top.line_of("perception"), "perception",
                        PERCEPTION_PRESETS, ("navigation", "ais", "radar", "tracker"))
    navigation, navigation_parts = None, []
    given = _part(reader, data, "navigation", "perception")
    if given is not None:
        reader.mapping(given, given.line, "perception.navigation", (), tuple(_NAVIGATION))
        navigation = _Group(given.line, "perception.navigation", (), {})
        for key, spec in _NAVIGATION.items():
            part = _part(reader, given, key, "perception.navigation")
            if part is not None:
                path = f"perception.navigation.{key}"
                navigation_parts.append(_Group(part.line, path, _leaves(reader, part, path,
                                                                        spec), {}))
    ais = None
    given = _part(reader, data, "ais", "perception")
    if given is not None:
        ais = _read_ais(reader, given, target_ids)
    radar = None
    given = _part(reader, data, "radar", "perception")
    if given is not None:
        radar = _Group(given.line, "perception.radar",
                       _leaves(reader, given, "perception.radar", _RADAR), {})
    tracker, parts = _read_tracker(reader, data, default_kind="kalman" if (
        ais is not None or radar is not None) else "perfect")
    return PerceptionBlock(top.line_of("perception"), navigation, tuple(navigation_parts), ais, radar, tracker,
                           parts)


def _ais_fixed(reader: Reader, data: LocatedDict, path: str) -> dict[str, Any]:
    fixed: dict[str, Any] = {}
    if "class" in data:
        fixed["transponder_class"] = reader.choice(data, "class", path, TRANSPONDER_CLASSES)
    if "at_anchor" in data:
        if not isinstance(data["at_anchor"], bool):
            raise Problem(data.line_of("at_anchor"), f"{path}.at_anchor",
                          f"must be true or false, got {describe(data['at_anchor'])}")
        fixed["at_anchor"] = data["at_anchor"]
    return fixed


def _read_ais(reader: Reader, data: LocatedDict, target_ids: Sequence[str]) -> _AISBlock:
    path = "perception.ais"
    reader.mapping(data, data.line, path, (), tuple(_AIS) + _AIS_OTHER + ("targets",))
    located = _without(data, ("targets",))
    group = _Group(data.line, path, _leaves(reader, located, path, _AIS, _AIS_OTHER),
                   _ais_fixed(reader, located, path))
    targets: dict[str, _Group | None] = {}
    if "targets" in data:
        given = reader.mapping(data["targets"], data.line_of("targets"), f"{path}.targets", (),
                               tuple(target_ids))
        for target, value in given.items():
            target_path = f"{path}.targets.{target}"
            if value is False:
                targets[target] = None
                continue
            item = reader.mapping(value, given.line_of(target), target_path, (),
                                  tuple(_AIS_TARGET) + _AIS_OTHER)
            targets[target] = _Group(item.line, target_path,
                                     _leaves(reader, item, target_path, _AIS_TARGET, _AIS_OTHER),
                                     _ais_fixed(reader, item, target_path))
    return _AISBlock(group, targets)


def _read_tracker(reader: Reader, data: LocatedDict, default_kind: str
                  ) -> tuple[_Group, tuple[_Group, ...]]:
    path = "perception.tracker"
    given = _part(reader, data, "tracker", "perception")
    if given is None:
        if "tracker" in data:
            raise Problem(data.line_of("tracker"), path, "cannot be false: a perception "
                                                         "layer has a tracker (type perfect "
                                                         "reports the truth)")
        return _Group(data.line, path, (), {"kind": default_kind}), ()
    kind = default_kind
    if "type" in given:
        kind = reader.choice(given, "type", path, TRACKERS)
    parts = []
    for key, spec in _COUNTS.items():
        part = _part(reader, given, key, path)
        if part is not None:
            part_path = f"{path}.{key}"
            parts.append(_Group(part.line, part_path, _leaves(reader, part, part_path, spec), {}))
    rest = _without(given, ("type", "confirm", "delete"))
    return _Group(given.line, path, _leaves(reader, rest, path, _TRACKER),
                  {"kind": kind}), tuple(parts)


# --- environment -------------------------------------------------------------------

@dataclass(frozen=True)
class _Disturbance:
    group: _Group
    variation: _Group | None


@dataclass(frozen=True)
class EnvironmentBlock:
    """A compiled ``environment:`` block; ``build`` makes the disturbances of one run."""

    line: int
    current: _Disturbance | None
    wind: _Disturbance | None
    leeway: Mapping[str, _Leaf] | _Leaf | None

    def build(self, env: Mapping[str, float], vessel_ids: Sequence[str],
              cruise_speed: float) -> Environment:
        current = wind = None
        if self.current is not None:
            current = self.current.group.make(Current, env,
                                              variation=self._variation(self.current, env))
            try:
                check_current(current, cruise_speed)
            except ScenarioError as error:
                raise Problem(self.current.group.line, self.current.group.path,
                              str(error)) from None
        if self.wind is not None:
            if isinstance(self.leeway, _Leaf):
                leeway = (self.leeway.value(env),) * len(vessel_ids)
            else:
                leeway = tuple(self.leeway[v].value(env) for v in vessel_ids)
            wind = self.wind.group.make(Wind, env, leeway=leeway,
                                        variation=self._variation(self.wind, env))
        return Environment(current, wind)

    @staticmethod
    def _variation(part: _Disturbance, env: Mapping[str, float]) -> Variation | None:
        if part.variation is None:
            return None
        return part.variation.make(Variation, env)


def read_environment(reader: Reader, top: LocatedDict, vessel_ids: Sequence[str]
                     ) -> EnvironmentBlock | None:
    """The ``environment:`` block of the file's ``top`` mapping, or None."""
    if "environment" not in top:
        return None
    data = _with_preset(reader, top["environment"], top.line_of("environment"), "environment",
                        ENVIRONMENT_PRESETS, ("current", "wind"))
    current = wind = leeway = None
    given = _part(reader, data, "current", "environment")
    if given is not None:
        current = _disturbance(reader, given, "environment.current", _CURRENT, ())
    given = _part(reader, data, "wind", "environment")
    if given is not None:
        wind = _disturbance(reader, given, "environment.wind", _WIND, ("leeway",))
        leeway = _read_leeway(reader, given, vessel_ids)
    if current is None and wind is None:
        raise Problem(data.line, "environment", "needs a current, a wind or both")
    return EnvironmentBlock(data.line, current, wind, leeway)


def _disturbance(reader: Reader, data: LocatedDict, path: str, spec: _Leaves,
                 other: Sequence[str]) -> _Disturbance:
    reader.mapping(data, data.line, path, ("speed", "direction"),
                   tuple(spec) + ("variation",) + tuple(other))
    rest = _without(data, ("variation",) + tuple(other))
    variation = None
    part = _part(reader, data, "variation", path)
    if part is not None:
        reader.mapping(part, part.line, f"{path}.variation", tuple(_VARIATION))
        variation = _Group(part.line, f"{path}.variation",
                           _leaves(reader, part, f"{path}.variation", _VARIATION), {})
    return _Disturbance(_Group(data.line, path, _leaves(reader, rest, path, spec), {}),
                        variation)


def _read_leeway(reader: Reader, wind: LocatedDict, vessel_ids: Sequence[str]
                 ) -> Mapping[str, _Leaf] | _Leaf:
    path = "environment.wind.leeway"
    if "leeway" not in wind:
        raise Problem(wind.line, path, "is required: each vessel's drift as a fraction of the "
                                       "wind speed (one number for all, or one per vessel id)")
    value = wind["leeway"]
    if not isinstance(value, LocatedDict):
        return _Leaf(reader.number(wind, "leeway", "environment.wind", _LEEWAY), float, "")
    given = reader.mapping(value, wind.line_of("leeway"), path, tuple(vessel_ids))
    return {vessel: _Leaf(reader.number(given, vessel, path, _LEEWAY), float, "")
            for vessel in vessel_ids}
