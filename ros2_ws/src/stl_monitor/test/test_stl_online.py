"""Online monitor: hand-computed intervals, finality, exactness and errors."""

import math

import numpy as np
import pytest

from stl_monitor.core.formula import NormalizationError, SignalError, TraceError
from stl_monitor.core.offline import rho0
from stl_monitor.core.online import MonitorError, OnlineMonitor, OnlineResult
from stl_monitor.core.parser import parse

INF = math.inf
NU = {"x": 1.0, "y": 1.0, "d": 100.0}


def run(text, times, normalization=NU, **signals):
    """Results after each sample, and the finish() value."""
    monitor = OnlineMonitor(parse(text), normalization)
    names = list(signals)
    results = [
        tuple(monitor.update(t, {name: signals[name][k] for name in names}))
        for k, t in enumerate(times)
    ]
    return results, monitor.finish()


def test_always_interval_is_running_min_and_min_with_minus_one():
    results, final = run("always (d > 50)", [0, 1, 2, 3], d=[80.0, 60.0, 90.0, 40.0])
    assert results == [(0.3, -1.0, 0.3), (0.1, -1.0, 0.1), (0.1, -1.0, 0.1), (-0.1, -1.0, -0.1)]
    assert final == -0.1


def test_unnormalised_future_is_unbounded():
    results, final = run("always (d > 50)", [0, 1], normalization=None, d=[80.0, 60.0])
    assert results == [(30.0, -INF, 30.0), (10.0, -INF, 10.0)]
    assert final == 10.0


def test_eventually_interval():
    results, final = run("eventually (d > 50)", [0, 1], d=[40.0, 60.0])
    assert results == [(-0.1, -0.1, 1.0), (0.1, 0.1, 1.0)]
    assert final == 0.1


def test_bounded_always_is_final_once_a_sample_beyond_the_window_arrives():
    results, final = run("always[0, 2] (d > 50)", [0, 1, 2, 3, 4], d=[80.0, 60.0, 90.0, 40.0, 0.0])
    # t = 2 is inside the closed window; it closes with the sample at t = 3.
    assert results == [(0.3, -1.0, 0.3), (0.1, -1.0, 0.1), (0.1, -1.0, 0.1), (0.1, 0.1, 0.1), (0.1, 0.1, 0.1)]
    assert final == 0.1


def test_eventually_with_a_delayed_window_may_still_be_empty():
    results, final = run("eventually[1, 2] (d > 50)", [0, 1, 2, 3], d=[0.0, 60.0, 90.0, 0.0])
    # Before t = 1 the trace could end with an empty window: -inf.
    assert results == [(-INF, -INF, 1.0), (0.1, 0.1, 1.0), (0.4, 0.4, 1.0), (0.4, 0.4, 0.4)]
    assert final == 0.4


def test_until_interval():
    results, final = run("x > 0 until[0, 2] y > 0", [0, 1, 2, 3], x=[0.5, 0.2, -1.0, 0.0], y=[-0.5, 0.3, 0.9, 0.0])
    # after t=0: j=0 gives y0 = -0.5; later terms <= min(1, x0 = 0.5)
    # after t=1: j=1 gives min(0.3, 0.5) = 0.3; later terms <= min(x0, x1) = 0.2
    assert results[:2] == [(-0.5, -0.5, 0.5), (0.3, 0.3, 0.3)]
    assert results[3] == (0.3, 0.3, 0.3)
    assert final == 0.3


def test_release_interval_is_the_dual():
    results, _ = run("x > 0 release[0, 2] y > 0", [0, 1], x=[-0.5, -0.2], y=[0.5, -0.3])
    dual, _ = run("not ((not x > 0) until[0, 2] (not y > 0))", [0, 1], x=[-0.5, -0.2], y=[0.5, -0.3])
    assert results == dual == [(0.5, -0.5, 0.5), (-0.3, -0.3, -0.3)]


