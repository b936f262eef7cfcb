"""Parametric test case Σ and its candidate grid P (the paper's test points).

A case sweeps one or more scenario parameters over a range set in R^k
(paper, "Problem statement and scope") and fixes the others. The candidate
grid P is the full grid ``low:step:high`` per swept parameter, inclusive at
both ends, like the reference implementation (Case 1: θ = -160:1:160 deg,
321 points; Case 2: θ = -60:2:60 deg × U = 0:0.5:20 m/s, 2501 points).

A parameter without a step is a continuous range [low, high]; a case with
one, or with a grid too large to hold (:meth:`CaseDefinition.grid_fits`), is
searched on candidates instead of its grid (``search/falsifier.py``). A
point's identity in a search is :meth:`CaseDefinition.key`: its flat grid
index on a grid case, its values (stepped ones on their grid) otherwise.

Grid layout: the first parameter varies slowest (C order, ``indexing="ij"``),
so a flat grid index is ``numpy.ravel_multi_index(axis_indices, shape)``.
Values are built from integer counts with ``numpy.linspace`` so no float
drift accumulates and both ends are exact.

Values are in the parameter's own unit (deg, m/s, ...); the GP length scale
of a parameter is in the same unit (paper, Table 4). Angles are treated as
ordinary linear coordinates, as in the paper (the swept ranges never wrap).

This module also holds :class:`CampaignError` and the small value checks
that every definition (case, GP settings, YAML campaign) shares, so that
one bad value is always reported the same way, with the path of the item.
"""
from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from types import MappingProxyType

import numpy as np
from vessel_sim.core.strict_yaml import describe, replace_keys, shown, shown_path

#: Top-level scenario blocks a campaign case may replace with its own.
SCENARIO_BLOCKS = ("perception", "environment")

#: Names of campaigns, cases, parameters and requirements: at most 128 characters, so
#: that a run folder ``<campaign>-<time>`` or a scenario copy ``<case>.yaml`` is a file
#: name every file system takes (255 bytes).
NAME_PATTERN = re.compile(r"^[A-Za-z][A-Za-z0-9_-]{0,127}$")

#: Largest grid the grid search holds. The grid itself is small (k floats per
#: point) but the search keeps one posterior row per observation for every
#: point (see :func:`search_memory_bytes`); past this count even a short
#: search does not fit in memory, and a case is searched on candidates.
MAX_GRID_POINTS = 1_000_000

#: Most swept parameters a case may have: the candidate search's GP models
#: 6-12 (an encounter of three targets has 10); past 16 a budget of hundreds
#: of simulations learns nothing a model could use.
MAX_SWEPT_PARAMETERS = 16

#: Memory a search may use for its posterior caches, in bytes.
MAX_SEARCH_BYTES = 2 * 1024**3

# Relative tolerance for "(high - low) / step is an integer" and for
# recognising a point as lying on the grid.
_GRID_TOLERANCE = 1e-9


class CampaignError(ValueError):
    """A campaign, case or search definition is invalid.

    ``path`` names the offending item (e.g. ``cases[1].parameters.theta.step``)
    and ``problem`` says what is wrong and what is allowed.
    """

    def __init__(self, path: str, problem: str) -> None:
        # A file's name may be long and hold any character; the message stays one line.
        super().__init__(f"{shown_path(path)}: {problem}" if path else problem)
        self.path = path
        self.problem = problem

    def within(self, prefix: str) -> "CampaignError":
        """The same error with its path placed under ``prefix``."""
        if not self.path:
            return CampaignError(prefix, self.problem)
        joiner = "" if self.path.startswith("[") else "."
        return CampaignError(f"{prefix}{joiner}{self.path}", self.problem)


