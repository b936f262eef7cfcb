"""A parametric test case: its declared parameters and the builder of its Scenario.

A ``ScenarioSpec`` is what the registry (``library.SCENARIOS``) holds and
what a scenario file compiles to (``scenario_file.parse_scenario``): the
declared parameters (name, unit, [min, max], default, description) and a
builder from parameter values to a pure ``Scenario``. ``spec.make(params)``
validates the parameters and builds. Parameters are in user units (deg,
m/s, m, s); the builder converts to SI radians.

Every parameter must be given explicitly (a campaign run is fully
described by its RunEvent parameter list); ``ScenarioSpec.with_defaults``
fills in the declared defaults on request.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterable, Mapping

from .checks import is_finite_real
from .errors import ScenarioError
from .scenario import Scenario
from .strict_yaml import shown


@dataclass(frozen=True)
class ParameterSpec:
    """One declared scenario parameter: value must be finite and in [minimum, maximum] (unit)."""

    name: str
    unit: str
    minimum: float
    maximum: float
    default: float
    description: str

    def __post_init__(self) -> None:
        if not (math.isfinite(self.minimum) and math.isfinite(self.maximum)
                and self.minimum <= self.default <= self.maximum):
            raise ScenarioError(
                f"parameter spec '{self.name}' is malformed: it needs finite "
                f"minimum <= default <= maximum, got {self.minimum}, {self.default}, {self.maximum}")

    def allowed(self) -> str:
        """Human-readable allowed range, e.g. ``[-160, 160] deg``."""
        return f"[{self.minimum:g}, {self.maximum:g}] {self.unit}"


@dataclass(frozen=True)
class ScenarioSpec:
    """A named test case: its declared parameters and the builder that makes a Scenario.

    build receives every parameter, validated, in declaration order.
    source names where the case was defined (a file path, for messages).
    """

    name: str
    description: str
    parameters: tuple[ParameterSpec, ...]
    build: Callable[[Mapping[str, float]], Scenario]
    source: str = "<python>"

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def _listing(self) -> str:
        return ", ".join(f"{p.name} {p.allowed()}" for p in self.parameters)

    def _check_names(self, names: Iterable[str]) -> None:
        unknown = [n for n in names if n not in self.parameter_names]
        if unknown:
            raise ScenarioError(
                f"scenario '{self.name}' has no parameter(s) "
                f"{', '.join(shown(n) for n in unknown)}; "
                f"its parameters are: {self._listing()}")

    def defaults(self) -> dict[str, float]:
        """Every parameter at its declared default, in declaration order."""
        return {p.name: p.default for p in self.parameters}

    def with_defaults(self, overrides: Mapping[str, float]) -> dict[str, float]:
        """The declared defaults with ``overrides`` applied (names checked, values not yet)."""
        self._check_names(overrides)
        values = self.defaults()
        values.update(overrides)
        return values

    def validate(self, params: Mapping[str, float]) -> dict[str, float]:
        """Check that ``params`` gives every declared parameter a finite value in
        its range; return them as floats in declaration order."""
        self._check_names(params)
        missing = [p.name for p in self.parameters if p.name not in params]
        if missing:
            raise ScenarioError(
                f"scenario '{self.name}' is missing parameter(s) {', '.join(repr(n) for n in missing)}; "
                f"every parameter must be given ({self._listing()}); "
                "ScenarioSpec.with_defaults fills in the declared defaults")
        values: dict[str, float] = {}
        for spec in self.parameters:
            raw = params[spec.name]
            if not (is_finite_real(raw) and spec.minimum <= raw <= spec.maximum):
                raise ScenarioError(
                    f"parameter '{spec.name}' = {raw!r} of scenario '{self.name}' is not allowed: "
                    f"it must be a finite number in {spec.allowed()}")
            values[spec.name] = float(raw)
        return values

    def make(self, params: Mapping[str, float]) -> Scenario:
        """Validate ``params`` and build the scenario."""
        return self.build(self.validate(params))
