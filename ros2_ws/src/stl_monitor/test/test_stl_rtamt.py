"""The offline and online evaluators against RTAMT, the field's STL monitoring
library (Nickovic & Yamaguchi), on random formulas of the fragment both
define alike.

The fragment: linear predicates over two signals (unnormalised, as RTAMT
has no normalisation), not/and/or/implies, and always, eventually and until
with intervals in seconds, bounded or not, on uniformly sampled traces of at
least two samples (RTAMT's discrete-time specification needs a sampling
period). Left out: ``next`` (at the last sample RTAMT gives +inf where this
monitor gives -inf, docs/requirements.md) and ``release``, which RTAMT's
discrete-time syntax has no bounded form of.
"""

import re

import numpy as np
import pytest
import rtamt

from stl_monitor.core.offline import robustness
from stl_monitor.core.online import OnlineMonitor
from stl_monitor.core.parser import parse

PERIOD = 0.5  # [s]
VALUES = (-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 3.0)  # tie-prone on purpose


def random_formula(rng: np.random.Generator, depth: int) -> str:
    """Formula text in this monitor's syntax."""
    if depth == 0:
        return f"({rng.choice(['x', 'y'])} {rng.choice(['>', '>=', '<', '<='])} {rng.choice([-1.0, 0.0, 0.5])})"
    kind = rng.choice(["not", "and", "or", "->", "always", "eventually", "until"])
    if kind == "not":
        return f"(not {random_formula(rng, depth - 1)})"
    if kind in ("and", "or", "->"):
        return f"({random_formula(rng, depth - 1)} {kind} {random_formula(rng, depth - 1)})"
    lo = float(rng.choice([0.0, 0.5, 1.0]))
    window = "" if rng.random() < 0.25 else f"[{lo}, {lo + float(rng.choice([0.0, 0.5, 1.0, 2.0]))}]"
    if kind == "until":
        return f"({random_formula(rng, depth - 1)} until{window} {random_formula(rng, depth - 1)})"
    return f"({kind}{window} {random_formula(rng, depth - 1)})"


def rtamt_robustness(text: str, times: list[float], signals: dict[str, list[float]]) -> list[float]:
    spec = rtamt.StlDiscreteTimeSpecification()
    for name in signals:
        spec.declare_var(name, "float")
    spec.set_sampling_period(int(PERIOD * 1000), "ms", 0.1)
    spec.unit = "s"
    spec.spec = re.sub(r"\[([0-9.]+), ([0-9.]+)\]", r"[\1:\2]", text.replace("->", "implies"))
    spec.parse()
    return [value for _, value in spec.evaluate({"time": times, **signals})]


@pytest.mark.parametrize("seed", range(4))
def test_offline_and_online_equal_rtamt_at_every_sample(seed):
    rng = np.random.default_rng(seed)
    for _ in range(40):
        text = random_formula(rng, int(rng.integers(1, 4)))
        n = int(rng.integers(2, 14))
        times = [PERIOD * k for k in range(n)]
        signals = {name: [float(v) for v in rng.choice(VALUES, n)] for name in ("x", "y")}
        expected = rtamt_robustness(text, times, signals)
        formula = parse(text)
        columns = {name: np.array(values) for name, values in signals.items()}
        assert robustness(formula, np.array(times), columns).tolist() == expected, text
        one_by_one, batched = OnlineMonitor(formula), OnlineMonitor(formula)
        for k, t in enumerate(times):
            one_by_one.update(t, {name: values[k] for name, values in signals.items()})
        cut = int(rng.integers(1, n))
        for part in (slice(0, cut), slice(cut, n)):
            batched.update_batch(times[part], {name: column[part] for name, column in columns.items()})
        assert one_by_one.finish() == batched.finish() == expected[0], text
