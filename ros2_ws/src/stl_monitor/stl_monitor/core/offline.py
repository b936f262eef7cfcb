"""Offline STL robustness: eq. 10 of Torben et al. at every sample of a trace.

Discrete-time semantics on a trace ``(y_0, t_0), ..., (y_{n-1}, t_{n-1})``
with strictly increasing timestamps in seconds:

- ``true`` is +inf, ``false`` -inf; ``not`` negates; ``and``/``or`` are the
  pointwise min/max; ``a -> b`` is ``max(-a, b)``.
- ``next phi`` at sample i is ``phi`` at i+1, and -inf at the last sample.
- A sample j belongs to the window of sample i for interval ``[lo, hi]``
  when ``lo <= t_j - t_i <= hi``, the difference computed in float64; so
  membership is measured on timestamps, both ends are closed, and the same
  test is used by the online monitor.
- ``eventually_I phi`` is the max of ``phi`` over the window and -inf when
  the window holds no sample; ``always_I phi`` is the min, +inf when empty.
- ``phi1 until_I phi2`` at i is ``max over j in the window of
  min(phi2(j), min_{i <= k < j} phi1(k))`` (eq. 10f, k < j strict), -inf for
  an empty window; ``release`` is ``not (not phi1 until not phi2)``.

Every operator is O(n) in the trace length whatever the window width:

- window bounds come from one merge of the timestamps with the shifted
  timestamps per interval end (a stable sort of two sorted runs, which
  timsort does in one linear pass) plus a vectorised correction so they
  match the float64 difference test exactly;
- windows, bounded or not, and until are range folds over a monoid: max,
  min, or composition of the clamp maps ``x -> max(phi2(j), min(phi1(j),
  x))``, whose composition over ``[s, e]`` applied to -inf is the until
  term. :func:`_fold` answers all windows of an operator at once: windows
  reaching the trace end from a suffix scan, the others by cutting the
  samples into blocks no longer than the shortest window (prefix and
  suffix scans inside blocks, whole blocks in between folded recursively on
  the block totals). Windows are monotone, so each recursion level has at
  most about twice as many distinct windows as elements and the total work
  is a geometric series: O(n) with O(log w) vectorised passes.

min and max only select among their arguments, so any evaluation order
gives the same floats: the results equal the definitions exactly, and equal
the online monitor's.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .formula import (
    Always,
    And,
    BoolAtom,
    Constant,
    Eventually,
    Formula,
    Implies,
    Interval,
    Next,
    Not,
    Or,
    Predicate,
    Release,
    SignalError,
    TraceError,
    Until,
    boolean_signals_of,
    check_normalization,
    saturate,
    signals_of,
)

__all__ = ["robustness", "rho0", "check_times", "batch_times"]

_Elements = tuple[np.ndarray, ...]  # one monoid element per sample, split in arrays
_Combine = Callable[[_Elements, _Elements], _Elements]


def check_times(times: np.ndarray) -> np.ndarray:
    """``times`` as a float64 vector; raises :class:`TraceError` unless it is
    non-empty, finite and strictly increasing."""
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise TraceError(f"times must be a non-empty 1-D array, got shape {t.shape}")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise TraceError(f"timestamp {float(t[bad[0]])!r} at sample {bad[0]} is not finite")
    steps = np.flatnonzero(np.diff(t) <= 0.0)
    if steps.size:
        k = steps[0]
        raise TraceError(
            f"timestamps must strictly increase: sample {k + 1} has t={float(t[k + 1])!r} "
            f"after t={float(t[k])!r} at sample {k}"
        )
    return t


_CHECKED_IN_PYTHON = 64
"""Batch times are first checked in plain Python up to this many: numpy's fixed cost
of about 1 us per call exceeds the whole check of a batch of a few samples."""


def batch_times(times: ArrayLike, after: float | None = None) -> list[float]:
    """The timestamps [s] of a batch of samples as floats; raises :class:`TraceError`
    (naming the sample) unless they are non-empty, finite, strictly increasing
    and after ``after`` (the previous sample's time, if any)."""
    try:
        stamps = np.asarray(times, dtype=float)
    except (TypeError, ValueError):
        raise TraceError(f"timestamps must be numbers, got {times!r}") from None
    values = stamps.tolist() if stamps.ndim == 1 else []
    if not (values and len(values) <= _CHECKED_IN_PYTHON and all(map(math.isfinite, values))
            and all(map(operator.lt, values, values[1:]))):
        check_times(stamps)
    if after is not None and values[0] <= after:
        raise TraceError(f"timestamp {values[0]!r} is not after the previous timestamp {after!r}; "
                         "timestamps must strictly increase")
    return values


def _signal_arrays(
    formula: Formula, times: np.ndarray, signals: Mapping[str, np.ndarray]
) -> dict[str, np.ndarray]:
    values: dict[str, np.ndarray] = {}
    for name in sorted(signals_of(formula)):
        if name not in signals:
            raise SignalError(
                f"the trace has no signal {name!r}; it has: {', '.join(sorted(signals)) or '(none)'}"
            )
        try:
            array = np.asarray(signals[name], dtype=float)
        except (TypeError, ValueError):
            raise SignalError(f"signal {name!r} is not numeric") from None
        if array.shape != times.shape:
            raise SignalError(
                f"signal {name!r} has shape {array.shape}, but there are {times.size} timestamps"
            )
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            k = bad[0]
            raise SignalError(
                f"signal {name!r} is {float(array[k])!r} at sample {k} (t={float(times[k])!r}); "
                "values must be finite"
            )
        values[name] = array
    for name in sorted(boolean_signals_of(formula)):
        bad = np.flatnonzero((values[name] != 1.0) & (values[name] != -1.0))
        if bad.size:
            k = bad[0]
            raise SignalError(
                f"Boolean signal {name!r} is {float(values[name][k])!r} at sample {k} (t={float(times[k])!r}); "
                "Boolean samples must be +1 (true) or -1 (false)"
            )
    return values


def _insertion_points(times: np.ndarray, keys: np.ndarray, strict: bool) -> np.ndarray:
    """``np.searchsorted(times, keys, side="right" if strict else "left")`` for
    sorted ``keys``, in O(n): a stable sort of two sorted runs is a single
    timsort merge. Equal values sort times-first for "right" and keys-first
    for "left"; a key's rank minus the keys before it counts the times
    before it."""
    n = times.size
    merged = np.concatenate([times, keys] if strict else [keys, times])
    rank = np.empty(2 * n, dtype=np.intp)
    rank[np.argsort(merged, kind="stable")] = np.arange(2 * n)
    first_key = n if strict else 0
    return rank[first_key : first_key + n] - np.arange(n)


def _first_reaching(times: np.ndarray, offset: float, strict: bool) -> np.ndarray:
    """Per sample i, the first j with ``t_j - t_i >= offset`` (``>`` if strict), n if none.

    The merge uses ``t_i + offset``, which can differ from the float64
    difference test by an ulp; the loops move the few affected indices to
    where the difference test says, so windows match exactly.
    """
    n = times.size
    j = _insertion_points(times, times + offset, strict)

    def reaches(k: np.ndarray) -> np.ndarray:
        gap = np.take(times, k, mode="clip") - times
        return ((gap > offset) if strict else (gap >= offset)) & (k >= 0) & (k < n)

    while True:
        back = reaches(j - 1)
        if not back.any():
            break
        j = j - back
    while True:
        forward = (j < n) & ~reaches(j)
        if not forward.any():
            break
        j = j + forward
    return j


def _max(a: _Elements, b: _Elements) -> _Elements:
    return (np.maximum(a[0], b[0]),)


def _min(a: _Elements, b: _Elements) -> _Elements:
    return (np.minimum(a[0], b[0]),)


def _compose_clamps(a: _Elements, b: _Elements) -> _Elements:
    """(p, q) stands for x -> max(p, min(q, x)); returns the map a(b(x))."""
    return (np.maximum(a[0], np.minimum(a[1], b[0])), np.minimum(a[1], b[1]))


@dataclass(frozen=True)
class _Monoid:
    """An associative ``combine`` on tuples of arrays with its neutral element.

    ``ufunc`` is set for the one-array monoids max and min, whose scans numpy
    runs natively.
    """

    combine: _Combine
    identity: tuple[float, ...]
    ufunc: np.ufunc | None = None

    def scan(self, elements: _Elements) -> _Elements:
        """Inclusive prefix fold along the last axis, O(L) work.

        Generic case: pair neighbours, scan the pairs recursively (log2(L)
        passes), then fill odd positions from the pair scan and even ones by
        one more combine.
        """
        if self.ufunc is not None:
            return (self.ufunc.accumulate(elements[0], axis=-1),)
        length = elements[0].shape[-1]
        if length == 1:
            return elements
        combine = self.combine
        pairs = combine(
            tuple(x[..., 0 : length - 1 : 2] for x in elements), tuple(x[..., 1:length:2] for x in elements)
        )
        paired = self.scan(pairs)  # paired[b] = x_0 .. x_{2b+1}
        extended = combine(
            tuple(p[..., : (length - 1) // 2] for p in paired), tuple(x[..., 2:length:2] for x in elements)
        )
        out = tuple(np.empty_like(x) for x in elements)
        for o, x, p, q in zip(out, elements, paired, extended):
            o[..., 0] = x[..., 0]
            o[..., 1::2] = p
            o[..., 2::2] = q
        return out

    def suffix_scan(self, elements: _Elements) -> _Elements:
        """Fold of ``x[..., j:]`` for every j: the prefix scan of the reversed
        sequence under the swapped operation."""
        swapped = _Monoid(lambda a, b: self.combine(b, a), self.identity, self.ufunc)
        backwards = swapped.scan(tuple(x[..., ::-1] for x in elements))
        return tuple(x[..., ::-1] for x in backwards)

    def fill(self, size: int) -> _Elements:
        return tuple(np.full(size, neutral) for neutral in self.identity)


_MAXIMUM = _Monoid(_max, (-math.inf,), np.maximum)
_MINIMUM = _Monoid(_min, (math.inf,), np.minimum)
_CLAMPS = _Monoid(_compose_clamps, (-math.inf, math.inf))


def _fold(elements: _Elements, s: np.ndarray, e: np.ndarray, monoid: _Monoid) -> _Elements:
    """Fold ``elements[s[k] .. e[k]]`` (inclusive, left to right) for every k.

    ``elements`` are equally long 1-D arrays, one monoid element per sample.
    Requires ``s <= e`` and both non-decreasing. Windows that reach the last
    sample are read off one suffix scan of the region they cover;
    single-sample windows are read directly; the rest go to
    :func:`_fold_blocks`.
    """
    if s.size == 0:
        return monoid.fill(0)
    n = elements[0].size
    tail = int(np.searchsorted(e, n - 1))  # windows from here on end at n - 1
    single = s[:tail] == e[:tail]
    if tail == s.size and not single.any():
        return _fold_blocks(elements, s, e, monoid)
    result = monoid.fill(s.size)
    if tail < s.size:
        first = s[tail]
        suffix = monoid.suffix_scan(tuple(x[first:] for x in elements))
        for r, x in zip(result, suffix):
            r[tail:] = x[s[tail:] - first]
    singles, spans = np.flatnonzero(single), np.flatnonzero(~single)
    for r, x in zip(result, elements):
        r[singles] = x[s[singles]]
    if spans.size:
        for r, x in zip(result, _fold_blocks(elements, s[spans], e[spans], monoid)):
            r[spans] = x
    return result


def _fold_blocks(elements: _Elements, s: np.ndarray, e: np.ndarray, monoid: _Monoid) -> _Elements:
    """:func:`_fold` for windows of at least two samples.

    The samples are cut into blocks of B, the largest power of two not above
    the shortest window, so a window is the suffix of its first block, whole
    blocks in between (folded recursively on the block totals, an array B
    times shorter) and the prefix of its last block; a window inside one
    block is that whole block. Monotone windows repeat, and each distinct
    one is folded once: a level has at most about twice as many distinct
    windows as elements, so the total work is O(n).
    """
    fresh = np.empty(s.size, dtype=bool)
    fresh[0] = True
    fresh[1:] = (s[1:] != s[:-1]) | (e[1:] != e[:-1])
    if not fresh.all():
        unique = _fold_blocks(elements, s[fresh], e[fresh], monoid)
        which = np.cumsum(fresh) - 1
        return tuple(part[which] for part in unique)
    n = elements[0].size
    block = 1 << int(np.log2(int((e - s).min()) + 1))
    count = -(-n // block)
    grid = tuple(
        np.concatenate([x, np.full(count * block - n, neutral)]).reshape(count, block)
        for x, neutral in zip(elements, monoid.identity)
    )
    prefix = tuple(x.ravel() for x in monoid.scan(grid))
    suffix = tuple(x.ravel() for x in monoid.suffix_scan(grid))
    first, last = s // block, e // block
    left = tuple(x[s] for x in suffix)
    split = first < last
    right = tuple(np.where(split, x[e], neutral) for x, neutral in zip(prefix, monoid.identity))
    inner = np.flatnonzero(last - first >= 2)
    if inner.size:
        totals = tuple(x[block - 1 :: block] for x in prefix)
        middle = monoid.fill(s.size)
        for part, value in zip(middle, _fold(totals, first[inner] + 1, last[inner] - 1, monoid)):
            part[inner] = value
        left = monoid.combine(left, middle)
    return monoid.combine(left, right)


@dataclass
class _Trace:
    times: np.ndarray
    values: dict[str, np.ndarray]
    scales: dict[Predicate, float | None]
    windows: dict[Interval, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    def window(self, interval: Interval) -> tuple[np.ndarray, np.ndarray]:
        """First and last sample index (inclusive) of every sample's window."""
        if interval not in self.windows:
            n = self.times.size
            if interval.lo == 0.0:  # t_i - t_i = 0 and earlier samples give < 0
                start = np.arange(n)
            else:
                start = _first_reaching(self.times, interval.lo, strict=False)
            if interval.bounded:
                end = _first_reaching(self.times, interval.hi, strict=True) - 1
            else:
                end = np.full(n, n - 1)
            self.windows[interval] = (start, end)
        return self.windows[interval]


def _window_extreme(x: np.ndarray, s: np.ndarray, e: np.ndarray, maximum: bool) -> np.ndarray:
    monoid = _MAXIMUM if maximum else _MINIMUM
    filled = s <= e
    if filled.all():
        return _fold((x,), s, e, monoid)[0]
    (out,) = monoid.fill(x.size)
    which = np.flatnonzero(filled)
    if which.size:
        out[which] = _fold((x,), s[which], e[which], monoid)[0]
    return out


def _until(r1: np.ndarray, r2: np.ndarray, s: np.ndarray, e: np.ndarray) -> np.ndarray:
    # For j in [s_i, e_i]: min_{i<=k<j} r1 = min(min r1[i..s_i-1], min r1[s_i..j-1]);
    # the first part does not depend on j and factors out of the max.
    out = np.full(r1.size, -math.inf)
    filled = np.flatnonzero(s <= e)
    if filled.size:
        start, end = s[filled], e[filled]
        before = np.full(filled.size, math.inf)
        gap = np.flatnonzero(start > filled)
        if gap.size:
            before[gap] = _fold((r1,), filled[gap], start[gap] - 1, _MINIMUM)[0]
        after = _fold((r2, r1), start, end, _CLAMPS)[0]
        out[filled] = np.minimum(before, after)
    return out


def _evaluate(node: Formula, trace: _Trace) -> np.ndarray:
    n = trace.times.size
    if isinstance(node, Constant):
        return np.full(n, math.inf if node.value else -math.inf)
    if isinstance(node, BoolAtom):
        return trace.values[node.name]
    if isinstance(node, Predicate):
        return saturate(node.raw_robustness(trace.values), trace.scales[node])
    if isinstance(node, Not):
        return -_evaluate(node.operand, trace)
    if isinstance(node, And):
        return np.minimum.reduce([_evaluate(child, trace) for child in node.operands])
    if isinstance(node, Or):
        return np.maximum.reduce([_evaluate(child, trace) for child in node.operands])
    if isinstance(node, Implies):
        return np.maximum(-_evaluate(node.antecedent, trace), _evaluate(node.consequent, trace))
    if isinstance(node, Next):
        inner = _evaluate(node.operand, trace)
        return np.append(inner[1:], -math.inf)
    if isinstance(node, (Always, Eventually)):
        s, e = trace.window(node.interval)
        return _window_extreme(_evaluate(node.operand, trace), s, e, isinstance(node, Eventually))
    if isinstance(node, Until):
        s, e = trace.window(node.interval)
        return _until(_evaluate(node.left, trace), _evaluate(node.right, trace), s, e)
    if isinstance(node, Release):
        s, e = trace.window(node.interval)
        return -_until(-_evaluate(node.left, trace), -_evaluate(node.right, trace), s, e)
    raise TypeError(f"not a formula node: {type(node).__name__}")


def robustness(
    formula: Formula,
    times: np.ndarray,
    signals: Mapping[str, np.ndarray],
    normalization: Mapping[str, float] | None = None,
) -> np.ndarray:
    """Robustness of ``formula`` at every sample (eq. 10, discrete time).

    ``times`` [s] must be strictly increasing; ``signals`` maps every signal
    the formula reads to an array of the same length (Boolean atoms: +1/-1).
    ``normalization`` maps signal names to their factor nu (Table 2).
    Returns a new float64 array of ``len(times)`` values, zeros as +0.0.

    Raises :class:`TraceError`, :class:`SignalError` or
    :class:`NormalizationError` (all :class:`STLError`) for bad input.
    """
    scales = check_normalization(formula, normalization)
    t = check_times(times)
    trace = _Trace(t, _signal_arrays(formula, t, signals), scales)
    # "+ 0.0" makes a zero +0.0: min and max may pick either zero of a tie, so only
    # canonical zeros make the result independent of the order of evaluation.
    return np.array(_evaluate(formula, trace), dtype=float) + 0.0


def rho0(
    formula: Formula,
    times: np.ndarray,
    signals: Mapping[str, np.ndarray],
    normalization: Mapping[str, float] | None = None,
) -> float:
    """Robustness at the first sample, the paper's [[phi]](w); see :func:`robustness`."""
    return float(robustness(formula, times, signals, normalization)[0])