def test_next():
    results, final = run("next x > 0", [0, 1, 2], x=[0.5, -0.25, 0.75])
    assert results == [(-INF, -INF, 1.0), (-0.25, -0.25, -0.25), (-0.25, -0.25, -0.25)]
    assert final == -0.25
    _, alone = run("next x > 0", [0], x=[0.5])
    assert alone == -INF


def test_propositional_formula_is_final_at_the_first_sample():
    results, final = run("x > 0 -> y > 0", [0, 1], x=[0.5, -1.0], y=[-0.25, 0.0])
    assert results == [(-0.25, -0.25, -0.25)] * 2
    assert final == -0.25


def test_boolean_combination_of_temporal_operators():
    results, final = run("(always x > 0) and (eventually y > 0)", [0, 1], x=[0.5, 0.25], y=[-0.5, 0.75])
    # always: [-1, 0.5] then [-1, 0.25]; eventually: [-0.5, 1] then [0.75, 1]
    assert results == [(-0.5, -1.0, 0.5), (0.25, -1.0, 0.25)]
    assert final == 0.25
    negated, _ = run("not (always x > 0)", [0], x=[0.5])
    assert negated == [(-0.5, -0.5, 1.0)]


def test_nested_value_uses_the_final_prefix_of_the_operand():
    # eventually[0, 1] x > 0 at t_k is final once a sample later than t_k + 1 arrives.
    results, final = run("always (eventually[0, 1] x > 0)", [0, 0.5, 1.0, 1.5, 2.0], x=[-0.5, -0.25, 0.5, -1.0, -1.0])
    # t=0..1: nothing final; index 0 is pending in the window, so upper = 1 (its range).
    assert results[0] == (1.0, -1.0, 1.0)
    assert results[2] == (1.0, -1.0, 1.0)
    # t=1.5: ev(0) = max(x[0..2]) = 0.5 is final; value = its running min.
    assert results[3] == (0.5, -1.0, 0.5)
    # t=2.0: ev(0.5) = max(-0.25, 0.5, -1) = 0.5 is final too.
    assert results[4] == (0.5, -1.0, 0.5)
    assert final == rho0(parse("always (eventually[0, 1] x > 0)"), np.array([0, 0.5, 1.0, 1.5, 2.0]),
                         {"x": np.array([-0.5, -0.25, 0.5, -1.0, -1.0])}, NU) == -1.0


def test_result_fields():
    monitor = OnlineMonitor(parse("always x > 0"), NU)
    result = monitor.update(0.0, {"x": 0.5})
    assert isinstance(result, OnlineResult)
    assert (result.value, result.lower, result.upper) == (0.5, -1.0, 0.5)
    assert monitor.samples == 1


def test_finish_is_idempotent_and_update_after_finish_fails():
    monitor = OnlineMonitor(parse("eventually[0, 1] x > 0"), NU)
    monitor.update(0.0, {"x": -0.5})
    assert monitor.finish() == -0.5
    assert monitor.finish() == -0.5
    with pytest.raises(MonitorError, match="after finish"):
        monitor.update(1.0, {"x": 0.5})


@pytest.mark.parametrize(
    "text",
    [
        "always (x > 0 until[0, 5] y > 0)",
        "eventually (always[1, 3] x > 0)",
        "always (x > 0 release[0.5, 2] y > 0)",
        "always (next x > 0 or eventually[0.3, 0.6] y < 0)",
        "(always[0, 20] (eventually[0, 2] x > 0)) and (x > 0 until (always[0, 1] y > 0))",
        "always ((next x > 0) until[0, 4] (not (y > 0 release x < 0.5)))",
        # streams fed by streams that lag behind the samples
        "always (eventually[0, 0.5] (always[0, 2] x > 0))",
        "always ((eventually[0, 1] x > 0) until[0, 2] (always[0, 0.5] y > 0))",
        "eventually[0, 30] (next (always[0.2, 1] (x > 0 release[0, 0.3] (next y > 0))))",
        # windows narrower than some gaps between samples: empty now and then
        "always ((x > 0 until[0.2, 0.35] y > 0) or (y > 1 release[0.12, 0.14] x > 0))",
    ],
)
def test_finish_equals_offline_on_long_jittered_traces(text):
    rng = np.random.default_rng(len(text))
    n = 2000
    times = np.cumsum(rng.choice([0.01, 0.05, 0.1, 0.1, 0.4], n))
    x, y = rng.normal(size=n), rng.normal(size=n)
    formula = parse(text)
    monitor = OnlineMonitor(formula, NU)
    expected = rho0(formula, times, {"x": x, "y": y}, NU)
    for t, xv, yv in zip(times.tolist(), x.tolist(), y.tolist()):
        result = monitor.update(t, {"x": xv, "y": yv})
        assert result.lower <= expected <= result.upper
    assert monitor.finish() == expected


