"""Environmental disturbances: a current and wind drift that move every vessel over ground.

Motion model. Every vessel's dynamics (the own ship's model and autopilot,
the targets' behaviours) act *through the water*: its state's course is its
heading ψ and its speed its speed through the water u. Over ground it moves
at

    v_ground = u (cos ψ, sin ψ) + v_current + leeway_i * v_wind

where v_current is the current's velocity (uniform in space, "setting
towards" its direction) and v_wind the wind's (blowing *from* its
direction, meteorological convention), scaled by vessel i's leeway
coefficient (its drift speed as a fraction of the wind speed). Both are
held constant over each integration step (0.1 s), so a step moves a vessel
along its exact through-water arc plus drift × dt, and the contact search
inside a step (engine.py) sees the same drift at every partial step.

Variation. Each of current and wind has a mean speed and direction and an
optional first-order Gauss–Markov variation of both (``gauss_markov.py``)
with stationary standard deviations ``speed_std`` [m/s] and
``direction_std`` [rad] and time constant ``time_constant`` [s], clipped
to ±3 standard deviations around the means (and the speed at >= 0); so the
largest current is ``speed + 3 speed_std``, the bound scenario files check
against the own ship's cruise speed. The series are drawn for the whole
run at reset, on the streams ``current`` and ``wind`` (``seeding.py``).

What the autopilot steers: the setpoint course as *heading*, uncompensated
(a conventional heading autopilot, and what the CA's setpoint means today);
a current across the track sets the own ship off it by the current's
cross-track component, and any compensation is the CA system's job (its
LOS guidance sees the cross-track error). The engine reports course and
speed over ground (``VesselState.course``/``speed``, what the monitor
scores) and keeps the heading for contact detection (a hull is aligned
with its heading) and the sensors.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .checks import is_finite_real
from .errors import ScenarioError
from .gauss_markov import gauss_markov_series
from .seeding import RandomStreams
from .state import VesselState

#: Clip of a Gauss–Markov variation, in its standard deviations.
VARIATION_CLIP = 3.0


def _check(value: float, name: str, low: float, low_open: bool = False) -> None:
    ok = is_finite_real(value) and (value > low if low_open else value >= low)
    if not ok:
        bound = f"> {low:g}" if low_open else f">= {low:g}"
        raise ScenarioError(f"{name} = {value!r} is not allowed: it must be finite and {bound}")


@dataclass(frozen=True)
class Variation:
    """Gauss–Markov variation of a disturbance's speed [m/s] and direction [rad]
    around their means, with time constant [s] (> 0)."""

    speed_std: float
    direction_std: float
    time_constant: float

    def __post_init__(self) -> None:
        _check(self.speed_std, "variation.speed_std [m/s]", 0.0)
        _check(self.direction_std, "variation.direction_std [rad]", 0.0)
        _check(self.time_constant, "variation.time_constant [s]", 0.0, low_open=True)

    @property
    def is_random(self) -> bool:
        return self.speed_std > 0.0 or self.direction_std > 0.0


@dataclass(frozen=True)
class Current:
    """A uniform current: mean ``speed`` [m/s] setting towards ``direction``
    [rad, clockwise from north], optionally varying."""

    speed: float
    direction: float
    variation: Variation | None = None

    def __post_init__(self) -> None:
        _check(self.speed, "current.speed [m/s]", 0.0)
        _check(self.direction, "current.direction [rad]", -math.inf, low_open=True)

    @property
    def max_speed(self) -> float:
        """The largest speed the current reaches [m/s]."""
        spread = self.variation.speed_std if self.variation is not None else 0.0
        return self.speed + VARIATION_CLIP * spread


@dataclass(frozen=True)
class Wind:
    """A uniform wind of mean ``speed`` [m/s] blowing from ``direction`` [rad],
    optionally varying; ``leeway`` is each vessel's drift as a fraction of the
    wind speed (own ship first, then the obstacles in scenario order)."""

    speed: float
    direction: float
    leeway: tuple[float, ...]
    variation: Variation | None = None

    def __post_init__(self) -> None:
        _check(self.speed, "wind.speed [m/s]", 0.0)
        _check(self.direction, "wind.direction [rad]", -math.inf, low_open=True)
        object.__setattr__(self, "leeway", tuple(self.leeway))
        for index, value in enumerate(self.leeway):
            _check(value, f"wind.leeway[{index}]", 0.0)


@dataclass(frozen=True)
class Environment:
    """The disturbances of a scenario: a current, wind drift, or both."""

    current: Current | None = None
    wind: Wind | None = None

    def __post_init__(self) -> None:
        if self.current is None and self.wind is None:
            raise ScenarioError("an Environment needs a current, a wind or both")

    @property
    def is_random(self) -> bool:
        """True when the drift depends on the run seed (some variation is non-zero)."""
        return any(part is not None and part.variation is not None and part.variation.is_random
                   for part in (self.current, self.wind))


def drifted(state: VesselState, drift: Sequence[float], dt: float) -> VesselState:
    """``state`` moved by ``drift`` (north, east) [m/s] for ``dt`` [s]."""
    return VesselState(state.id, state.north + drift[0] * dt, state.east + drift[1] * dt,
                       state.course, state.speed, state.yaw_rate, state.length, state.beam)


def check_current(current: Current, cruise_speed: float) -> None:
    """ScenarioError unless the current's largest speed is below the own ship's
    cruise speed [m/s]: against a faster current it cannot make way along its route."""
    if current.max_speed >= cruise_speed:
        spread = (f" (speed {current.speed:g} + 3 x speed_std {current.variation.speed_std:g})"
                  if current.variation is not None and current.variation.speed_std > 0.0 else "")
        raise ScenarioError(f"a current of up to {current.max_speed:g} m/s{spread} is not "
                            f"allowed: it must be slower than the own ship's cruise speed "
                            f"{cruise_speed:g} m/s")


def _series(speed: float, direction: float, variation: Variation | None, step: float,
            count: int, rng_name: str, streams: RandomStreams | None) -> np.ndarray:
    """(count, 2) velocities [m/s] north/east of a disturbance *moving towards*
    ``direction`` at ``speed``, every ``step`` [s]."""
    speeds = np.full(count, speed)
    directions = np.full(count, direction)
    if variation is not None and variation.is_random:
        rng = streams.generator(rng_name)
        tau = variation.time_constant
        speed_variation = gauss_markov_series(variation.speed_std, tau, step, count, rng)
        direction_variation = gauss_markov_series(variation.direction_std, tau, step, count, rng)
        speeds = np.maximum(speed + np.clip(speed_variation, -VARIATION_CLIP * variation.speed_std,
                                            VARIATION_CLIP * variation.speed_std), 0.0)
        directions = direction + np.clip(direction_variation,
                                         -VARIATION_CLIP * variation.direction_std,
                                         VARIATION_CLIP * variation.direction_std)
    return np.column_stack((speeds * np.cos(directions), speeds * np.sin(directions)))


class DriftField:
    """The drift velocity of every vessel at every integration step of one run.

    ``vessel_count`` vessels (own ship first), ``count`` steps of ``step`` [s];
    ``streams`` is needed when the environment varies.
    """

    def __init__(self, environment: Environment, vessel_count: int, step: float, count: int,
                 streams: RandomStreams | None) -> None:
        drift = np.zeros((count, vessel_count, 2))
        current = environment.current
        if current is not None:
            drift += _series(current.speed, current.direction, current.variation, step, count,
                             "current", streams)[:, None, :]
        wind = environment.wind
        if wind is not None:
            if len(wind.leeway) != vessel_count:
                raise ScenarioError(f"wind.leeway has {len(wind.leeway)} coefficients for "
                                    f"{vessel_count} vessels; it needs one per vessel")
            # Downwind: the wind blows from its direction, so it moves towards direction + pi.
            air = _series(wind.speed, wind.direction + math.pi, wind.variation, step, count,
                          "wind", streams)
            drift += np.asarray(wind.leeway)[None, :, None] * air[:, None, :]
        self._drift = drift
        # Python floats per step: the engine's per-step arithmetic stays in plain floats.
        self._rows = drift.tolist()

    def at(self, step_index: int) -> list[list[float]]:
        """[[north, east], ...] drift [m/s] of every vessel during step ``step_index``."""
        return self._rows[min(step_index, len(self._rows) - 1)]

    @property
    def array(self) -> np.ndarray:
        """(count, vessels, 2) drift velocities [m/s] (read-only view)."""
        view = self._drift.view()
        view.setflags(write=False)
        return view
