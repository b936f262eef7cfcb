"""Online STL robustness: one sample or a batch at a time, with a robust-satisfaction interval.

:class:`OnlineMonitor` receives the samples of a run in time order, one at a
time (:meth:`~OnlineMonitor.update`) or n at once
(:meth:`~OnlineMonitor.update_batch`; :func:`update_batch` for L parallel
monitors of one formula, e.g. one per obstacle), in any mix: the results
are the same floats. After each sample it reports an :class:`OnlineResult`
(a batch: one row of :class:`BatchResult` per sample):

- ``lower``/``upper``: bounds on the final rho(0) of the run over every
  possible continuation of the trace (including ending now). Unknown future
  values of a normalised predicate range over [-1, 1], of an unnormalised
  one over [-inf, inf], of a Boolean atom over [-1, 1]; operators propagate
  these ranges (so e.g. ``eventually[1, 2] p`` may still end at -inf, the
  value of an empty window). For ``always phi`` with propositional ``phi``
  the interval is [min(running min, -1), running min].
- ``value``: the robustness at time 0 of the trace received so far, as if it
  ended now, *exactly* (the same float as :func:`offline.rho0` on the
  prefix) whenever no temporal operator is nested inside the operand of
  another one - true for the paper's three requirements. With nesting,
  computing that exactly would cost O(window) per sample, so ``value`` is
  then defined as: every temporal operator on the formula's outer Boolean
  layer is evaluated over the prefix of its operand signals that is already
  final (an inner ``eventually[0, 5] p`` at sample k is final once a sample
  more than 5 s after t_k has arrived), and the result is clipped into
  [lower, upper]. In both cases lower <= value <= upper.
- once rho(0) is determined, ``value == lower == upper`` and later samples
  are only checked, not evaluated.

:meth:`~OnlineMonitor.finish` ends the trace and returns rho(0); it is the
same float as the offline :func:`offline.rho0` of the whole trace, because
both evaluators use the same window test (``lo <= t_j - t_i <= hi`` in
float64), the same predicate arithmetic and only min/max/negation, which
select values without rounding.

Cost: amortised O(1) per sample and operator, whatever the trace length and
window width. Each node emits the values of its sub-formula in sample order
as they become final. Windows use monotone deques (Lemire's sliding
min/max); until uses a second monotone deque for ``min phi1`` before the
window and a two-stack queue of clamp maps for the window itself (the same
monoid as the offline evaluator). Propositional sub-formulas are compiled
into one Python function each. Nodes on the outer Boolean layer (the
"head") only compute the value at sample 0; a head over propositional
operands (the ``_Flat*`` heads: the paper's three requirements, any
``always``/``eventually``/``until``/``next`` over propositions) evaluates
them itself, since its state after sample k depends on the samples up to k
alone. Memory: the timestamps (one float per sample) plus the values still
pending in some window.

Batches: a formula without temporal nesting is evaluated over a whole batch
(of at least :data:`VECTOR_MIN_SAMPLES` samples) and all lanes with numpy:
the compiled propositions on arrays, a flat head's running min/max as one
``accumulate``; a nested formula, or a short batch, goes sample by sample.
min and max may pick either zero of a tie between +0.0 and -0.0 depending on
the order of evaluation, which only ever changes the sign of a zero result
(values only pass through min, max and negation after the predicates), so
every result is returned canonical, +0.0 for a zero, as the offline
evaluator's are: the two paths, and the offline evaluator, then agree bit
for bit.
"""

from __future__ import annotations

import functools
import math
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from typing import NamedTuple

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
    Next,
    Not,
    Or,
    Predicate,
    Release,
    SignalError,
    STLError,
    TraceError,
    Until,
    boolean_signals_of,
    check_normalization,
    is_propositional,
    signals_of,
)
from .offline import batch_times

__all__ = ["OnlineMonitor", "OnlineResult", "BatchResult", "MonitorError", "update_batch", "advance_lanes", "VECTOR_MIN_SAMPLES"]

INF = math.inf
_Sample = Mapping[str, float]
_Interval = tuple[float, float]


class MonitorError(STLError):
    """The monitor was used out of order (e.g. update after finish)."""


class OnlineResult(NamedTuple):
    """Robustness of the trace so far at t = 0 and the interval of its final value."""

    value: float
    lower: float
    upper: float


_result = functools.partial(tuple.__new__, OnlineResult)  # OnlineResult of a 3-tuple, without unpacking


# -- value ranges ---------------------------------------------------------

def _value_range(node: Formula, scales: Mapping[Predicate, float | None]) -> _Interval:
    """Every value ``node`` can take at any sample of any trace."""
    if isinstance(node, Constant):
        v = INF if node.value else -INF
        return (v, v)
    if isinstance(node, BoolAtom):
        return (-1.0, 1.0)
    if isinstance(node, Predicate):
        return (-INF, INF) if scales[node] is None else (-1.0, 1.0)
    if isinstance(node, (Not, And, Or, Implies)):
        return _Combination.of(node).interval([_value_range(c, scales) for c in node.children()])
    if isinstance(node, Next):
        return (-INF, _value_range(node.operand, scales)[1])  # -inf at the last sample
    # A window with lower end 0 always holds the sample itself, else it may be empty.
    closed_start = node.interval.lo == 0.0  # type: ignore[attr-defined]
    if isinstance(node, Eventually):
        lo, hi = _value_range(node.operand, scales)
        return (lo if closed_start else -INF, hi)
    if isinstance(node, Always):
        lo, hi = _value_range(node.operand, scales)
        return (lo, hi if closed_start else INF)
    lo2, hi2 = _value_range(node.right, scales)  # type: ignore[attr-defined]
    if isinstance(node, Until):  # the j = i term is phi2(i) when lo = 0
        return (lo2 if closed_start else -INF, hi2)
    return (lo2, hi2 if closed_start else INF)  # Release, by duality


class _Combination:
    """A Boolean operator as ``reduce(+-v_k)``: which operands it negates, then min/max."""

    def __init__(self, negated: tuple[bool, ...], reduce: Callable[..., float] | None) -> None:
        self.negated = negated
        self.reduce = reduce

    @classmethod
    def of(cls, node: Formula) -> "_Combination":
        if isinstance(node, Not):
            return cls((True,), None)
        if isinstance(node, Implies):
            return cls((True, False), max)
        return cls((False,) * len(node.children()), min if isinstance(node, And) else max)

    def apply(self, values: list[float]) -> float:
        signed = [-v if neg else v for v, neg in zip(values, self.negated)]
        return signed[0] if self.reduce is None else self.reduce(signed)

    def interval(self, intervals: list[_Interval]) -> _Interval:
        """Image of the operand intervals (min/max are monotone, negation flips)."""
        signed = [(-hi, -lo) if neg else (lo, hi) for (lo, hi), neg in zip(intervals, self.negated)]
        if self.reduce is None:
            return signed[0]
        return (self.reduce(lo for lo, _ in signed), self.reduce(hi for _, hi in signed))


