"""BC-MPC in the loop with the simulator and the monitor, swept over Case 1 (direct backend).

The system under test must be safe for most encounters and, like the
paper's, show discrete decision boundaries: a robustness step between two
encounters one degree apart.
"""
from __future__ import annotations

import pytest

from stl_monitor.core.requirements import requirements_from_spec
from test_manager.orchestration.direct import simulate
from vessel_sim.core import SCENARIOS

pytestmark = pytest.mark.slow

REQUIREMENTS = requirements_from_spec(["safety", "mission", "colreg"])


def robustness(theta: float) -> dict[str, float]:
    result = simulate("case1_radial", SCENARIOS["case1_radial"].with_defaults({"theta": theta}),
                      REQUIREMENTS)
    assert result.valid, result.reason
    return dict(result.robustness)


def test_case1_sweep_is_mostly_safe_and_has_a_sharp_decision_boundary():
    thetas = [float(t) for t in range(-160, 161, 20)]
    sweep = {t: robustness(t) for t in thetas}
    safe = [t for t in thetas if sweep[t]["safety"] > 0]
    assert len(safe) >= 0.8 * len(thetas), sweep

    # Bisect the largest mission step of the coarse sweep down to 1 degree.
    a, b = max(zip(thetas, thetas[1:]),
               key=lambda ab: abs(sweep[ab[1]]["mission"] - sweep[ab[0]]["mission"]))
    values = {a: sweep[a]["mission"], b: sweep[b]["mission"]}
    while b - a > 1.0:
        m = float(round((a + b) / 2))
        values[m] = robustness(m)["mission"]
        if abs(values[m] - values[a]) < abs(values[m] - values[b]):
            a = m
        else:
            b = m
    step = values[b] - values[a]
    print(f"decision boundary between theta = {a:g} and {b:g} deg: mission robustness "
          f"{values[a]:.3f} -> {values[b]:.3f}")
    assert abs(step) > 0.1, (a, b, values)
