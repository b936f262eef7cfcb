"""Maritime signals of the case study (Fig. 7 and Table 3 of Torben et al.).

Frame and units everywhere: local NED tangent plane, x = north [m],
y = east [m]; angles in radians clockwise from north on input; SI units.
Relative bearing and relative heading are returned in degrees because the
requirements (Table 2) state their thresholds in degrees.

Signals, per obstacle i and sample:

- ``d`` [m]: range ||r_i|| between the hull reference points.
- ``d_cpa`` [m], ``t_cpa`` [s]: distance at and time to the closest point of
  approach under constant-velocity motion of both vessels. When the CPA is
  in the past both are ``CPA_PASSED_SENTINEL`` (the reference
  implementation's 1e12). When the relative velocity is exactly zero the
  range never changes: ``d_cpa`` is the current range (a true value) and
  ``t_cpa`` is the sentinel, because there is no approach to wait for. So the
  COLREG FSM does not trigger on, and ceases, an encounter without relative
  motion, and the t_cpa <= t_CPA,turn antecedents of the COLREG requirement
  stay false.
- ``beta_r`` [deg] in (-180, 180]: bearing of the obstacle from own ship
  relative to own course, atan2(de, dn) - own course; negative = port.
- ``rel_heading`` [deg] in [0, 360): obstacle course minus own course (input
  of the Tam & Bucknall classification, not a requirement signal).

and for own ship ``e`` [m]: cross-track error to the planned piecewise-linear
route (eq. 31), positive to starboard of the path.

Exactness contract. The monitor scores a run sample by sample (plain floats,
:func:`traffic_signals`, :class:`CrossTrack`, :func:`row_signals`), in batches
(numpy arrays, :func:`batch_signals`), and an offline scorer may score whole
traces (:func:`encounter_signal_arrays`, :func:`cross_track`). All must give
bit-identical floats. Each formula is
therefore written once, generic over a small set of operations
(:class:`_Ops`), and run with a float backend and an array backend. The only
transcendental functions are sin, cos and atan2, and both backends take them
from :mod:`math`: numpy's SIMD kernels for them are not guaranteed to round
like libm (on an AVX-512 machine ``np.arctan2`` differed from
``math.atan2`` in the last bit for about 8 % of random inputs). Everything
else is +, -, *, /, sqrt, floor and ceil, which IEEE 754 rounds identically
in both.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any, NamedTuple

import numpy as np
from autosim_route import check_route
from numpy.typing import ArrayLike


CPA_PASSED_SENTINEL = 1e12
"""d_cpa [m] and t_cpa [s] when the CPA is in the past (reference value)."""

DEFAULT_ACCEPTANCE_RADIUS = 50.0
"""Waypoint acceptance radius [m] of the cross-track error's route tracking: its
one home in the monitor. The CA system under test has its own
(``bcmpc_ca.core.config.BCMPCConfig.waypoint_acceptance_radius``), independent of
the monitor on purpose."""

RAD_TO_DEG = 180.0 / math.pi

OBSTACLE_SIGNAL_NAMES = ("d", "d_cpa", "t_cpa", "beta_r", "rel_heading")
"""Keys of :func:`encounter_signal_arrays`, fields of :class:`ObstacleSignals`."""

VESSEL_COLUMNS = ("north", "east", "course", "speed")
"""The columns of a vessel's state row that the signals read, in this order: the
first four of ``vessel_sim.core.state.STATE_FIELDS`` (north [m], east [m], course
[rad], speed [m/s]). A row may have more columns (``yaw_rate``); they are not read."""


class SignalInputError(ValueError):
    """A vessel state or array given to a signal function is not usable."""


class RouteError(ValueError):
    """A planned route is malformed (``autosim_route.check_route``: too few, non-finite
    or repeated waypoints), or its acceptance radius is."""


# --- backends ---------------------------------------------------------------


def _select(condition: bool, if_true: float, if_false: float) -> float:
    return if_true if condition else if_false


def _map_math(function: Callable[..., float], *arrays: np.ndarray) -> np.ndarray:
    """Apply a scalar :mod:`math` function elementwise (exact twin of the float path)."""
    shapes = {np.shape(a) for a in arrays}
    broadcast = arrays if len(shapes) == 1 else np.broadcast_arrays(*arrays)
    shape = np.shape(broadcast[0])
    columns = [np.asarray(a, dtype=np.float64).ravel().tolist() for a in broadcast]
    return np.array(list(map(function, *columns)), dtype=np.float64).reshape(shape)


@dataclass(frozen=True)
class _Ops:
    sqrt: Callable[..., Any]
    sin: Callable[..., Any]
    cos: Callable[..., Any]
    atan2: Callable[..., Any]
    floor: Callable[..., Any]
    ceil: Callable[..., Any]
    where: Callable[..., Any]


_FLOAT_OPS = _Ops(math.sqrt, math.sin, math.cos, math.atan2, math.floor, math.ceil, _select)
_ARRAY_OPS = _Ops(
    np.sqrt,
    partial(_map_math, math.sin),
    partial(_map_math, math.cos),
    partial(_map_math, math.atan2),
    np.floor,
    np.ceil,
    np.where,
)


# --- formulas, each written once for both backends --------------------------


def _velocity(ops: _Ops, course: Any, speed: Any) -> tuple[Any, Any]:
    return speed * ops.cos(course), speed * ops.sin(course)


def _wrap_180(ops: _Ops, degrees: Any) -> Any:
    # x - 360 * ceil((x - 180) / 360) maps 180 to 180 and -180 to 180: (-180, 180].
    # "+ 0.0" turns -0.0 into 0.0: math.ceil gives the int 0 where numpy gives -0.0,
    # so the two backends would otherwise differ in the sign of a zero.
    wrapped = degrees - 360.0 * ops.ceil((degrees - 180.0) / 360.0) + 0.0
    # Just above -180, x - 180 rounds to -360 and the result to just above 180.
    return ops.where(wrapped > 180.0, wrapped - 360.0, wrapped)


def _wrap_360(ops: _Ops, degrees: Any) -> Any:
    wrapped = degrees - 360.0 * ops.floor(degrees / 360.0) + 0.0  # -0.0 as in _wrap_180
    # x / 360 underflows to -0 for subnormal negative x.
    wrapped = ops.where(wrapped < 0.0, wrapped + 360.0, wrapped)
    # A tiny negative input rounds to exactly 360.0; fold it back into [0, 360).
    return ops.where(wrapped >= 360.0, wrapped - 360.0, wrapped)


def _range(ops: _Ops, dn: Any, de: Any) -> Any:
    return ops.sqrt(dn * dn + de * de)


def _cpa(ops: _Ops, dn: Any, de: Any, dvn: Any, dve: Any, d: Any) -> tuple[Any, Any]:
    """(d_cpa, t_cpa) from relative position, relative velocity and current range d."""
    speed_sq = dvn * dvn + dve * dve
    still = speed_sq == 0.0
    # The guarded denominator keeps both backends free of 0/0; `still` overrides it.
    t = -(dn * dvn + de * dve) / ops.where(still, 1.0, speed_sq)
    passed = t < 0.0
    cn = dn + dvn * t
    ce = de + dve * t
    d_cpa = ops.where(
        still, d, ops.where(passed, CPA_PASSED_SENTINEL, ops.sqrt(cn * cn + ce * ce))
    )
    t_cpa = ops.where(still | passed, CPA_PASSED_SENTINEL, t)
    return d_cpa, t_cpa


def _bearing(ops: _Ops, dn: Any, de: Any, own_course: Any) -> Any:
    return _wrap_180(ops, (ops.atan2(de, dn) - own_course) * RAD_TO_DEG)


def _rel_heading(ops: _Ops, own_course: Any, obs_course: Any) -> Any:
    return _wrap_360(ops, (obs_course - own_course) * RAD_TO_DEG)


def _encounter(
    ops: _Ops,
    own_north: Any,
    own_east: Any,
    own_course: Any,
    own_vn: Any,
    own_ve: Any,
    obs_north: Any,
    obs_east: Any,
    obs_course: Any,
    obs_speed: Any,
) -> tuple[Any, Any, Any, Any, Any]:
    dn = obs_north - own_north
    de = obs_east - own_east
    obs_vn, obs_ve = _velocity(ops, obs_course, obs_speed)
    d = _range(ops, dn, de)
    d_cpa, t_cpa = _cpa(ops, dn, de, obs_vn - own_vn, obs_ve - own_ve, d)
    return (
        d,
        d_cpa,
        t_cpa,
        _bearing(ops, dn, de, own_course),
        _rel_heading(ops, own_course, obs_course),
    )


# --- vectorised API -----------------------------------------------------------


def _arrays(**named: ArrayLike) -> list[np.ndarray]:
    """float64 arrays of the arguments; a non-finite value is an error naming it."""
    out = []
    for name, value in named.items():
        array = np.asarray(value, dtype=np.float64)
        if not np.all(np.isfinite(array)):
            raise SignalInputError(f"{name} contains non-finite values; all values must be finite")
        out.append(array)
    return out


def _speeds(**named: ArrayLike) -> list[np.ndarray]:
    arrays = _arrays(**named)
    for name, array in zip(named, arrays):
        if np.any(array < 0.0):
            raise SignalInputError(f"{name} contains negative values; speeds must be >= 0 m/s")
    return arrays


def range_to(own_north: ArrayLike, own_east: ArrayLike, obs_north: ArrayLike, obs_east: ArrayLike) -> np.ndarray:
    """Range d [m] from own ship to the obstacle (NED positions in metres, broadcastable)."""
    on, oe, tn, te = _arrays(own_north=own_north, own_east=own_east, obs_north=obs_north, obs_east=obs_east)
    return np.asarray(_range(_ARRAY_OPS, tn - on, te - oe))


def cpa(
    own_north: ArrayLike,
    own_east: ArrayLike,
    own_course: ArrayLike,
    own_speed: ArrayLike,
    obs_north: ArrayLike,
    obs_east: ArrayLike,
    obs_course: ArrayLike,
    obs_speed: ArrayLike,
) -> tuple[np.ndarray, np.ndarray]:
    """Constant-velocity (d_cpa [m], t_cpa [s]); both the sentinel once the CPA has passed.

    Positions NED [m], courses [rad] clockwise from north, speeds [m/s] >= 0.
    t_cpa = -(dp . dv) / |dv|^2 with dp = p_obs - p_own, dv = v_obs - v_own.
    For dv = 0 exactly: d_cpa = current range, t_cpa = CPA_PASSED_SENTINEL.
    """
    on, oe, oc, tn, te, tc = _arrays(
        own_north=own_north, own_east=own_east, own_course=own_course,
        obs_north=obs_north, obs_east=obs_east, obs_course=obs_course,
    )
    ou, tu = _speeds(own_speed=own_speed, obs_speed=obs_speed)
    own_vn, own_ve = _velocity(_ARRAY_OPS, oc, ou)
    obs_vn, obs_ve = _velocity(_ARRAY_OPS, tc, tu)
    dn, de = tn - on, te - oe
    d_cpa, t_cpa = _cpa(_ARRAY_OPS, dn, de, obs_vn - own_vn, obs_ve - own_ve, _range(_ARRAY_OPS, dn, de))
    return np.asarray(d_cpa), np.asarray(t_cpa)


def relative_bearing_deg(
    own_north: ArrayLike, own_east: ArrayLike, own_course: ArrayLike, obs_north: ArrayLike, obs_east: ArrayLike
) -> np.ndarray:
    """Relative bearing beta_r [deg] in (-180, 180]: 0 dead ahead, + starboard, - port.

    beta_r = atan2(de, dn) - own course, positions NED [m], course [rad].
    Coincident positions give atan2(0, 0) = 0, i.e. beta_r = -own course.
    """
    on, oe, oc, tn, te = _arrays(
        own_north=own_north, own_east=own_east, own_course=own_course, obs_north=obs_north, obs_east=obs_east
    )
    return np.asarray(_bearing(_ARRAY_OPS, tn - on, te - oe, oc))


def relative_heading_deg(own_course: ArrayLike, obs_course: ArrayLike) -> np.ndarray:
    """Obstacle course relative to own course [deg] in [0, 360); courses in radians."""
    oc, tc = _arrays(own_course=own_course, obs_course=obs_course)
    return np.asarray(_rel_heading(_ARRAY_OPS, oc, tc))


def wrap_180_deg(degrees: float) -> float:
    """An angle [deg] reduced to (-180, 180] (the arithmetic of beta_r)."""
    return _wrap_180(_FLOAT_OPS, degrees)


def wrap_360_deg(degrees: float) -> float:
    """An angle [deg] reduced to [0, 360) (the arithmetic of rel_heading)."""
    return _wrap_360(_FLOAT_OPS, degrees)


def encounter_signal_arrays(
    own_north: ArrayLike,
    own_east: ArrayLike,
    own_course: ArrayLike,
    own_speed: ArrayLike,
    obs_north: ArrayLike,
    obs_east: ArrayLike,
    obs_course: ArrayLike,
    obs_speed: ArrayLike,
) -> dict[str, np.ndarray]:
    """All per-obstacle signals of a trace, keyed by ``OBSTACLE_SIGNAL_NAMES``.

    Same units as the single functions above; bit-identical to
    :func:`traffic_signals` applied sample by sample.
    """
    on, oe, oc, tn, te, tc = _arrays(
        own_north=own_north, own_east=own_east, own_course=own_course,
        obs_north=obs_north, obs_east=obs_east, obs_course=obs_course,
    )
    ou, tu = _speeds(own_speed=own_speed, obs_speed=obs_speed)
    own_vn, own_ve = _velocity(_ARRAY_OPS, oc, ou)
    values = _encounter(_ARRAY_OPS, on, oe, oc, own_vn, own_ve, tn, te, tc, tu)
    return {name: np.asarray(value) for name, value in zip(OBSTACLE_SIGNAL_NAMES, values)}


# --- planned route and cross-track error ---------------------------------------


class PlannedRoute:
    """Piecewise-linear planned path through waypoints (NED, metres).

    Segment k runs from waypoint k to waypoint k + 1 with course
    alpha_k = atan2(dE, dN) (eq. 31). Tracking advances from segment k to
    k + 1 when own ship is within ``acceptance_radius`` [m] of waypoint k + 1
    *or* its along-track distance on segment k reaches the segment length
    (it has passed the waypoint abeam). The second condition keeps the
    tracking moving when an avoidance manoeuvre takes own ship wide of the
    circle. Several segments may be passed in one sample; the last segment is
    never left (its line is extended).
    """

    __slots__ = (
        "north", "east", "acceptance_radius", "_radius_sq",
        "_n", "_e", "_sin", "_cos", "_length", "_sin_arr", "_cos_arr",
    )

    def __init__(
        self, north: ArrayLike, east: ArrayLike, acceptance_radius: float = DEFAULT_ACCEPTANCE_RADIUS
    ) -> None:
        # The Route message's one rule, which the simulator and the CA system apply too.
        north_arr, east_arr = check_route(north, east, RouteError)
        radius = float(acceptance_radius)
        if not (math.isfinite(radius) and radius >= 0.0):
            raise RouteError(f"acceptance_radius must be finite and >= 0 m, got {acceptance_radius}")
        self._n = tuple(north_arr.tolist())
        self._e = tuple(east_arr.tolist())
        sin, cos, length = [], [], []
        for k in range(len(self._n) - 1):
            dn = self._n[k + 1] - self._n[k]
            de = self._e[k + 1] - self._e[k]
            alpha = math.atan2(de, dn)
            sin.append(math.sin(alpha))
            cos.append(math.cos(alpha))
            length.append(math.sqrt(dn * dn + de * de))
        self._sin, self._cos, self._length = tuple(sin), tuple(cos), tuple(length)
        self.acceptance_radius = radius
        self._radius_sq = radius * radius
        # Read-only arrays of the same floats, for the vectorised path.
        self.north, self.east = _frozen(self._n), _frozen(self._e)
        self._sin_arr, self._cos_arr = _frozen(self._sin), _frozen(self._cos)

    @property
    def segment_count(self) -> int:
        return len(self._length)

    def _switch_due(self, k: int, north: Any, east: Any) -> Any:
        """True where tracking must leave segment k (floats or arrays)."""
        along = (north - self._n[k]) * self._cos[k] + (east - self._e[k]) * self._sin[k]
        rn = north - self._n[k + 1]
        re = east - self._e[k + 1]
        return (rn * rn + re * re <= self._radius_sq) | (along >= self._length[k])


def _frozen(values: Sequence[float]) -> np.ndarray:
    array = np.array(values, dtype=np.float64)
    array.flags.writeable = False
    return array


def _cross_track_error(north: Any, east: Any, wp_north: Any, wp_east: Any, sin: Any, cos: Any) -> Any:
    """Eq. (31): e = -(N - N_k) sin(alpha_k) + (E - E_k) cos(alpha_k), + to starboard."""
    return -(north - wp_north) * sin + (east - wp_east) * cos


class CrossTrack:
    """Stateful cross-track error e [m] to a planned route, one sample at a time.

    See :class:`PlannedRoute` for the segment switching rule. ``segment`` is
    the index of the active segment (0-based).
    """

    __slots__ = ("route", "segment")

    def __init__(
        self, route_north: ArrayLike, route_east: ArrayLike, acceptance_radius: float = DEFAULT_ACCEPTANCE_RADIUS
    ) -> None:
        self.route = PlannedRoute(route_north, route_east, acceptance_radius)
        self.segment = 0

    def update(self, north: float, east: float) -> float:
        """Advance the active segment with own ship at (north, east) [m]; return e [m]."""
        if not (math.isfinite(north) and math.isfinite(east)):
            raise SignalInputError(f"own ship position must be finite, got north={north}, east={east}")
        e, self.segment = _track(self.route, self.segment, north, east)
        return e


def _track(route: PlannedRoute, segment: int, north: float, east: float) -> tuple[float, int]:
    """(e [m], active segment) with own ship at finite (north, east), tracking on from ``segment``."""
    last = route.segment_count - 1
    k = segment
    while k < last and route._switch_due(k, north, east):
        k += 1
    return _cross_track_error(north, east, route._n[k], route._e[k], route._sin[k], route._cos[k]), k


def _active_segments(route: PlannedRoute, first: int, north: np.ndarray, east: np.ndarray) -> np.ndarray:
    """The segment each sample is scored on, tracking from segment ``first``."""
    segment = np.empty(north.shape, dtype=np.intp)
    start, k, last = 0, first, route.segment_count - 1
    while k < last:
        hits = np.flatnonzero(route._switch_due(k, north[start:], east[start:]))
        if hits.size == 0:
            break
        switch = start + int(hits[0])
        segment[start:switch] = k
        # The sample that switches is scored on the next segment, which may switch again at once.
        start, k = switch, k + 1
    segment[start:] = k
    return segment


def _segment_errors(route: PlannedRoute, segment: np.ndarray, north: np.ndarray, east: np.ndarray) -> np.ndarray:
    return _cross_track_error(
        north, east, route.north[segment], route.east[segment], route._sin_arr[segment], route._cos_arr[segment]
    )


def cross_track(route: PlannedRoute, north: ArrayLike, east: ArrayLike) -> np.ndarray:
    """Cross-track error e [m] of a whole own-ship trace (1-D arrays, NED metres).

    Gives exactly the floats of :meth:`CrossTrack.update` applied in order,
    starting on segment 0.
    """
    n, e = _arrays(north=north, east=east)
    if n.ndim != 1 or e.shape != n.shape:
        raise SignalInputError(f"north and east must be 1-D of equal length, got {n.shape} and {e.shape}")
    return _segment_errors(route, _active_segments(route, 0, n, e), n, e)


# --- one sample of traffic --------------------------------------------------------


class ObstacleSignals(NamedTuple):
    """Signals of one obstacle at one sample; units as in the module docstring."""

    d: float
    d_cpa: float
    t_cpa: float
    beta_r: float
    rel_heading: float


class SampleSignals(NamedTuple):
    """Signals of one sample: own ship's cross-track error and each obstacle's signals."""

    e: float
    obstacles: tuple[ObstacleSignals, ...]


def vessel_row(vessel: Any, index: int | None) -> tuple[float, float, float, float]:
    """(north, east, course, speed) of own ship (index None) or obstacle ``index``, validated.

    Converted to float so that int or numpy inputs take the float arithmetic
    of the array path.
    """
    try:
        values = (float(vessel.north), float(vessel.east), float(vessel.course), float(vessel.speed))
    except AttributeError as error:
        raise SignalInputError(
            f"{_label(index)} lacks attribute {error.name!r}; a vessel needs north, east, course, speed"
        ) from None
    except (TypeError, ValueError) as error:
        raise SignalInputError(f"{_label(index)} has a non-numeric state: {error}") from None
    for name, value in zip(("north", "east", "course", "speed"), values):
        if not math.isfinite(value):
            raise SignalInputError(f"{_label(index)}.{name} = {value}; it must be finite")
    if values[3] < 0.0:
        raise SignalInputError(f"{_label(index)}.speed = {values[3]}; speed must be >= 0 m/s")
    return values


def _label(index: int | None) -> str:
    return "ownship" if index is None else f"obstacle {index}"


def traffic_signals(ownship: Any, obstacles: Sequence[Any], cross_track_state: CrossTrack) -> SampleSignals:
    """Signals of one traffic sample from VesselState-like objects (``north, east, course, speed``).

    Advances ``cross_track_state`` by this sample. Plain floats throughout
    (cheap for one sample); bit-identical to :func:`encounter_signal_arrays`,
    :func:`cross_track` and :func:`batch_signals` over the same trace.
    """
    sample, cross_track_state.segment = row_signals(
        vessel_row(ownship, None), [vessel_row(obstacle, index) for index, obstacle in enumerate(obstacles)],
        cross_track_state.route, cross_track_state.segment,
    )
    return sample


def row_signals(
    ownship: Sequence[float], obstacles: Sequence[Sequence[float]], route: PlannedRoute, segment: int
) -> tuple[SampleSignals, int]:
    """Signals of one sample from checked state rows (``VESSEL_COLUMNS`` first:
    finite, speed >= 0; :func:`vessel_row`), with the route tracked on from
    ``segment``; returns them and the active segment after the sample. Raises
    :class:`SignalInputError` if a signal overflows (positions beyond ~1e150 m)."""
    on, oe, oc, ou = ownship[0], ownship[1], ownship[2], ownship[3]
    own_vn, own_ve = _velocity(_FLOAT_OPS, oc, ou)
    per_obstacle = []
    isfinite = math.isfinite
    for index, row in enumerate(obstacles):
        values = _encounter(_FLOAT_OPS, on, oe, oc, own_vn, own_ve, row[0], row[1], row[2], row[3])
        if not all(map(isfinite, values)):
            _overflow(OBSTACLE_SIGNAL_NAMES[[isfinite(v) for v in values].index(False)], f"obstacle {index}")
        per_obstacle.append(ObstacleSignals(*values))
    e, segment = _track(route, segment, on, oe)
    if not isfinite(e):
        _overflow("e", "ownship")
    return SampleSignals(e, tuple(per_obstacle)), segment


def _overflow(signal: str, vessel: str, sample: int | None = None) -> None:
    where = "" if sample is None else f" at sample {sample} of the batch"
    raise SignalInputError(f"signal {signal!r} of {vessel}{where} is not finite: the positions are too large")


# --- a batch of samples -------------------------------------------------------------


class BatchSignals(NamedTuple):
    """Signals of n samples with K obstacles (:func:`batch_signals`)."""

    e: np.ndarray
    """(n,) own ship's cross-track error [m]."""
    obstacles: dict[str, np.ndarray]
    """``OBSTACLE_SIGNAL_NAMES`` -> (n, K) arrays, column k = obstacle k."""
    segment: int
    """Active route segment after the last sample."""