def _compile(
    formula: Formula, scales: Mapping[Predicate, float | None], vector: bool = False
) -> Callable[..., float]:
    """One Python function evaluating a propositional formula on one sample, or
    with ``vector`` on arrays of samples (``evaluate(columns, shape)``: every
    signal an array of ``shape``).

    The function is generated as straight-line code (so any depth compiles)
    with one variable per distinct sub-formula, computed once. It spells out
    the arithmetic of :meth:`Predicate.raw_robustness` and :func:`saturate`
    (terms summed left to right, a coefficient of 1 not multiplied, then
    saturation and division), elementwise the same IEEE operations on floats
    and on arrays, so the values are bit-identical to the offline ones and
    between the two variants. The float variant writes ``min``/``max`` as the
    comparisons the builtins make, at a third of the cost of one closure per
    node; the array variant uses ``numpy.minimum``/``maximum``, which may pick
    the other zero of a tie between +0.0 and -0.0, the one way two evaluation
    orders can differ (the monitor's results are canonical: +0.0). Signal
    names are identifiers and numbers are written with ``repr``, which
    round-trips floats exactly.
    """
    lines: list[str] = []
    names: dict[Formula, str] = {}  # each variable is assigned by its own node's lines only

    def reduce(target: str, operands: list[str], smaller: bool) -> None:
        if vector:
            expression = operands[0]
            for operand in operands[1:]:
                expression = f"{'minimum' if smaller else 'maximum'}({expression}, {operand})"
            lines.append(f"    {target} = {expression}")
            return
        # builtin min/max keep the first extreme: x = y if y < x else x
        lines.append(f"    {target} = {operands[0]}")
        for operand in operands[1:]:
            test = f"{operand} {'<' if smaller else '>'} {target}"
            lines.append(f"    {target} = {operand} if {test} else {target}")

    def emit(node: Formula) -> str:
        if node in names:
            return names[node]
        operands = [emit(child) for child in node.children()]
        target = f"r{len(names)}"
        if isinstance(node, Constant):
            value = "INF" if node.value else "-INF"
            lines.append(f"    {target} = {f'full(shape, {value})' if vector else value}")
        elif isinstance(node, BoolAtom):
            lines.append(f"    {target} = sample[{node.name!r}]")
        elif isinstance(node, Predicate):
            parts = []
            for term in node.terms:
                value = f"sample[{term.signal!r}]"
                if term.absolute:
                    value = f"abs({value})"
                if term.coefficient != 1.0:
                    value = f"{term.coefficient!r} * {value}"
                parts.append(value)
            total = " + ".join(parts)
            raw = f"{node.bound!r} - ({total})" if node.op in ("<=", "<") else f"{total} - {node.bound!r}"
            lines.append(f"    {target} = {raw}")
            scale = scales[node]
            if scale is not None:  # min(max(raw, -nu), nu) / nu
                low, high = repr(-scale), repr(scale)
                if vector:
                    lines.append(f"    {target} = minimum(maximum({target}, {low}), {high}) / {high}")
                else:
                    lines.append(f"    {target} = {low} if {low} > {target} else {target}")
                    lines.append(f"    {target} = ({high} if {high} < {target} else {target}) / {high}")
        else:
            if isinstance(node, Not):
                lines.append(f"    {target} = -{operands[0]}")
            elif isinstance(node, Implies):
                reduce(target, [f"-{operands[0]}", operands[1]], smaller=False)
            else:
                reduce(target, operands, smaller=isinstance(node, And))
        names[node] = target
        return target

    result = emit(formula)
    source = "def evaluate(sample, shape=None):\n" + "\n".join(lines) + f"\n    return {result}\n"
    namespace: dict = {"INF": INF, "minimum": np.minimum, "maximum": np.maximum, "full": np.full}
    exec(compile(source, "<stl formula>", "exec"), namespace)  # source built above from the AST
    return namespace["evaluate"]


# -- stream nodes: emit the sub-formula's value at every sample, in order ---

class _Compiled:
    """A propositional sub-formula compiled for one sample (``function``) and, on
    first use, for a batch of samples (:meth:`vector`); stateless, so the
    monitors of one plan share it."""

    def __init__(self, formula: Formula, scales: Mapping[Predicate, float | None]) -> None:
        self.formula, self.scales = formula, scales
        self.function = _compile(formula, scales)
        self._vector: Callable[..., np.ndarray] | None = None

    def vector(self, batch: "_Batch") -> np.ndarray:
        if self._vector is None:
            self._vector = _compile(self.formula, self.scales, vector=True)
        return self._vector(batch.columns, batch.shape)


class _Pointwise:
    def __init__(self, compiled: _Compiled) -> None:
        self.function = compiled.function
        self.vector = compiled.vector


class _PointwiseStream(_Pointwise):
    def __init__(self, compiled: _Compiled) -> None:
        super().__init__(compiled)
        self.out: deque[float] = deque()

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        if sample is not None:
            self.out.append(self.function(sample))

    @staticmethod
    def advance_lanes(lanes: list, batch: "_Batch", inputs: list) -> np.ndarray:
        return lanes[0].vector(batch)


class _CombineStream:
    def __init__(self, combination: _Combination, children: list) -> None:
        self.combination = combination
        self.inputs = [child.out for child in children]
        self.out: deque[float] = deque()

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        inputs, apply = self.inputs, self.combination.apply
        while all(inputs):
            self.out.append(apply([queue.popleft() for queue in inputs]))


class _NextStream:
    def __init__(self, child) -> None:
        self.input = child.out
        self.skipped_first = False
        self.out: deque[float] = deque()

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        queue = self.input
        if queue and not self.skipped_first:
            queue.popleft()  # phi at sample 0 is nobody's next value
            self.skipped_first = True
        while queue:
            self.out.append(queue.popleft())
        if finished:
            self.out.append(-INF)  # next at the last sample


def _window_end(times: Sequence[float], end: int, n: int, ti: float, hi: float) -> int:
    """Index just past the last of the ``n`` samples within ``hi`` seconds after
    ``ti``, scanning on from ``end`` (windows only move forward: amortised O(1))."""
    while end < n and times[end] - ti <= hi:
        end += 1
    return end