def check_number(value: object, path: str, *, minimum: float | None = None,
                 strict: bool = False) -> float:
    """``value`` as a finite float; bool is not a number.

    ``minimum`` is a lower bound, exclusive when ``strict``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = ""
        if isinstance(value, str) and _parses_as_float(value):
            # PyYAML (YAML 1.1) reads 1e3 as text; 1.0e3 is a float.
            hint = " (YAML reads exponents without a decimal point as text; write e.g. 1.0e3)"
        raise CampaignError(path, f"must be a number, got {describe(value)}{hint}")
    try:
        number = float(value)
    except OverflowError:  # an integer beyond float range (~1.8e308)
        raise CampaignError(path, f"must be a finite number, got {describe(value)}, beyond "
                                  "the range of a float") from None
    if not math.isfinite(number):
        raise CampaignError(path, f"must be finite, got {number}")
    if minimum is not None:
        if strict and not number > minimum:
            raise CampaignError(path, f"must be > {minimum:g}, got {shown(value)}")
        if not strict and not number >= minimum:
            raise CampaignError(path, f"must be >= {minimum:g}, got {shown(value)}")
    return number


def check_int(value: object, path: str, *, minimum: int | None = None) -> int:
    """``value`` as an int (no bool, no float) with an optional lower bound."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise CampaignError(path, f"must be an integer, got {describe(value)}")
    number = int(value)
    if minimum is not None and number < minimum:
        raise CampaignError(path, f"must be >= {minimum}, got {shown(number)}")
    return number


def check_bool(value: object, path: str) -> bool:
    """``value`` as a bool (YAML true/false only)."""
    if not isinstance(value, bool):
        raise CampaignError(path, f"must be true or false, got {describe(value)}")
    return value


def check_name(value: object, path: str) -> str:
    """``value`` as a name matching :data:`NAME_PATTERN`."""
    if not isinstance(value, str):
        raise CampaignError(path, f"must be a string, got {describe(value)}")
    if not NAME_PATTERN.fullmatch(value):  # match() would take a trailing newline
        raise CampaignError(path, f"must match {NAME_PATTERN.pattern} (a letter, then "
                                  f"letters, digits, _ or -; at most 128 characters), "
                                  f"got {shown(value)}")
    return value