def test_until_with_every_window_empty_keeps_memory_bounded():
    # Samples 1 s apart, windows [0.3, 0.4] s after each: never a sample in them.
    monitor = OnlineMonitor(parse("always (x > 0 until[0.3, 0.4] y > 0)"), NU)
    (until,) = [node for node in monitor._nodes if type(node).__name__ == "_UntilStream"]
    for k in range(5000):
        monitor.update(float(k), {"x": 0.5, "y": 0.5})
        held = len(until.before_input) + len(until.window_left) + len(until.window_right) \
            + len(until.before_min) + len(until.maps.front) + len(until.maps.back)
        assert held <= 4, (k, held)
    assert monitor.finish() == -math.inf  # until over an empty window (scoring clips it)


# -- errors ------------------------------------------------------------------------

def test_out_of_order_and_duplicate_timestamps_name_both_times():
    monitor = OnlineMonitor(parse("always x > 0"), NU)
    monitor.update(1.5, {"x": 1.0})
    with pytest.raises(TraceError, match=r"timestamp 1\.0 is not after the previous timestamp 1\.5"):
        monitor.update(1.0, {"x": 1.0})
    with pytest.raises(TraceError, match=r"timestamp 1\.5 is not after the previous timestamp 1\.5"):
        monitor.update(1.5, {"x": 1.0})


@pytest.mark.parametrize(
    "t, values, error, fragment",
    [
        (1.0, {"x": 1.0}, SignalError, r"no value for signal 'B'; the formula reads: B, x"),
        (1.0, {"B": 1.0}, SignalError, "no value for signal 'x'"),
        (1.0, {"x": math.nan, "B": 1.0}, SignalError, r"'x' at t=1\.0 is nan; values must be finite"),
        (1.0, {"x": "a", "B": 1.0}, SignalError, "'x' at t=1.0 is not a number"),
        (1.0, {"x": 1.0, "B": 0.5}, SignalError, r"Boolean signal 'B' at t=1\.0 is 0\.5"),
        (math.inf, {"x": 1.0, "B": 1.0}, TraceError, "must be finite"),
        ("soon", {"x": 1.0, "B": 1.0}, TraceError, "must be a number"),
    ],
)
def test_bad_samples_are_rejected_and_leave_the_monitor_unchanged(t, values, error, fragment):
    formula = parse("always (B -> x > 0)")
    monitor = OnlineMonitor(formula, {"x": 1.0})
    monitor.update(0.0, {"x": 0.5, "B": 1.0})
    with pytest.raises(error, match=fragment):
        monitor.update(t, values)
    assert monitor.samples == 1
    monitor.update(2.0, {"x": 0.25, "B": 1.0})
    assert monitor.finish() == rho0(formula, np.array([0.0, 2.0]), {"x": [0.5, 0.25], "B": [1.0, 1.0]}, {"x": 1.0})


def test_finish_without_samples():
    with pytest.raises(TraceError, match="no samples"):
        OnlineMonitor(parse("always x > 0")).finish()


def test_bad_normalisation_is_rejected_at_construction():
    with pytest.raises(NormalizationError, match="mixes"):
        OnlineMonitor(parse("x - y <= 0"), {"x": 1.0})