class _WindowStream:
    """always_I / eventually_I at every sample: Lemire's monotone deque."""

    def __init__(self, child, lo: float, hi: float, maximum: bool, times: list[float]) -> None:
        self.input = child.out
        self.input_base = 0  # sample index of input[0]
        self.lo, self.hi, self.maximum = lo, hi, maximum
        self.neutral = -INF if maximum else INF
        self.times = times
        self.extremes: deque[tuple[int, float]] = deque()  # candidates, values monotone
        self.next = 0  # next sample whose value to emit
        self.start = 0  # first sample with t - t_next >= lo
        self.end = 0  # first sample with t - t_next > hi
        self.out: deque[float] = deque()

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        times, lo, hi, maximum = self.times, self.lo, self.hi, self.maximum
        queue, extremes = self.input, self.extremes
        while self.next < n:
            i = self.next
            ti = times[i]
            self.end = end = _window_end(times, self.end, n, ti, hi)
            if end == n and not finished:
                return  # a later sample may still fall in the window
            start = self.start
            while start < n and times[start] - ti < lo:
                start += 1
            self.start = start
            base = self.input_base
            if base + len(queue) < end:
                return  # operand values in the window are not final yet
            while base < end:
                v = queue.popleft()
                if base >= start:
                    if maximum:
                        while extremes and extremes[-1][1] <= v:
                            extremes.pop()
                    else:
                        while extremes and extremes[-1][1] >= v:
                            extremes.pop()
                    extremes.append((base, v))
                base += 1
            self.input_base = base
            while extremes and extremes[0][0] < start:
                extremes.popleft()
            self.out.append(extremes[0][1] if extremes else self.neutral)
            self.next = i + 1


class _ClampQueue:
    """FIFO of maps f_j(x) = max(p_j, min(q_j, x)) with their composition.

    Two-stack queue (amortised O(1) push, evict, query): ``back`` holds raw
    maps and their running composition, ``front`` holds, from its end, the
    oldest maps each with the composition from it to the end of ``front``.
    """

    def __init__(self) -> None:
        self.front: list[tuple[int, float, float]] = []
        self.back: list[tuple[int, float, float]] = []
        self.back_p, self.back_q = -INF, INF

    def push(self, j: int, p: float, q: float) -> None:
        self.back.append((j, p, q))
        # (back_p, back_q) o f: max(bp, min(bq, p)), min(bq, q)
        self.back_p = max(self.back_p, min(self.back_q, p))
        self.back_q = min(self.back_q, q)

    def evict_before(self, start: int) -> None:
        front = self.front
        while True:
            if not front:
                if not self.back or self.back[0][0] >= start:
                    return
                composed_p, composed_q = -INF, INF
                for j, p, q in reversed(self.back):
                    composed_p = max(p, min(q, composed_p))
                    composed_q = min(q, composed_q)
                    front.append((j, composed_p, composed_q))
                self.back.clear()
                self.back_p, self.back_q = -INF, INF
            if front[-1][0] >= start:
                return
            front.pop()

    def value(self) -> float:
        """Composition of all maps applied to -inf."""
        if not self.front:
            return self.back_p
        _, p, q = self.front[-1]
        return max(p, min(q, self.back_p))


class _UntilStream:
    """until_I at every sample; ``negate`` turns it into release (eq. 7)."""

    def __init__(self, left, right, lo: float, hi: float, negate: bool, times: list[float]) -> None:
        self.left, self.right = left.out, right.out
        self.lo, self.hi, self.negate = lo, hi, negate
        self.times = times
        self.before_input: deque[float] = deque()  # phi1 for min phi1[i .. start-1]
        self.before_base = 0
        self.before_min: deque[tuple[int, float]] = deque()
        self.window_left: deque[float] = deque()  # phi1, phi2 for the window maps
        self.window_right: deque[float] = deque()
        self.window_base = 0
        self.maps = _ClampQueue()
        self.next = 0
        self.start = 0
        self.end = 0
        self.out: deque[float] = deque()

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        sign = -1.0 if self.negate else 1.0
        while self.left:
            v = sign * self.left.popleft()
            self.before_input.append(v)
            self.window_left.append(v)
        while self.right:
            self.window_right.append(sign * self.right.popleft())
        times, lo, hi = self.times, self.lo, self.hi
        before_min, maps = self.before_min, self.maps
        while self.next < n:
            i = self.next
            ti = times[i]
            self.end = end = _window_end(times, self.end, n, ti, hi)
            if end == n and not finished:
                return
            start = self.start
            while start < n and times[start] - ti < lo:
                start += 1
            self.start = start
            if start < end:
                base = self.window_base
                if base + len(self.window_left) < end or base + len(self.window_right) < end:
                    return  # operand values in the window are not final yet
            # Also for an empty window: values no later sample needs are dropped, so
            # the queues stay bounded when every window is empty.
            self._fold(i, start, end)
            value = min(before_min[0][1] if before_min else INF, maps.value()) \
                if start < end else -INF  # max over an empty window
            self.out.append(sign * value)
            self.next = i + 1

    def _fold(self, i: int, start: int, end: int) -> None:
        """Fold the arrived operand values of sample ``i``: phi1 before the window
        (indices < ``start``) into the running min from ``i`` on, and the window
        [``start``, ``end``) into the clamp maps. Values that have not arrived yet
        are folded for a later sample (windows and ``start`` only move forward)."""
        before_min, maps = self.before_min, self.maps
        k = self.before_base
        while k < start and self.before_input:
            v = self.before_input.popleft()
            if k >= i:
                while before_min and before_min[-1][1] >= v:
                    before_min.pop()
                before_min.append((k, v))
            k += 1
        self.before_base = k
        while before_min and before_min[0][0] < i:
            before_min.popleft()
        base = self.window_base
        while base < end and self.window_left and self.window_right:
            v1, v2 = self.window_left.popleft(), self.window_right.popleft()
            if base >= start:
                maps.push(base, v2, v1)
            base += 1
        self.window_base = base
        maps.evict_before(start)


# -- head nodes: only the value at sample 0, with bounds --------------------

class _Head:
    """A head node: ``final`` once rho(0) is determined, else ``bounds()`` and ``provisional()``."""

    final: float | None

    def result(self) -> tuple[float, float, float]:
        """(value, lower, upper) of a head that is not final, canonical zeros."""
        lower, upper = self.bounds()
        return min(max(self.provisional(), lower), upper) + 0.0, lower + 0.0, upper + 0.0


class _PointwiseHead(_Pointwise, _Head):
    def __init__(self, compiled: _Compiled) -> None:
        super().__init__(compiled)
        self.final: float | None = None

    @staticmethod
    def advance_lanes(lanes: list, batch: "_Batch", inputs: list) -> "_HeadLanes":
        first = lanes[0].vector(batch.head())  # not final yet: the batch begins the trace
        for lane, value in zip(lanes, first[0].tolist()):
            lane.final = value
        return _final_lanes(lanes, batch)

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        if self.final is None and sample is not None:
            self.final = self.function(sample)

    def bounds(self) -> _Interval:
        return (self.final, self.final)  # type: ignore[return-value]

    def provisional(self) -> float:
        return self.final  # type: ignore[return-value]