def check_choice(value: object, path: str, choices: tuple[str, ...]) -> str:
    """``value`` as one of ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise CampaignError(path, f"must be one of {', '.join(choices)}, got {shown(value)}")
    return value


def _count(number: int) -> str:
    """A count for a message: exact up to 10^15, else in scientific notation (a step of
    1e-300 makes a grid of some 10^302 points)."""
    return f"{number:,}" if number < 10 ** 15 else f"{number:.2e}"


def _parses_as_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


@dataclass(frozen=True)
class ParameterRange:
    """One swept parameter: the grid ``low:step:high`` (both ends included), or
    the continuous range [low, high] when ``step`` is None.

    ``low``, ``high`` and ``step`` are in ``unit``; ``length_scale`` is the
    GP's ARD length scale for this parameter, also in ``unit``;
    ``resolution`` the narrowest failure region [unit] the user asked not to
    miss when the length scale was planned from it (else None).
    ``high - low`` must be a whole number of steps, so the grid ends exactly
    at ``high`` (a range that does not is refused, not silently shortened);
    a continuous range must have high > low.
    """

    name: str
    low: float
    high: float
    step: float | None
    length_scale: float
    unit: str
    resolution: float | None = None

    def __post_init__(self) -> None:
        check_name(self.name, "name")
        path = self.name
        low = check_number(self.low, f"{path}.low")
        high = check_number(self.high, f"{path}.high")
        step = (None if self.step is None else
                check_number(self.step, f"{path}.step", minimum=0.0, strict=True))
        check_number(self.length_scale, f"{path}.length_scale", minimum=0.0, strict=True)
        if not isinstance(self.unit, str) or not self.unit:
            raise CampaignError(f"{path}.unit", f"must be a non-empty string, got "
                                                f"{shown(self.unit)}")
        if low > high:
            raise CampaignError(f"{path}.high", f"must be >= low ({low:g}), got {high:g}")
        if step is None:
            if not high > low:
                raise CampaignError(f"{path}.high", f"a continuous range (no step) must have "
                                                    f"high > low ({low:g}), got {high:g}; a "
                                                    f"single value belongs under fixed")
        else:
            intervals = (high - low) / step
            if not math.isfinite(intervals):  # the range or its count of steps beyond float range
                raise CampaignError(f"{path}.step", f"high - low = {high - low:g} in steps of "
                                                    f"{step:g} is more values than any grid "
                                                    f"holds: use a coarser step or a smaller "
                                                    f"range")
            if high > low and round(intervals) == 0:  # the grid would be [low], dropping high
                raise CampaignError(f"{path}.step", f"high - low = {high - low:g} is less than "
                                                    f"one step {step:g}: the grid would end "
                                                    f"at low")
            if abs(intervals - round(intervals)) > _GRID_TOLERANCE * max(1.0, intervals):
                raise CampaignError(f"{path}.step", f"high - low = {high - low:g} must be a "
                                                    f"whole number of steps, got step {step:g}")
        for attribute, number in (("low", low), ("high", high), ("step", step),
                                  ("length_scale", float(self.length_scale))):
            object.__setattr__(self, attribute, number)

    @property
    def continuous(self) -> bool:
        """Whether the range has no step (any value in [low, high])."""
        return self.step is None

    @property
    def count(self) -> int:
        """Number of grid values, both ends included (a continuous range has none)."""
        if self.step is None:
            raise CampaignError(self.name, "is a continuous range; it has no grid values")
        return int(round((self.high - self.low) / self.step)) + 1

    @property
    def values(self) -> np.ndarray:
        """The grid values ``low, low + step, ..., high`` [unit]."""
        return np.linspace(float(self.low), float(self.high), self.count)

    def axis_index(self, value: float) -> int:
        """Index of ``value`` on this axis; raises if it is not a grid value."""
        if self.step is None:
            raise CampaignError(self.name, "is a continuous range; it has no grid index")
        position = (float(value) - self.low) / self.step
        index = int(round(position))
        if not 0 <= index < self.count or abs(position - index) > _GRID_TOLERANCE * max(1.0, abs(position)):
            raise CampaignError(self.name, f"{value!r} is not on the grid "
                                           f"{self.low:g}:{self.step:g}:{self.high:g} {self.unit}")
        return index

    def check_value(self, value: object) -> float:
        """``value`` as a float of this range: on the grid when stepped, in [low, high]
        when continuous; raises :class:`CampaignError` otherwise."""
        number = check_number(value, self.name)
        if self.step is not None:
            return float(self.values[self.axis_index(number)])
        if not self.low <= number <= self.high:
            raise CampaignError(self.name, f"{number!r} is outside the range "
                                           f"[{self.low:g}, {self.high:g}] {self.unit}")
        return number


def search_memory_bytes(n_points: int, n_dims: int, n_observations: int) -> int:
    """Estimated memory of one verifier's posterior caches, in bytes.

    The grid (k floats per point), mean/variance/acquisition (a few floats
    per point), one cached posterior row per observation per point and the
    Cholesky factor of the observations
    (:class:`test_manager.search.gp.GridPosterior`), all float64.
    """
    return 8 * (n_points * (n_dims + 4 + n_observations) + n_observations**2)


@dataclass(frozen=True)
class ScenarioSource:
    """A case's scenario file as the campaign uses it.

    ``text`` is the file's YAML, the scenario itself: the simulator builds
    every run from it, it is sent with each run, recorded in each run file,
    copied into the run folder and part of the campaign's fingerprint.
    ``reference`` is what the campaign wrote (a library name or a path) and
    ``origin`` the file that was read, both for messages only.
    """

    reference: str
    origin: str
    text: str

    @property
    def digest(self) -> str:
        """``sha256:<hex>`` of :attr:`text` (UTF-8)."""
        return "sha256:" + hashlib.sha256(self.text.encode("utf-8")).hexdigest()


@dataclass(frozen=True)
class CaseDefinition:
    """A parametric test case Σ: a scenario, its swept and fixed parameters.

    ``scenario`` is the scenario's name; ``scenario_source`` its file's text
    when the campaign read one (a case made in Python without it names a
    library scenario). ``parameters`` span the candidate grid P; ``fixed``
    are further scenario parameters held constant (in their own units);
    ``requirements`` names the requirements this case is tested against.
    ``overrides`` are the case's own top-level scenario blocks
    (:data:`SCENARIO_BLOCKS`: ``perception``, ``environment``), each a
    mapping that replaces the scenario file's block, or False for none: the
    runs are built from the file's text with them (:attr:`scenario_text`).
    ``stochastic``: its scenario (with the overrides) draws random numbers
    (perception, a varying environment), so every run of a point differs (set
    by the campaign loader from the scenario; a search needs a stochastic
    claim for it).
    """

    name: str
    scenario: str
    parameters: tuple[ParameterRange, ...]
    fixed: Mapping[str, float]
    requirements: tuple[str, ...]
    scenario_source: ScenarioSource | None = None
    overrides: Mapping[str, object] = field(default_factory=dict)
    stochastic: bool = False

    def __post_init__(self) -> None:
        check_name(self.name, "name")
        if not isinstance(self.scenario, str) or not self.scenario:
            raise CampaignError("scenario", f"must be a non-empty string, got "
                                            f"{shown(self.scenario)}")
        parameters = tuple(self.parameters)
        if not parameters:
            raise CampaignError("parameters", "must define at least one swept parameter, got none")
        names: set[str] = set()
        for parameter in parameters:
            if not isinstance(parameter, ParameterRange):
                raise CampaignError("parameters", f"must hold ParameterRange items, got {parameter!r}")
            if parameter.name in names:
                raise CampaignError(f"parameters.{parameter.name}", "is defined twice")
            names.add(parameter.name)
        fixed: dict[str, float] = {}
        for key, value in dict(self.fixed).items():
            check_name(key, "fixed")
            if key in names:
                raise CampaignError(f"fixed.{key}", "is also a swept parameter; it can only be one")
            fixed[key] = check_number(value, f"fixed.{key}")
        requirements = tuple(self.requirements)
        if not requirements:
            raise CampaignError("requirements", "must name at least one requirement, got none")
        for position, requirement in enumerate(requirements):
            check_name(requirement, f"requirements[{position}]")
        if len(set(requirements)) != len(requirements):
            raise CampaignError("requirements", f"names a requirement twice: {list(requirements)}")
        if self.scenario_source is not None and not isinstance(self.scenario_source,
                                                               ScenarioSource):
            raise CampaignError("scenario_source", f"must be a ScenarioSource or None, got "
                                                   f"{self.scenario_source!r}")
        if len(parameters) > MAX_SWEPT_PARAMETERS:
            raise CampaignError("parameters", f"sweeps {len(parameters)} parameters; the limit "
                                              f"is {MAX_SWEPT_PARAMETERS} (fix the others under "
                                              f"fixed)")
        overrides = dict(self.overrides)
        for key, value in overrides.items():
            if key not in SCENARIO_BLOCKS:
                raise CampaignError(str(key), f"is not a scenario block a case may replace; "
                                              f"allowed: {', '.join(SCENARIO_BLOCKS)}")
            if value is not False and not isinstance(value, Mapping):
                raise CampaignError(key, f"must be a mapping (the block, as in a scenario "
                                         f"file) or false (none), got {value!r}")
        if overrides and self.scenario_source is None:
            raise CampaignError(next(iter(overrides)), "needs the case's scenario file text "
                                                       "to replace its block in")
        object.__setattr__(self, "parameters", parameters)
        object.__setattr__(self, "fixed", MappingProxyType(fixed))
        object.__setattr__(self, "requirements", requirements)
        object.__setattr__(self, "overrides", MappingProxyType(overrides))

    @cached_property
    def scenario_text(self) -> str | None:
        """The scenario text the runs are built from: the file's, with the case's
        :attr:`overrides` in place of its blocks; None: the library scenario
        named :attr:`scenario`."""
        if self.scenario_source is None:
            return None
        if not self.overrides:
            return self.scenario_source.text
        return replace_keys(self.scenario_source.text, self.overrides)

    @property
    def names(self) -> tuple[str, ...]:
        """Swept parameter names, in grid-axis order."""
        return tuple(p.name for p in self.parameters)

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid points per axis."""
        return tuple(p.count for p in self.parameters)

    @property
    def n_points(self) -> int:
        """Number of points in the candidate grid P."""
        return math.prod(self.shape)

    @property
    def gridded(self) -> bool:
        """Whether every swept parameter has a step (the case has a grid P)."""
        return not any(p.continuous for p in self.parameters)

    def grid_fits(self, budget: int, *, limit_bytes: int = MAX_SEARCH_BYTES) -> bool:
        """Whether the grid search can hold this case for a search of ``budget``
        simulations: it has a grid of at most :data:`MAX_GRID_POINTS` points within
        the memory limit."""
        if not self.gridded or self.n_points > MAX_GRID_POINTS:
            return False
        try:
            self.check_memory(min(budget, self.n_points), limit_bytes=limit_bytes)
        except CampaignError:
            return False
        return True

    def check_grid(self) -> None:
        """Refuse a case the grid search cannot hold at all: continuous ranges, or more
        than :data:`MAX_GRID_POINTS` grid points."""
        continuous = [p.name for p in self.parameters if p.continuous]
        if continuous:
            raise CampaignError("parameters", f"{', '.join(continuous)} has no step; the grid "
                                              f"search needs a step on every parameter")
        if self.n_points > MAX_GRID_POINTS:
            raise CampaignError("parameters", f"the grid has {_count(self.n_points)} points; the "
                                              f"limit is {MAX_GRID_POINTS:,} (a search keeps "
                                              f"{_count(8 * self.n_points)} bytes per observation): "
                                              f"use coarser steps")

    def key(self, point: Mapping[str, float]) -> int | tuple[float, ...]:
        """A point's identity in a search: its flat grid index on a grid case, else its
        values in axis order (each checked by :meth:`ParameterRange.check_value`)."""
        if self.gridded and self.n_points <= MAX_GRID_POINTS:
            return self.index_of(point)
        self._check_names(point)
        values = []
        for parameter in self.parameters:
            try:
                values.append(parameter.check_value(point[parameter.name]))
            except CampaignError as error:
                raise error.within(self.name) from None
        return tuple(values)

    @property
    def length_scales(self) -> np.ndarray:
        """GP length scale per axis, in each parameter's unit."""
        return np.array([p.length_scale for p in self.parameters], dtype=float)

    @cached_property
    def grid(self) -> np.ndarray:
        """The candidate grid P as an (n_points, k) read-only array [units]."""
        axes = np.meshgrid(*(p.values for p in self.parameters), indexing="ij")
        grid = np.stack([axis.ravel() for axis in axes], axis=1)
        grid.setflags(write=False)
        return grid

    def check_memory(self, n_observations: int, *, limit_bytes: int = MAX_SEARCH_BYTES) -> None:
        """Refuse a search of up to ``n_observations`` that would not fit in memory:
        one verifier (one GP posterior) per requirement of the case."""
        self.check_grid()
        gps = len(self.requirements)
        needed = gps * search_memory_bytes(self.n_points, len(self.parameters), n_observations)
        if needed > limit_bytes:
            raise CampaignError("parameters", f"a search of {n_observations} observations on "
                                              f"{self.n_points:,} grid points for {gps} "
                                              f"requirement(s) (one GP each) needs ~{needed:,} "
                                              f"bytes; the limit is {limit_bytes:,}: use coarser "
                                              f"steps or a smaller budget")

    def _check_names(self, point: object) -> None:
        if not isinstance(point, Mapping):
            raise CampaignError(self.name, f"a point must be a mapping of {list(self.names)}, got {point!r}")
        if set(point) != set(self.names):
            raise CampaignError(self.name, f"a point must give exactly {list(self.names)}, "
                                           f"got {sorted(point)}")

    def index_of(self, point: Mapping[str, float]) -> int:
        """Flat grid index of ``point`` (swept parameter name -> value)."""
        self._check_names(point)
        axis = [parameter.axis_index(point[parameter.name]) for parameter in self.parameters]
        return int(np.ravel_multi_index(axis, self.shape))

    def point(self, index: int) -> dict[str, float]:
        """The grid point at flat ``index`` as {name: value}."""
        if not 0 <= index < self.n_points:
            raise CampaignError(self.name, f"grid index must be in [0, {self.n_points}), got {index}")
        axis = np.unravel_index(index, self.shape)
        return {p.name: float(p.values[i]) for p, i in zip(self.parameters, axis)}

    def canonical(self, point: Mapping[str, float]) -> dict[str, float]:
        """``point`` as the search asks it: a grid point's exact grid values, a
        continuous value as given (checked by :meth:`key`)."""
        key = self.key(point)
        return self.point(key) if isinstance(key, int) else dict(zip(self.names, key))

    def snap(self, coordinates: np.ndarray) -> np.ndarray:
        """Flat indices of the grid points nearest to continuous points.

        ``coordinates`` is (m, k) in the parameters' units; each coordinate is
        rounded to its nearest axis value (half to even), clipped to the range.
        """
        coordinates = np.atleast_2d(np.asarray(coordinates, dtype=float))
        lows = np.array([p.low for p in self.parameters])
        steps = np.array([p.step for p in self.parameters])
        axis = np.rint((coordinates - lows) / steps).astype(np.int64)
        axis = np.clip(axis, 0, np.array(self.shape) - 1)
        return np.ravel_multi_index(tuple(axis.T), self.shape)

    def scenario_parameters(self, point: Mapping[str, float]) -> dict[str, float]:
        """Every scenario parameter for ``point``: swept values, then fixed ones."""
        self.key(point)
        return {**{name: float(point[name]) for name in self.names}, **self.fixed}