def state_rows(rows: ArrayLike, label: str, obstacles: bool) -> np.ndarray:
    """``rows`` as float64: own ship's (n, F) or the obstacles' (n, K, F) state rows
    (``obstacles``), F >= 4 columns, ``VESSEL_COLUMNS`` first. Raises
    :class:`SignalInputError` for a wrong shape; the values are checked by
    :func:`check_state_values` (or :func:`valid_state_lists`)."""
    try:
        array = np.asarray(rows, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise SignalInputError(f"{label} is not a numeric array: {error}") from None
    expected = "(n, K, F)" if obstacles else "(n, F)"
    if array.ndim != (3 if obstacles else 2) or array.shape[-1] < len(VESSEL_COLUMNS):
        raise SignalInputError(
            f"{label} has shape {array.shape}; expected {expected} with F >= {len(VESSEL_COLUMNS)} "
            f"columns ({', '.join(VESSEL_COLUMNS)}, ...)"
        )
    return array


def valid_state_lists(rows: Sequence[Sequence[float]]) -> bool:
    """True if every ``VESSEL_COLUMNS`` row (plain floats) is finite with a speed >= 0:
    the check of :func:`check_state_values` in plain Python, for a few rows."""
    return all(all(map(math.isfinite, row)) and row[3] >= 0.0 for row in rows)


def check_state_values(array: np.ndarray, label: str, obstacles: bool) -> None:
    """Raise :class:`SignalInputError` naming the sample (and obstacle) and field
    of the first non-finite value or negative speed of :func:`state_rows` output."""
    read = array[..., : len(VESSEL_COLUMNS)]
    if not np.isfinite(read).all():
        _reject_row(label, obstacles, read, np.argwhere(~np.isfinite(read))[0], "it must be finite")
    if (read[..., 3] < 0.0).any():
        where = np.argwhere(read[..., 3] < 0.0)[0]
        _reject_row(label, obstacles, read, (*where, 3), "speeds must be >= 0 m/s")


def _reject_row(label: str, obstacles: bool, read: np.ndarray, index: Sequence[int], problem: str) -> None:
    at = tuple(int(i) for i in index)
    vessel = f" obstacle {at[1]}" if obstacles else ""
    raise SignalInputError(f"{label} at sample {at[0]}{vessel}: {VESSEL_COLUMNS[at[-1]]} = {read[at]}; {problem}")


def batch_signals(ownship: np.ndarray, obstacles: np.ndarray, route: PlannedRoute, segment: int) -> BatchSignals:
    """Signals of n samples at once from checked state rows (:func:`state_rows`,
    :func:`check_state_values`):
    own ship (n, F), obstacles (n, K, F); the route tracked on from ``segment``.

    Bit-identical to :func:`row_signals` applied sample by sample. Raises
    :class:`SignalInputError` if a signal overflows.
    """
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is found and named below
        return _batch_signals(ownship, obstacles, route, segment)


def _batch_signals(ownship: np.ndarray, obstacles: np.ndarray, route: PlannedRoute, segment: int) -> BatchSignals:
    on, oe, oc, ou = (ownship[:, c] for c in range(4))
    active = _active_segments(route, segment, on, oe)
    e = _segment_errors(route, active, on, oe)
    if not np.isfinite(e).all():
        _overflow("e", "ownship", int(np.argmin(np.isfinite(e))))
    segment = int(active[-1]) if active.size else segment
    if obstacles.shape[1] == 0:
        empty = np.empty((ownship.shape[0], 0))
        return BatchSignals(e, {name: empty for name in OBSTACLE_SIGNAL_NAMES}, segment)
    own_vn, own_ve = _velocity(_ARRAY_OPS, oc, ou)
    values = _encounter(
        _ARRAY_OPS, on[:, None], oe[:, None], oc[:, None], own_vn[:, None], own_ve[:, None],
        obstacles[:, :, 0], obstacles[:, :, 1], obstacles[:, :, 2], obstacles[:, :, 3],
    )
    for name, value in zip(OBSTACLE_SIGNAL_NAMES, values):
        finite = np.isfinite(value)
        if not finite.all():
            sample, obstacle = (int(i) for i in np.argwhere(~finite)[0])
            _overflow(name, f"obstacle {obstacle}", sample)
    return BatchSignals(e, dict(zip(OBSTACLE_SIGNAL_NAMES, values)), segment)