class _CombineHead(_Head):
    def __init__(self, combination: _Combination, children: list) -> None:
        self.combination = combination
        self.children = children
        self.final: float | None = None

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        if self.final is None and all(child.final is not None for child in self.children):
            self.final = self.combination.apply([child.final for child in self.children])

    def bounds(self) -> _Interval:
        if self.final is not None:
            return (self.final, self.final)
        return self.combination.interval([child.bounds() for child in self.children])

    def provisional(self) -> float:
        if self.final is not None:
            return self.final
        return self.combination.apply([child.provisional() for child in self.children])

    @staticmethod
    def advance_lanes(lanes: list, batch: "_Batch", inputs: list["_HeadLanes"]) -> "_HeadLanes":
        combination = lanes[0].combination
        negated = combination.negated
        lows = [-r.upper if neg else r.lower for r, neg in zip(inputs, negated)]
        highs = [-r.lower if neg else r.upper for r, neg in zip(inputs, negated)]
        values = [-r.provisional if neg else r.provisional for r, neg in zip(inputs, negated)]
        if combination.reduce is not None:
            ufunc = np.minimum if combination.reduce is min else np.maximum
            lows, highs, values = ([functools.reduce(ufunc, terms)] for terms in (lows, highs, values))
        final_at = max(r.final_at for r in inputs)
        if final_at < batch.size:  # every operand is final from here on, so this is too
            for lane, value in zip(lanes, values[0][final_at].tolist()):
                lane.final = value
        return _HeadLanes(lows[0], highs[0], values[0], final_at)


class _NextHead(_Head):
    def __init__(self, child, operand_range: _Interval) -> None:
        self.input = child.out
        self.operand_range = operand_range
        self.received = 0
        self.samples = 0
        self.final: float | None = None

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        self.samples = n
        queue = self.input
        while queue and self.final is None:
            v = queue.popleft()
            if self.received == 1:
                self.final = v
            self.received += 1
        queue.clear()
        if self.final is None and finished:
            self.final = -INF  # the trace has a single sample

    def bounds(self) -> _Interval:
        if self.final is not None:
            return (self.final, self.final)
        lo, hi = self.operand_range
        return (-INF if self.samples < 2 else lo, hi)

    def provisional(self) -> float:
        return -INF if self.final is None else self.final

def _window_bounds(aggregate: float, operand_range: _Interval, maximum: bool, known: bool, more: bool
                   ) -> _Interval:
    """Bounds of a window's final max (``maximum``) or min given the aggregate so
    far: ``known`` if an operand value in the window is still to come, ``more``
    if the window may still gain samples."""
    low, high = operand_range
    if maximum:
        return (max(aggregate, low) if known else aggregate, max(aggregate, high) if more else aggregate)
    return (min(aggregate, low) if more else aggregate, min(aggregate, high) if known else aggregate)


class _WindowHead(_Head):
    """always_I / eventually_I at sample 0: a running min/max over its window."""

    def __init__(
        self, child, lo: float, hi: float, maximum: bool, operand_range: _Interval, times: list[float]
    ) -> None:
        self.input = child.out
        self.lo, self.hi, self.maximum = lo, hi, maximum
        self.operand_range = operand_range
        self.times = times
        self.aggregate = -INF if maximum else INF
        self.consumed = 0  # operand values read
        self.start = 0  # first arrived sample with t - t0 >= lo
        self.end = 0  # first arrived sample with t - t0 > hi, or n
        self.samples = 0
        self.final: float | None = None

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        queue = self.input
        if self.final is not None:
            queue.clear()
            return
        times, lo, hi = self.times, self.lo, self.hi
        t0 = times[0]
        self.samples = n
        end = self.end
        while end < n and times[end] - t0 <= hi:
            end += 1
        self.end = end
        start = self.start
        while start < n and times[start] - t0 < lo:
            start += 1
        self.start = start
        j, aggregate, reduce = self.consumed, self.aggregate, max if self.maximum else min
        while queue:
            v = queue.popleft()
            if start <= j < end:
                aggregate = reduce(aggregate, v)
            j += 1
        self.consumed, self.aggregate = j, aggregate
        if (end < n or finished) and j >= end:
            self.final = aggregate

    def bounds(self) -> _Interval:
        if self.final is not None:
            return (self.final, self.final)
        known = max(self.consumed, self.start) < self.end  # arrived in-window, value pending
        more = known or self.end == self.samples  # the window can still gain values
        return _window_bounds(self.aggregate, self.operand_range, self.maximum, known, more)

    def provisional(self) -> float:
        return self.aggregate if self.final is None else self.final

class _UntilHead(_Head):
    """until_I (release if ``negate``) at sample 0.

    Terms j are folded in order once phi1(j) and phi2(j) are final:
    ``aggregate = max over folded j in the window of min(phi2(j), min phi1[0..j-1])``.
    """

    def __init__(
        self, left, right, lo: float, hi: float, negate: bool, right_range: _Interval, times: list[float]
    ) -> None:
        self.left, self.right = left.out, right.out
        self.lo, self.hi, self.negate = lo, hi, negate
        # Upper end of phi2's range in the (possibly negated) until.
        self.right_high = -right_range[0] if negate else right_range[1]
        self.times = times
        self.pending_left: deque[float] = deque()
        self.pending_right: deque[float] = deque()
        self.aggregate = -INF
        self.left_min = INF  # min phi1[0 .. folded-1]
        self.folded = 0
        self.end = 0
        self.final: float | None = None

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        if self.final is not None:
            self.left.clear()
            self.right.clear()
            return
        sign = -1.0 if self.negate else 1.0
        while self.left:
            self.pending_left.append(sign * self.left.popleft())
        while self.right:
            self.pending_right.append(sign * self.right.popleft())
        times, lo, hi = self.times, self.lo, self.hi
        t0 = times[0]
        end = self.end
        while end < n and times[end] - t0 <= hi:
            end += 1
        self.end = end
        j, aggregate, left_min = self.folded, self.aggregate, self.left_min
        while j < end and self.pending_left and self.pending_right:
            v1, v2 = self.pending_left.popleft(), self.pending_right.popleft()
            if times[j] - t0 >= lo:
                aggregate = max(aggregate, min(v2, left_min))
            left_min = min(left_min, v1)
            j += 1
        self.folded, self.aggregate, self.left_min = j, aggregate, left_min
        if (end < n or finished) and j >= end:
            self.final = sign * aggregate
            self.pending_left.clear()
            self.pending_right.clear()

    def bounds(self) -> _Interval:
        if self.final is not None:
            return (self.final, self.final)
        # Terms not folded yet are <= min(phi2's upper range, phi1's running min).
        lo, hi = self.aggregate, max(self.aggregate, min(self.right_high, self.left_min))
        return (-hi, -lo) if self.negate else (lo, hi)

    def provisional(self) -> float:
        if self.final is not None:
            return self.final
        return -self.aggregate if self.negate else self.aggregate

