"""Immutable STL abstract syntax tree and the semantics of its atoms.

The grammar is Definition 1 of Torben et al. plus the derived operators of
eq. 3-7, kept as their own nodes so that formulas print the way they were
written::

    phi ::= true | false | pi | B | not phi | phi and phi ... | phi or phi ...
          | phi -> phi | next phi | always_I phi | eventually_I phi
          | phi until_I phi | phi release_I phi

``pi`` is a linear predicate ``sum_k c_k * g_k(y_k) OP bound`` where each
``g_k`` is the identity or ``abs`` of one real signal, and ``B`` is a Boolean
signal atom whose samples are +1 (true) or -1 (false). Intervals ``I`` are
closed, in seconds, relative to the evaluation time: ``[lo, hi]`` with
``0 <= lo <= hi <= inf``; an omitted interval is ``[0, inf]``.

Atom semantics (part of eq. 10b and Table 2):

- predicate raw robustness: ``bound - f(y)`` for ``<=``/``<`` and
  ``f(y) - bound`` for ``>=``/``>`` (strict and non-strict are the same
  quantitatively, as the paper notes). For a single signal with coefficient
  1 this is exactly the signed distance of Definition 3; for a linear
  combination it is the function-value robustness, not divided by the norm
  of the coefficients.
- normalisation: with a normalisation factor nu for the predicate's signals
  the raw robustness is saturated to [-nu, nu] and divided by nu.
- Boolean atom: robustness is the sample value itself, +1 or -1.

Every node checks its arguments on construction, so an AST that exists is
well formed: nesting depth at most :data:`MAX_DEPTH` (so no evaluator can
hit Python's recursion limit), coefficients finite and non-zero, no signal
term repeated inside one predicate (the normal form the parser produces, so
that ``parse(format_formula(f)) == f``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Union

import numpy as np

#: Deepest allowed nesting of formula nodes (and of parser recursion).
MAX_DEPTH = 100

#: Words of the text syntax; they cannot be signal names.
RESERVED = frozenset(
    "true false not and or implies always eventually until release next in abs inf "
    "G F U R X".split()
)

#: Comparison operators of predicates. ``<`` and ``<=`` have the same
#: robustness, as do ``>`` and ``>=``.
COMPARISONS = ("<=", "<", ">=", ">")

Number = Union[float, np.ndarray]


class STLError(ValueError):
    """Base class of every error raised by the STL package."""


class FormulaError(STLError):
    """A formula node was built with invalid arguments."""


class SignalError(STLError):
    """A signal is missing, of the wrong kind, or has invalid samples."""


class UnknownSignalError(SignalError):
    """A formula names a signal that is not available.

    Attributes: ``name`` (the unknown signal) and ``known`` (sorted list of
    the available ones).
    """

    def __init__(self, name: str, known: Iterable[str]) -> None:
        self.name = name
        self.known = sorted(known)
        listing = ", ".join(self.known) if self.known else "(none)"
        super().__init__(f"unknown signal {name!r}; known signals: {listing}")


class NormalizationError(STLError):
    """A normalisation factor is invalid or cannot be applied to a predicate."""


class TraceError(STLError):
    """Timestamps are missing, not finite or not strictly increasing."""


def _as_float(value: object, what: str) -> float:
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise FormulaError(f"{what} must be a number, got {value!r}") from None


def _check_depth(node: "Formula", children: tuple["Formula", ...]) -> None:
    for child in children:
        if not isinstance(child, Formula):
            raise FormulaError(
                f"{type(node).__name__} operand must be a Formula, got {type(child).__name__}"
            )
    depth = 1 + max((child.depth for child in children), default=0)
    if depth > MAX_DEPTH:
        raise FormulaError(f"formula nesting depth {depth} exceeds the limit of {MAX_DEPTH}")
    # Not a dataclass field: it must not take part in equality or hashing.
    object.__setattr__(node, "_depth", depth)


class Formula:
    """Base class of all STL formula nodes (immutable, hashable, comparable)."""

    __slots__ = ()

    @property
    def depth(self) -> int:
        """Nesting depth: 1 for an atom."""
        return self._depth  # type: ignore[attr-defined]

    def children(self) -> tuple["Formula", ...]:
        """Direct sub-formulas, in order."""
        return ()


@dataclass(frozen=True)
class Interval:
    """Closed time interval ``[lo, hi]`` in seconds, ``0 <= lo <= hi <= inf``."""

    lo: float = 0.0
    hi: float = math.inf

    def __post_init__(self) -> None:
        lo, hi = _as_float(self.lo, "interval lower bound"), _as_float(self.hi, "interval upper bound")
        if not (math.isfinite(lo) and lo >= 0.0):
            raise FormulaError(f"interval lower bound must be finite and >= 0, got {self.lo!r}")
        if math.isnan(hi) or hi < lo:
            raise FormulaError(
                f"interval upper bound must be >= lower bound {lo!r} (inf allowed), got {self.hi!r}"
            )
        # "+ 0.0" turns -0.0 into 0.0, which the text syntax cannot express.
        object.__setattr__(self, "lo", lo + 0.0)
        object.__setattr__(self, "hi", hi)

    @property
    def bounded(self) -> bool:
        """True when ``hi`` is finite."""
        return math.isfinite(self.hi)


#: The interval of an operator written without one, ``[0, inf]``.
UNBOUNDED = Interval()


@dataclass(frozen=True)
class Constant(Formula):
    """``true`` (robustness +inf, eq. 10a) or ``false`` (-inf)."""

    value: bool

    def __post_init__(self) -> None:
        if not isinstance(self.value, bool):
            raise FormulaError(f"Constant value must be bool, got {self.value!r}")
        _check_depth(self, ())


@dataclass(frozen=True)
class BoolAtom(Formula):
    """A Boolean signal used as a formula; samples must be +1 or -1."""

    name: str

    def __post_init__(self) -> None:
        _check_name(self.name)
        _check_depth(self, ())


@dataclass(frozen=True)
class Term:
    """``coefficient * signal`` or ``coefficient * abs(signal)``."""

    coefficient: float
    signal: str
    absolute: bool = False

    def __post_init__(self) -> None:
        coefficient = _as_float(self.coefficient, f"coefficient of {self.signal!r}")
        if not math.isfinite(coefficient) or coefficient == 0.0:
            raise FormulaError(
                f"coefficient of {self.signal!r} must be finite and non-zero, got {self.coefficient!r}"
            )
        _check_name(self.signal)
        object.__setattr__(self, "coefficient", coefficient)


@dataclass(frozen=True)
class Predicate(Formula):
    """Linear predicate ``sum(terms) OP bound`` (eq. 1)."""

    terms: tuple[Term, ...]
    op: str
    bound: float

    def __post_init__(self) -> None:
        terms = tuple(self.terms)
        if not terms or not all(isinstance(term, Term) for term in terms):
            raise FormulaError(f"Predicate needs at least one Term, got {self.terms!r}")
        keys = [(term.signal, term.absolute) for term in terms]
        if len(set(keys)) != len(keys):
            raise FormulaError(f"Predicate repeats a signal term: {keys}; merge the coefficients")
        if self.op not in COMPARISONS:
            raise FormulaError(f"Predicate operator must be one of {COMPARISONS}, got {self.op!r}")
        bound = _as_float(self.bound, "Predicate bound")
        if not math.isfinite(bound):
            raise FormulaError(f"Predicate bound must be finite, got {self.bound!r}")
        object.__setattr__(self, "terms", terms)
        object.__setattr__(self, "bound", bound)
        _check_depth(self, ())

    @property
    def signals(self) -> tuple[str, ...]:
        """Names of the signals in the predicate, in term order, without repeats."""
        return tuple(dict.fromkeys(term.signal for term in self.terms))

    def raw_robustness(self, values: Mapping[str, Number]) -> Number:
        """Signed distance of the samples to the predicate's set, unnormalised.

        ``values`` maps signal names to floats or equally shaped arrays; the
        arithmetic is the same in both cases, term by term in order, so the
        offline and online evaluators get bit-identical results.
        """
        total: Number | None = None
        for term in self.terms:
            value = values[term.signal]
            if term.absolute:
                value = abs(value)
            if term.coefficient != 1.0:
                value = term.coefficient * value
            total = value if total is None else total + value
        assert total is not None  # terms is never empty
        if self.op in ("<=", "<"):
            return self.bound - total
        return total - self.bound


@dataclass(frozen=True)
class Not(Formula):
    """Negation, eq. 10c."""

    operand: Formula

    def __post_init__(self) -> None:
        _check_depth(self, (self.operand,))

    def children(self) -> tuple[Formula, ...]:
        return (self.operand,)


@dataclass(frozen=True)
class And(Formula):
    """Conjunction of two or more operands (eq. 3)."""

    operands: tuple[Formula, ...]

    def __post_init__(self) -> None:
        _init_nary(self)

    def children(self) -> tuple[Formula, ...]:
        return self.operands


@dataclass(frozen=True)
class Or(Formula):
    """Disjunction of two or more operands (eq. 10d)."""

    operands: tuple[Formula, ...]

    def __post_init__(self) -> None:
        _init_nary(self)

    def children(self) -> tuple[Formula, ...]:
        return self.operands


@dataclass(frozen=True)
class Implies(Formula):
    """``antecedent -> consequent`` (eq. 4)."""

    antecedent: Formula
    consequent: Formula

    def __post_init__(self) -> None:
        _check_depth(self, (self.antecedent, self.consequent))

    def children(self) -> tuple[Formula, ...]:
        return (self.antecedent, self.consequent)


@dataclass(frozen=True)
class Next(Formula):
    """Next sample (eq. 10e); -inf at the last sample."""

    operand: Formula

    def __post_init__(self) -> None:
        _check_depth(self, (self.operand,))

    def children(self) -> tuple[Formula, ...]:
        return (self.operand,)


@dataclass(frozen=True)
class Always(Formula):
    """``always_I operand`` (eq. 6)."""

    operand: Formula
    interval: Interval = UNBOUNDED

    def __post_init__(self) -> None:
        _check_interval(self)
        _check_depth(self, (self.operand,))

    def children(self) -> tuple[Formula, ...]:
        return (self.operand,)


@dataclass(frozen=True)
class Eventually(Formula):
    """``eventually_I operand`` (eq. 5)."""

    operand: Formula
    interval: Interval = UNBOUNDED

    def __post_init__(self) -> None:
        _check_interval(self)
        _check_depth(self, (self.operand,))

    def children(self) -> tuple[Formula, ...]:
        return (self.operand,)


@dataclass(frozen=True)
class Until(Formula):
    """``left until_I right`` (eq. 10f)."""

    left: Formula
    right: Formula
    interval: Interval = UNBOUNDED

    def __post_init__(self) -> None:
        _check_interval(self)
        _check_depth(self, (self.left, self.right))

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)


@dataclass(frozen=True)
class Release(Formula):
    """``left release_I right`` = ``not (not left until_I not right)`` (eq. 7)."""

    left: Formula
    right: Formula
    interval: Interval = UNBOUNDED

    def __post_init__(self) -> None:
        _check_interval(self)
        _check_depth(self, (self.left, self.right))

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)


#: Node types whose value at a sample depends on other samples.
TEMPORAL = (Next, Always, Eventually, Until, Release)


def _check_name(name: object) -> None:
    if not isinstance(name, str) or not name.isascii() or not name.isidentifier():
        raise FormulaError(f"signal name must be an ASCII identifier string, got {name!r}")
    if name in RESERVED:
        raise FormulaError(
            f"signal name {name!r} is a reserved word; reserved: {', '.join(sorted(RESERVED))}"
        )


def _check_interval(node: Formula) -> None:
    interval = node.interval  # type: ignore[attr-defined]
    if not isinstance(interval, Interval):
        raise FormulaError(
            f"{type(node).__name__} interval must be an Interval, got {type(interval).__name__}"
        )


def _init_nary(node: And | Or) -> None:
    operands = tuple(node.operands)
    if len(operands) < 2:
        raise FormulaError(f"{type(node).__name__} needs at least two operands, got {len(operands)}")
    object.__setattr__(node, "operands", operands)
    _check_depth(node, operands)


def walk(formula: Formula) -> Iterable[Formula]:
    """All nodes of ``formula``, parents before children, left to right."""
    stack = [formula]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(reversed(node.children()))


def signals_of(formula: Formula) -> set[str]:
    """Names of every signal the formula reads (predicates and Boolean atoms)."""
    names: set[str] = set()
    for node in walk(formula):
        if isinstance(node, Predicate):
            names.update(node.signals)
        elif isinstance(node, BoolAtom):
            names.add(node.name)
    return names


def boolean_signals_of(formula: Formula) -> set[str]:
    """Names of the signals used as Boolean atoms."""
    return {node.name for node in walk(formula) if isinstance(node, BoolAtom)}


def real_signals_of(formula: Formula) -> set[str]:
    """Names of the signals used inside predicates."""
    return {name for node in walk(formula) if isinstance(node, Predicate) for name in node.signals}


def temporal_horizon(formula: Formula) -> float:
    """The latest time [s] after t = 0 that the formula's value at t = 0 looks at.

    An operator with interval ``[lo, hi]`` looks ``hi`` seconds beyond the
    time its operands look at; an unbounded one, ``[lo, inf]``, means "to
    the end of the trace", which every trace has, so it counts as reaching
    ``lo``. ``next`` looks one sample ahead, not a number of seconds, and
    counts as 0. A trace shorter than the horizon leaves some window empty
    at t = 0: e.g. ``eventually[400, 500] p`` has horizon 500 s and, on a
    300 s trace, an empty window (robustness -inf).
    """
    ahead: dict[Formula, float] = {}
    for node in reversed(list(walk(formula))):  # children before parents
        below = max((ahead[child] for child in node.children()), default=0.0)
        interval = getattr(node, "interval", None)
        if interval is not None:
            below += interval.hi if interval.bounded else interval.lo
        ahead[node] = below
    return ahead[formula]


def is_propositional(formula: Formula) -> bool:
    """True when the formula contains no temporal operator."""
    return not any(isinstance(node, TEMPORAL) for node in walk(formula))


def validate_signals(
    formula: Formula, signals: Iterable[str], boolean: Iterable[str] = ()
) -> None:
    """Check that the formula only uses available signals, each as its kind.

    ``signals`` are the available real-valued signals and ``boolean`` the
    available Boolean ones (+1/-1). Raises :class:`UnknownSignalError` for a
    name in neither, and :class:`SignalError` for a Boolean signal compared
    in a predicate or a real signal used as a bare Boolean atom.
    """
    real = set(signals)
    flags = set(boolean)
    known = real | flags
    for name in sorted(signals_of(formula)):
        if name not in known:
            raise UnknownSignalError(name, known)
    for name in sorted(real_signals_of(formula) & (flags - real)):
        raise SignalError(
            f"Boolean signal {name!r} is used in a predicate; use it as a bare atom "
            f"(e.g. '{name} -> ...'); real signals: {', '.join(sorted(real)) or '(none)'}"
        )
    for name in sorted(boolean_signals_of(formula) & (real - flags)):
        raise SignalError(
            f"real signal {name!r} is used as a Boolean atom; compare it instead "
            f"(e.g. '{name} > 0'); Boolean signals: {', '.join(sorted(flags)) or '(none)'}"
        )


def check_normalization(
    formula: Formula, normalization: Mapping[str, float] | None
) -> dict[Predicate, float | None]:
    """Normalisation factor of every predicate of ``formula``.

    Returns a map predicate -> nu (``None`` = unnormalised). Raises
    :class:`NormalizationError` when a factor is not a finite positive
    number, when a predicate mixes signals with different factors (or with
    and without one), or when a factor is given for a signal used as a
    Boolean atom (atoms are never normalised). Factors for signals the
    formula does not use are ignored, so one table can serve many formulas.
    """
    factors = dict(normalization or {})
    for name, nu in factors.items():
        try:
            value = float(nu)
        except (TypeError, ValueError):
            raise NormalizationError(f"normalisation factor of {name!r} must be a number, got {nu!r}") from None
        if not (math.isfinite(value) and value > 0.0):
            raise NormalizationError(
                f"normalisation factor of {name!r} must be finite and > 0, got {nu!r}"
            )
        factors[name] = value
    for name in sorted(boolean_signals_of(formula)):
        if name in factors:
            raise NormalizationError(
                f"signal {name!r} is a Boolean atom, which is never normalised; "
                f"remove its factor {factors[name]!r}"
            )
    scales: dict[Predicate, float | None] = {}
    for node in walk(formula):
        if isinstance(node, Predicate) and node not in scales:
            found = {name: factors.get(name) for name in node.signals}
            distinct = set(found.values())
            if len(distinct) > 1:
                listing = ", ".join(
                    f"{name}: {'unnormalised' if nu is None else f'nu={nu!r}'}"
                    for name, nu in found.items()
                )
                raise NormalizationError(
                    f"predicate over {', '.join(found)} mixes normalisation factors ({listing}); "
                    "all its signals need the same factor"
                )
            scales[node] = distinct.pop()
    return scales


def saturate(raw: Number, scale: float | None) -> Number:
    """Table 2 normalisation: clip ``raw`` to [-scale, scale], divide by scale.

    ``scale=None`` returns ``raw`` unchanged. Works on floats and arrays with
    identical results.
    """
    if scale is None:
        return raw
    if isinstance(raw, np.ndarray):
        return np.clip(raw, -scale, scale) / scale
    return min(max(raw, -scale), scale) / scale