# -- heads over propositional operands: evaluated directly, sample or batch ---
#
# Their operand values are final with their own sample, so a head's state after
# sample k depends on the samples up to k alone: one sample costs a few float
# operations (``step``), and a batch a few numpy scans (``advance_lanes``, for L
# parallel monitors at once). Both give the floats of the general heads above
# fed by pointwise streams.

class _FlatNextHead(_Head):
    """next phi at sample 0 for propositional phi: phi at sample 1."""

    def __init__(self, operand: _PointwiseStream, operand_range: _Interval, times: list[float]) -> None:
        self.function = operand.function
        self.operand_range = operand_range
        self.times = times
        self.final: float | None = None

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        if self.final is None:
            if sample is None:
                self.final = -INF  # the trace has a single sample
            elif n == 2:
                self.final = self.function(sample)

    def bounds(self) -> _Interval:
        if self.final is not None:
            return (self.final, self.final)
        return (-INF, self.operand_range[1])  # the trace may still end after one sample

    def provisional(self) -> float:
        return -INF if self.final is None else self.final

    @staticmethod
    def advance_lanes(lanes: list, batch: "_Batch", inputs: list[np.ndarray]) -> "_HeadLanes":
        second = 1 - batch.before  # batch index of sample 1, which decides
        if second < batch.size:
            for lane, value in zip(lanes, inputs[0][second].tolist()):
                lane.final = value
        open_rows = (np.full(batch.shape, -INF), np.full(batch.shape, lanes[0].operand_range[1]),
                     np.full(batch.shape, -INF))
        return _settle(lanes, batch, open_rows, second)


class _FlatWindowHead(_Head):
    """always_I / eventually_I at sample 0 for a propositional operand: the
    running min/max of the operand over the window's samples so far, final at
    the first sample after the window (``t - t0 > hi``) or at the end."""

    def __init__(self, operand: _PointwiseStream, lo: float, hi: float, maximum: bool,
                 operand_range: _Interval, times: list[float]) -> None:
        self.function = operand.function
        self.lo, self.hi, self.maximum = lo, hi, maximum
        self.operand_range = operand_range
        self.times = times
        self.aggregate = -INF if maximum else INF
        self.final: float | None = None

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        if self.final is not None:
            return
        if sample is None:
            self.final = self.aggregate
            return
        times = self.times
        since = times[n - 1] - times[0]  # the window test's float64 difference
        if since > self.hi:
            self.final = self.aggregate
        elif since >= self.lo:
            v = self.function(sample)
            # builtin max/min keep the first extreme
            if (v > self.aggregate) if self.maximum else (v < self.aggregate):
                self.aggregate = v

    def bounds(self) -> _Interval:
        if self.final is not None:
            return (self.final, self.final)
        # Every value so far is in; the rest of the window may still bring any.
        return _window_bounds(self.aggregate, self.operand_range, self.maximum, known=False, more=True)

    def provisional(self) -> float:
        return self.aggregate if self.final is None else self.final

    def result(self) -> tuple[float, float, float]:
        # _window_bounds(known=False, more=True), inlined: the value is the aggregate, within its bounds
        aggregate = self.aggregate + 0.0
        low, high = self.operand_range
        if self.maximum:
            return aggregate, aggregate, max(aggregate, high) + 0.0
        return aggregate, min(aggregate, low) + 0.0, aggregate

    @staticmethod
    def advance_lanes(lanes: list, batch: "_Batch", inputs: list[np.ndarray]) -> "_HeadLanes":
        head = lanes[0]
        since, size, closes = batch.since_start, batch.size, batch.closing(head.hi)
        values = inputs[0][:closes]
        if head.lo > 0.0:  # since >= 0 always holds (t_k >= t_0)
            values = np.where((since[:closes] >= head.lo)[:, None], values, -INF if head.maximum else INF)
        extreme = np.maximum if head.maximum else np.minimum
        aggregate = extreme(extreme.accumulate(values, axis=0), _gather(lanes, "aggregate"))
        low, high = head.operand_range
        if head.maximum:
            rows = (aggregate, np.maximum(aggregate, high), aggregate)
        else:
            rows = (np.minimum(aggregate, low), aggregate, aggregate)
        if closes:
            for lane, value in zip(lanes, aggregate[-1].tolist()):
                lane.aggregate = value
        if closes < size:
            for lane in lanes:
                lane.final = lane.aggregate
        return _settle(lanes, batch, rows, closes)


class _FlatUntilHead(_Head):
    """phi1 until_I phi2 (release if ``negate``) at sample 0 for propositional
    operands: the running max over the window's samples j of
    min(phi2(j), min phi1[0..j-1]), final at the first sample after the window."""

    def __init__(self, left: _PointwiseStream, right: _PointwiseStream, lo: float, hi: float, negate: bool,
                 right_range: _Interval, times: list[float]) -> None:
        self.left, self.right = left.function, right.function
        self.lo, self.hi, self.negate = lo, hi, negate
        self.sign = -1.0 if negate else 1.0
        # Upper end of phi2's range in the (possibly negated) until.
        self.right_high = -right_range[0] if negate else right_range[1]
        self.times = times
        self.aggregate = -INF
        self.left_min = INF  # min phi1 over the samples so far
        self.final: float | None = None

    def step(self, n: int, sample: _Sample | None, finished: bool) -> None:
        if self.final is not None:
            return
        times = self.times
        since = times[n - 1] - times[0]
        if sample is None or since > self.hi:
            self.final = self.sign * self.aggregate
            return
        sign, left_min = self.sign, self.left_min
        v1, v2 = sign * self.left(sample), sign * self.right(sample)
        if since >= self.lo:
            term = left_min if left_min < v2 else v2
            if term > self.aggregate:
                self.aggregate = term
        if v1 < left_min:
            self.left_min = v1

    def bounds(self) -> _Interval:
        if self.final is not None:
            return (self.final, self.final)
        # Terms still to come are <= min(phi2's upper range, phi1's running min).
        aggregate = self.aggregate
        reach = min(self.right_high, self.left_min)
        high = reach if reach > aggregate else aggregate
        return (-high, -aggregate) if self.negate else (aggregate, high)

    def provisional(self) -> float:
        if self.final is not None:
            return self.final
        return -self.aggregate if self.negate else self.aggregate

    @staticmethod
    def advance_lanes(lanes: list, batch: "_Batch", inputs: list[np.ndarray]) -> "_HeadLanes":
        head = lanes[0]
        since, size, closes = batch.since_start, batch.size, batch.closing(head.hi)
        left, right = (x[:closes] for x in inputs)
        if head.negate:
            left, right = -left, -right
        before = _gather(lanes, "left_min")
        left_min = np.minimum(np.minimum.accumulate(left, axis=0), before)  # after sample j
        terms = np.minimum(right, np.concatenate([before[None], left_min[:-1]]))  # phi1 before j
        if head.lo > 0.0:
            terms = np.where((since[:closes] >= head.lo)[:, None], terms, -INF)
        aggregate = np.maximum(np.maximum.accumulate(terms, axis=0), _gather(lanes, "aggregate"))
        high = np.maximum(aggregate, np.minimum(head.right_high, left_min))
        rows = (-high, -aggregate, -aggregate) if head.negate else (aggregate, high, aggregate)
        if closes:
            for lane, value, minimum in zip(lanes, aggregate[-1].tolist(), left_min[-1].tolist()):
                lane.aggregate, lane.left_min = value, minimum
        if closes < size:
            for lane in lanes:
                lane.final = lane.sign * lane.aggregate
        return _settle(lanes, batch, rows, closes)


# -- batches: n samples of L parallel monitors at once --------------------------

class _Batch:
    """The samples of one batch for L lanes (parallel monitors of one formula
    over the same timestamps, e.g. one per obstacle)."""

    __slots__ = ("columns", "shape", "size", "before", "since_start")

    def __init__(self, columns: Mapping[str, np.ndarray], shape: tuple[int, int], before: int,
                 since_start: np.ndarray) -> None:
        self.columns = columns  # signal -> (b, L) values
        self.shape = shape  # (b, L)
        self.size = shape[0]
        self.before = before  # samples of the trace before this batch
        self.since_start = since_start  # (b,) t_k - t_0 [s] in float64, the window test's difference

    def closing(self, hi: float) -> int:
        """Batch index of the first sample more than ``hi`` seconds after sample 0
        (the end of a head's window), the batch size if none."""
        return _first(self.since_start > hi, self.size) if math.isfinite(hi) else self.size

    def head(self) -> "_Batch":
        """The batch's first sample alone."""
        return _Batch({name: values[:1] for name, values in self.columns.items()}, (1, self.shape[1]),
                      self.before, self.since_start[:1])


class _HeadLanes(NamedTuple):
    """A head node's results after each sample of a batch, (b, L) each, and the
    first batch index from which it is final (b: not final by the batch's end)."""

    lower: np.ndarray
    upper: np.ndarray
    provisional: np.ndarray
    final_at: int


def _gather(lanes: list, name: str) -> np.ndarray:
    return np.array([getattr(lane, name) for lane in lanes])


def _first(mask: np.ndarray, default: int) -> int:
    """Index of the first True of ``mask``, ``default`` if none."""
    index = int(mask.argmax())
    return index if mask[index] else default


def _final_lanes(lanes: list, batch: _Batch) -> _HeadLanes:
    final = np.broadcast_to(_gather(lanes, "final"), batch.shape)
    return _HeadLanes(final, final, final, 0)


def _settle(lanes: list, batch: _Batch, rows: tuple[np.ndarray, ...], final_at: int) -> _HeadLanes:
    """``rows`` (lower, upper, provisional) for the batch indices before
    ``final_at``, the lanes' final values from there on."""
    if final_at >= batch.size:
        return _HeadLanes(*rows, batch.size)
    final = _gather(lanes, "final")
    settled = []
    for row in rows:
        out = np.empty(batch.shape)
        out[:final_at] = row[:final_at]
        out[final_at:] = final
        settled.append(out)
    return _HeadLanes(*settled, final_at)


class _Plan:
    """What the monitors of one formula and normalisation share: the node
    graph as factories (children before parents), the compiled propositions,
    value ranges and which nodes a sample steps. Built once per formula and
    normalisation (:func:`_plan`): a run's scorer builds its monitors afresh,
    and the analysis costs more than a short run's samples."""

    def __init__(self, formula: Formula, scales: Mapping[Predicate, float | None]) -> None:
        self.formula, self.scales = formula, scales
        self.factories: list[Callable[[list, list[float]], object]] = []
        self.kinds: list[type] = []
        self.children: list[tuple[int, ...]] = []  # positions of each node's operands
        self._add(formula, head=True)
        # Without temporal nesting every stream is pointwise and batches are vectorised.
        self.vectorised = not any(issubclass(kind, _STREAMS_BY_SAMPLE) for kind in self.kinds)
        # A flat head evaluates its operands itself; their stream nodes serve batches only.
        direct = {position for kind, children in zip(self.kinds, self.children)
                  if issubclass(kind, _FLAT_HEADS) for position in children}
        self.stepped = tuple(position for position in range(len(self.kinds)) if position not in direct)
        self.signals = tuple(sorted(signals_of(formula)))
        self.boolean = tuple(sorted(boolean_signals_of(formula)))

    def instantiate(self, times: list[float]) -> list:
        """Fresh nodes for one monitor whose timestamps are ``times``."""
        made: list = []
        for factory in self.factories:
            made.append(factory(made, times))
        return made

    def _add(self, node: Formula, head: bool) -> int:
        kind, factory, operands = self._make(node, head)
        self.factories.append(factory)
        self.kinds.append(kind)
        self.children.append(tuple(operands))
        return len(self.factories) - 1

    def _make(self, node: Formula, head: bool) -> tuple[type, Callable, list[int]]:
        scales = self.scales
        if is_propositional(node):
            compiled = _Compiled(node, scales)
            kind = _PointwiseHead if head else _PointwiseStream
            return kind, lambda made, times: kind(compiled), []
        if isinstance(node, (Not, And, Or, Implies)):
            operands = [self._add(child, head) for child in node.children()]
            combination = _Combination.of(node)
            kind = _CombineHead if head else _CombineStream
            return kind, lambda made, times: kind(combination, [made[c] for c in operands]), operands
        # A head over propositional operands evaluates them itself (the _Flat* heads).
        flat = head and all(is_propositional(child) for child in node.children())
        if isinstance(node, Next):
            (child,) = operands = [self._add(node.operand, False)]
            if not head:
                return _NextStream, lambda made, times: _NextStream(made[child]), operands
            operand_range = _value_range(node.operand, scales)
            if flat:
                return _FlatNextHead, lambda made, times: _FlatNextHead(made[child], operand_range, times), operands
            return _NextHead, lambda made, times: _NextHead(made[child], operand_range), operands
        lo, hi = node.interval.lo, node.interval.hi  # type: ignore[attr-defined]
        if isinstance(node, (Always, Eventually)):
            (child,) = operands = [self._add(node.operand, False)]
            maximum = isinstance(node, Eventually)
            if not head:
                return _WindowStream, lambda made, times: _WindowStream(made[child], lo, hi, maximum, times), operands
            operand_range = _value_range(node.operand, scales)
            kind = _FlatWindowHead if flat else _WindowHead
            return kind, lambda made, times: kind(made[child], lo, hi, maximum, operand_range, times), operands
        if isinstance(node, (Until, Release)):
            left, right = operands = [self._add(node.left, False), self._add(node.right, False)]
            negate = isinstance(node, Release)
            if not head:
                return _UntilStream, lambda made, times: _UntilStream(
                    made[left], made[right], lo, hi, negate, times), operands
            right_range = _value_range(node.right, scales)
            kind = _FlatUntilHead if flat else _UntilHead
            return kind, lambda made, times: kind(made[left], made[right], lo, hi, negate, right_range, times), operands
        raise TypeError(f"not a formula node: {type(node).__name__}")


@functools.lru_cache(maxsize=256)
def _cached_plan(formula: Formula, normalization: tuple[tuple[str, object], ...]) -> _Plan:
    return _Plan(formula, check_normalization(formula, dict(normalization)))


def _plan(formula: Formula, normalization: Mapping[str, float] | None) -> _Plan:
    """The plan of ``formula`` under ``normalization``, cached; raises
    :class:`NormalizationError` for bad factors."""
    key = tuple((normalization or {}).items())
    try:
        return _cached_plan(formula, key)
    except TypeError:  # an unhashable factor: check_normalization names it
        return _Plan(formula, check_normalization(formula, normalization))


class BatchResult(NamedTuple):
    """Robustness after each sample of a batch: ``value`` and the interval
    [``lower``, ``upper``] of the final value, one row per sample (arrays of
    equal shape; see :class:`OnlineResult`)."""

    value: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


VECTOR_MIN_SAMPLES = 8
"""Batches shorter than this go sample by sample: below it numpy's fixed cost
per call (about 1 us, some 10-30 calls per requirement and batch) exceeds the
per-sample path's cost (``bench/stl_bench.py``)."""

_STREAMS_BY_SAMPLE = (_CombineStream, _NextStream, _WindowStream, _UntilStream)
_FLAT_HEADS = (_FlatNextHead, _FlatWindowHead, _FlatUntilHead)


class OnlineMonitor:
    """Streaming robustness of one formula over one trace.

    ``normalization`` maps signal names to their factor nu (Table 2), as for
    :func:`offline.robustness`. Raises :class:`NormalizationError` at
    construction for bad factors.

    Samples come one at a time (:meth:`update`) or in batches
    (:meth:`update_batch`, :func:`update_batch` for parallel monitors), in
    any mix: the results are the same floats, zeros canonical (+0.0; see
    the module docstring).
    """

    def __init__(self, formula: Formula, normalization: Mapping[str, float] | None = None) -> None:
        plan = _plan(formula, normalization)
        self.formula = formula
        self._plan = plan
        self._times: list[float] = []
        self._nodes = tuple(plan.instantiate(self._times))
        self._root = self._nodes[-1]
        self._stepped = tuple(self._nodes[position] for position in plan.stepped)
        self._signals, self._boolean = plan.signals, plan.boolean
        self._finished = False

    @property
    def samples(self) -> int:
        """Number of samples received."""
        return len(self._times)

    def update(self, t: float, values: Mapping[str, float]) -> OnlineResult:
        """Add the sample at time ``t`` [s] with the signal values ``values``.

        ``values`` must hold every signal the formula reads (extra keys are
        ignored). Raises :class:`TraceError` if ``t`` is not finite or not
        after the previous timestamp, :class:`SignalError` for a missing or
        invalid value, :class:`MonitorError` after :meth:`finish`. A rejected
        sample leaves the monitor unchanged.
        """
        if self._finished:
            raise MonitorError("update() after finish(): the trace has ended")
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise TraceError(f"timestamp must be a number, got {t!r}") from None
        if not math.isfinite(t):
            raise TraceError(f"timestamp must be finite, got {t!r}")
        times = self._times
        if times and t <= times[-1]:
            raise TraceError(
                f"timestamp {t!r} is not after the previous timestamp {times[-1]!r}; "
                "timestamps must strictly increase"
            )
        return _result(self._step(t, self._read(t, values)))

    def update_batch(self, times: ArrayLike, values: Mapping[str, ArrayLike]) -> BatchResult:
        """Add n samples at once: ``times`` [s] (n,), ``values`` maps every signal
        the formula reads to an (n,) array. Returns the n results of :meth:`update`
        called sample by sample, as (n,) arrays, bit for bit. The same checks
        and errors as :meth:`update` (naming the sample); a rejected batch
        leaves the monitor unchanged."""
        columns = {}
        for name in self._signals:
            if name in values:
                column = np.asarray(values[name], dtype=np.float64)
                if column.ndim != 1:
                    raise SignalError(f"signal {name!r} has shape {column.shape}; expected (n,)")
                columns[name] = column[:, None]
        value, lower, upper = update_batch([self], times, columns)
        return BatchResult(value[:, 0], lower[:, 0], upper[:, 0])

    def _step(self, t: float, sample: Mapping[str, float]) -> tuple[float, float, float]:
        """:meth:`update` for a checked sample: (value, lower, upper)."""
        times = self._times
        times.append(t)
        root = self._root
        if root.final is None:
            n = len(times)
            for node in self._stepped:
                node.step(n, sample, False)
        final = root.final
        if final is not None:
            final += 0.0
            return final, final, final
        return root.result()

    def finish(self) -> float:
        """End the trace; returns rho(0), equal to the offline ``rho0``."""
        if not self._times:
            raise TraceError("no samples: call update() at least once before finish()")
        if not self._finished:
            self._finished = True
            if self._root.final is None:
                for node in self._stepped:
                    node.step(len(self._times), None, True)
        return self._root.final + 0.0

    def _read(self, t: float, values: Mapping[str, float]) -> dict[str, float]:
        try:  # a valid sample passes here; the loop below names what is wrong
            sample = {name: float(values[name]) for name in self._signals}
            if all(map(math.isfinite, sample.values())) and (
                    not self._boolean or all(sample[name] in (1.0, -1.0) for name in self._boolean)):
                return sample
        except (KeyError, TypeError, ValueError):
            pass
        sample = {}
        for name in self._signals:
            try:
                raw = values[name]
            except KeyError:
                raise SignalError(
                    f"sample at t={t!r} has no value for signal {name!r}; "
                    f"the formula reads: {', '.join(self._signals)}"
                ) from None
            try:
                value = float(raw)
            except (TypeError, ValueError):
                raise SignalError(f"signal {name!r} at t={t!r} is not a number: {raw!r}") from None
            if not math.isfinite(value):
                raise SignalError(f"signal {name!r} at t={t!r} is {value!r}; values must be finite")
            sample[name] = value
        for name in self._boolean:
            if sample[name] != 1.0 and sample[name] != -1.0:
                raise SignalError(
                    f"Boolean signal {name!r} at t={t!r} is {sample[name]!r}; "
                    "Boolean samples must be +1 (true) or -1 (false)"
                )
        return sample


def update_batch(monitors: Sequence[OnlineMonitor], times: ArrayLike, values: Mapping[str, ArrayLike]) -> BatchResult:
    """Add n samples to L monitors of one formula that have seen the same
    timestamps (lanes: e.g. one monitor per obstacle) at once.

    ``times`` [s] (n,) strictly increasing after the monitors' last sample;
    ``values`` maps every signal the formula reads to an (n, L) array, column
    l for ``monitors[l]``. Returns (n, L) arrays, bit for bit the results of
    :meth:`OnlineMonitor.update` called sample by sample on each monitor.
    Raises :class:`TraceError`, :class:`SignalError` (naming the sample) or
    :class:`MonitorError`; a rejected batch leaves every monitor unchanged.

    A formula without a temporal operator inside another one's operand (the
    paper's three, any ``always``/``eventually``/``until`` over propositions,
    and Boolean combinations of those) is evaluated over the whole batch and
    all lanes with numpy; a nested formula, or a batch shorter than
    :data:`VECTOR_MIN_SAMPLES`, sample by sample.
    """
    if not monitors:
        raise MonitorError("update_batch() needs at least one monitor")
    first = monitors[0]
    for monitor in monitors:
        if monitor._finished:
            raise MonitorError("update_batch() after finish(): the trace has ended")
        if monitor._plan is not first._plan and (monitor.formula != first.formula
                                                 or monitor._plan.scales != first._plan.scales):
            raise MonitorError("parallel monitors must monitor the same formula with the same normalisation")
        if monitor.samples != first.samples or (monitor._times and monitor._times[-1] != first._times[-1]):
            raise MonitorError("parallel monitors must have received the same timestamps")
    stamps = batch_times(times, first._times[-1] if first._times else None)
    columns = _batch_columns(first, values, stamps, len(monitors))
    if _vectorise(first, len(stamps)):
        _check_values(first, columns, stamps)
        return _advance_vectorised(monitors, stamps, columns)
    # sample by sample: each sample checked as update() checks it, all before any is added
    samples = _samples(first, columns, len(stamps), len(monitors))
    rows = [[first._read(t, sample) for sample in lanes] for t, lanes in zip(stamps, samples)]
    return _advance_rows(monitors, stamps, rows)


def _batch_columns(monitor: OnlineMonitor, values: Mapping[str, ArrayLike], times: list[float],
                   lanes: int) -> dict[str, np.ndarray]:
    """The (n, L) float64 columns of the signals ``monitor`` reads (values not checked)."""
    columns = {}
    for name in monitor._signals:
        if name not in values:
            raise SignalError(f"the batch has no values for signal {name!r}; "
                              f"the formula reads: {', '.join(monitor._signals)}")
        try:
            column = np.asarray(values[name], dtype=np.float64)
        except (TypeError, ValueError):
            raise SignalError(f"signal {name!r} of the batch is not numeric") from None
        if column.shape != (len(times), lanes):
            raise SignalError(f"signal {name!r} has shape {column.shape}; expected {(len(times), lanes)}")
        columns[name] = column
    return columns


def _check_values(monitor: OnlineMonitor, columns: Mapping[str, np.ndarray], times: list[float]) -> None:
    """Every value finite, every Boolean one +1 or -1, as :meth:`OnlineMonitor.update` requires."""
    for name, column in columns.items():
        boolean = name in monitor._boolean
        bad = (column != 1.0) & (column != -1.0) if boolean else ~np.isfinite(column)
        if bad.any():
            k, lane = (int(i) for i in np.argwhere(bad)[0])
            rule = "Boolean samples must be +1 (true) or -1 (false)" if boolean else "values must be finite"
            raise SignalError(f"signal {name!r} at t={times[k]!r} (sample {k} of the batch, lane {lane}) "
                              f"is {float(column[k, lane])!r}; {rule}")


def advance_lanes(monitors: Sequence[OnlineMonitor], times: list[float], columns: Mapping[str, np.ndarray]
                  ) -> BatchResult:
    """:func:`update_batch` without its checks, for a caller whose input is valid
    by construction (the run scorer's signals): ``times`` floats after the
    monitors' last, ``columns`` (n, L) float64 arrays of finite values (Boolean
    ones +1/-1) for every signal the formula reads."""
    if _vectorise(monitors[0], len(times)):
        return _advance_vectorised(monitors, times, columns)
    return _advance_rows(monitors, times, _samples(monitors[0], columns, len(times), len(monitors)))


def _vectorise(monitor: OnlineMonitor, size: int) -> bool:
    return monitor._plan.vectorised and size >= VECTOR_MIN_SAMPLES


def _advance_vectorised(monitors: Sequence[OnlineMonitor], times: list[float], columns: Mapping[str, np.ndarray]
                        ) -> BatchResult:
    first = monitors[0]
    size, lanes = len(times), len(monitors)
    before = first.samples
    for monitor in monitors:
        monitor._times.extend(times)
    if first._root.final is not None:
        final = np.broadcast_to(_gather([m._root for m in monitors], "final") + 0.0, (size, lanes))
        return BatchResult(final.copy(), final.copy(), final.copy())
    batch = _Batch(columns, (size, lanes), before, np.array(times) - first._times[0])
    results: list = []
    for position, node in enumerate(first._nodes):
        parallel = [node] if lanes == 1 else [monitor._nodes[position] for monitor in monitors]
        if getattr(node, "final", None) is not None:  # a head decided before this batch
            results.append(_final_lanes(parallel, batch))
            continue
        results.append(node.advance_lanes(parallel, batch, [results[c] for c in first._plan.children[position]]))
    root = results[-1]
    # A head over propositional operands keeps its provisional value within its bounds.
    return BatchResult(root.provisional + 0.0, root.lower + 0.0, root.upper + 0.0)


def _samples(monitor: OnlineMonitor, columns: Mapping[str, np.ndarray], size: int, lanes: int
             ) -> list[list[dict[str, float]]]:
    """Per sample, per lane: the values of the signals ``monitor`` reads."""
    names = monitor._signals
    if not names:
        return [[{} for _ in range(lanes)] for _ in range(size)]
    per_signal = [columns[name].tolist() for name in names]  # per signal, per sample, per lane
    return [[dict(zip(names, values)) for values in zip(*sample)] for sample in zip(*per_signal)]


def _advance_rows(monitors: Sequence[OnlineMonitor], times: list[float], rows: list[list[dict[str, float]]]
                  ) -> BatchResult:
    results = [[monitor._step(t, sample) for monitor, sample in zip(monitors, lanes)]
               for t, lanes in zip(times, rows)]
    scored = np.array(results, dtype=np.float64)  # (n, L, 3)
    return BatchResult(scored[:, :, 0], scored[:, :, 1], scored[:, :, 2])
