"""What a Verified may claim: the δ-derived multiplier and the surrogate check (no simulator)."""
import dataclasses
import math

import numpy as np
import pytest
from scipy import stats

from test_manager.search import certificate
from test_manager.search.case import CaseDefinition, ParameterRange
from test_manager.search.claims import (CalibratedScale, CoverResolution, FittedScale,
                                        StatedDelta, ValidationGate)
from test_manager.search.gp import GaussianProcess
from test_manager.search.verifier import (REFIT_ALWAYS, REFIT_GROWTH, GPSettings, Verdict,
                                        Verifier)

# 81 points, 4 deg apart, length scale 20 deg.
CASE = CaseDefinition("c", "case1_radial", (ParameterRange("theta", -160, 160, 4, 20, "deg"),),
                      {}, ("safety",))
DIP = 48.0  # the one point whose robustness the smooth model cannot expect
# The default campaign's Case-1 grid: 321 points 1 deg apart, length scale 10 deg.
DEFAULT_CASE1 = CaseDefinition("case1", "case1_radial",
                               (ParameterRange("theta", -160, 160, 1, 10, "deg"),), {}, ("safety",))
GATED = GPSettings(checks=(ValidationGate(),))
CALIBRATED = GPSettings(confidence=StatedDelta(0.01), scale=CalibratedScale())
# The default campaign's claim: δ = 0.01, a calibrated scale, the resolution covered.
COVERED = dataclasses.replace(CALIBRATED, checks=(CoverResolution(),))


def landscape(theta: float) -> float:
    """0.8 everywhere but at DIP: 0.3, still positive (nothing to falsify)."""
    return 0.3 if theta == DIP else 0.8


@pytest.mark.parametrize("delta, n_points, expected", [
    (0.05, 10_000, 4.42),   # ../shared/REFERENCE.md, "Batch acquisition and certificates"
    (0.01, 100_000, 5.20),
    (0.01, 321, 4.004),     # the default campaign's Case-1 grid
    (0.01, 2501, 4.465),    # Case 2
    (0.5, 1, 0.0),
])
def test_the_multiplier_is_the_union_bound_over_the_grid(delta, n_points, expected):
    c = certificate.confidence_multiplier(delta, n_points)
    assert c == pytest.approx(expected, abs=5e-3)
    # The union bound |P|·Φ(−c) gives back δ.
    assert n_points * stats.norm.sf(c) == pytest.approx(delta, rel=1e-9)
    assert certificate.union_bound_delta(c, n_points) == pytest.approx(delta, rel=1e-9)


def test_table_4s_n_conf_of_3_is_no_guarantee_on_a_large_grid():
    assert certificate.union_bound_delta(3.0, 321) == pytest.approx(321 * stats.norm.sf(3.0))
    assert certificate.union_bound_delta(3.0, 2501) == 1.0  # capped: it bounds nothing


@pytest.mark.parametrize("delta", [0.0, 1.0, -0.1, math.nan])
def test_a_delta_outside_0_1_is_refused(delta):
    with pytest.raises(ValueError, match="delta"):
        certificate.confidence_multiplier(delta, 100)


def observe_everywhere_but_once(gate: bool) -> Verifier:
    """The LHS seed, then DIP, then every other grid point 8 deg apart, until a verdict."""
    verifier = Verifier(CASE, "safety", budget=100, seed=0,
                        settings=GATED if gate else GPSettings())
    seed = verifier.ask()
    verifier.tell(seed, landscape(seed["theta"]))
    for theta in [DIP, *(t for t in range(-160, 161, 8) if t != DIP)]:
        point = {"theta": float(theta)}
        if verifier.verdict is not Verdict.RUNNING:
            break
        if point != seed:
            verifier.tell(point, landscape(theta))
    return verifier


def test_the_gate_refuses_a_verified_when_an_observation_falls_far_outside_its_band():
    ungated = observe_everywhere_but_once(gate=False).state
    assert ungated.verdict is Verdict.VERIFIED and ungated.gate == ()
    gated = observe_everywhere_but_once(gate=True).state
    # The same observations: the eq. 20 test passes, the surrogate check does not.
    assert gated.verdict is Verdict.RUNNING and gated.n_obs > ungated.n_obs
    first = gated.gate[0]
    assert first.n_obs == ungated.n_obs  # it withheld exactly the Verified the ungated one gave
    check = first.check
    assert not check.passed
    assert check.worst == 1  # the DIP, the second observation
    assert check.loo_max > check.max_limit == pytest.approx(
        stats.norm.isf(certificate.OUTLIER_LEVEL / (2 * check.n)))
    assert any("std from its prediction" in reason for reason in check.reasons)
    # Its response: shorter length scales, and the search goes on.
    assert first.before == (20.0,) and first.after == pytest.approx((20.0 * certificate.SHORTEN,))
    assert "shortened the length scales (20) -> (14)" in first.action
    assert gated.length_scales == pytest.approx(gated.gate[-1].after)


def test_pending_runs_change_nothing_the_gate_sees():
    """With several workers the gate judges the completed observations exactly as with
    one: its check, its shortening and the Verified test ignore pending runs, and the
    pending-conditioned std is rebuilt under the shortened length scales."""
    alone = observe_everywhere_but_once(gate=True)
    busy = Verifier(CASE, "safety", budget=100, seed=0, settings=GATED)
    shortened_with_pending = False
    for observation in alone.state.observations:
        while len(busy.pending) < 2:  # two runs in flight whenever one is told
            busy.ask()
        events = len(busy.state.gate)
        busy.tell(observation.point, observation.robustness)
        shortened_with_pending |= len(busy.state.gate) > events and bool(busy.pending)
    assert shortened_with_pending  # the gate fired while runs were pending
    ours, theirs = busy.state, alone.state
    assert ours.gate == theirs.gate and ours.length_scales == theirs.length_scales
    assert (ours.verdict, ours.min_lcb) == (theirs.verdict, theirs.min_lcb)
    assert ours.mean == pytest.approx(theirs.mean, abs=1e-12)
    assert ours.std == pytest.approx(theirs.std, abs=1e-12)
    busy.propose()
    pending = [[p["theta"]] for p in busy.pending]
    points, values = busy.observed()
    fresh = GaussianProcess(ours.length_scales).fit([*points.tolist(), *pending],
                                                    [*values, *[0.0] * len(pending)])
    assert busy._posterior.pending_std == pytest.approx(fresh.posterior(CASE.grid)[1], abs=1e-9)


def test_the_gate_lets_a_model_that_holds_verify():
    verifier = Verifier(CASE, "safety", budget=100, seed=0, settings=GATED)
    while verifier.verdict is Verdict.RUNNING:
        point = verifier.ask()
        verifier.tell(point, 0.6 + 0.1 * math.sin(point["theta"] / 40.0))
    state = verifier.state
    assert state.verdict is Verdict.VERIFIED and state.gate == ()
    assert state.validation is not None and state.validation.passed
    assert state.validation.n == state.n_obs


def test_the_limits_are_three_standard_errors_and_a_bonferroni_band():
    assert certificate.std_limit(51) == pytest.approx(1 + 3 / math.sqrt(100))
    assert certificate.outlier_limit(50) == pytest.approx(stats.norm.isf(0.01 / 100))


def test_fitted_hyperparameters_are_refitted_on_10_percent_growth_after_50_observations():
    case = CaseDefinition("c", "case1_radial", (ParameterRange("theta", -160, 160, 2, 10, "deg"),),
                          {}, ("safety",))
    verifier = Verifier(case, "safety", budget=100, seed=0,
                        settings=GPSettings(scale=FittedScale()))
    thetas = [float(t) for t in range(-160, 161, 4)][:60]
    values = [0.05 + 0.03 * math.sin(t / 7.0) for t in thetas]  # too close to 0 to verify
    for theta, value in zip(thetas, values):
        verifier.tell({"theta": theta}, value)
    assert verifier.verdict is Verdict.RUNNING and verifier.n_obs == 60
    last_fit = math.ceil(REFIT_GROWTH * REFIT_ALWAYS)  # 55: the fit the posterior is under
    model = GaussianProcess(case.length_scales, fit_hyperparameters=True)
    model.fit([[t] for t in thetas[:last_fit]], values[:last_fit])
    expected = model.grid_posterior(case.grid)
    expected.extend([[t] for t in thetas[last_fit:]], values[last_fit:])
    state = verifier.state
    assert state.mean == pytest.approx(expected.mean, abs=1e-9)
    assert state.std == pytest.approx(expected.std, abs=1e-9)


def test_the_simulation_floor_counts_disjoint_failure_boxes():
    case = DEFAULT_CASE1
    assert certificate.box_points(case, certificate.RESOLUTION_RATIO) == (15,)  # 15 deg at step 1
    assert certificate.simulation_floor(case, certificate.RESOLUTION_RATIO) == 21  # 321 // 15
    assert certificate.simulation_floor(case, certificate.CALIBRATED_RESOLUTION_RATIO) == 10  # 321 // 31
    # The boxes centred 15 points apart are disjoint failure regions that a search with
    # fewer simulations than the floor cannot all sample.
    centres = [case.index_of({"theta": -160.0 + 7 + 15 * k}) for k in range(21)]
    boxes = [np.abs(case.grid[:, 0] - case.grid[c, 0]) <= 7.5 for c in centres]
    assert all(b.sum() == 15 for b in boxes) and np.sum(boxes, axis=0).max() == 1
    case2 = dataclasses.replace(case, parameters=(
        dataclasses.replace(case.parameters[0], low=-60, high=60, step=2, length_scale=6),
        dataclasses.replace(case.parameters[0], name="obstacle_speed", low=0, high=20,
                            step=0.5, length_scale=2, unit="m/s")))
    assert certificate.box_points(case2, certificate.RESOLUTION_RATIO) == (5, 7)
    assert certificate.simulation_floor(case2, certificate.RESOLUTION_RATIO) == 12 * 5  # 61 // 5, 41 // 7


def test_a_box_without_an_observation_is_uncovered_and_its_points_named():
    observed = np.zeros(DEFAULT_CASE1.n_points, dtype=bool)
    observed[7::15] = True  # one point in each of the 21 disjoint boxes, 15 apart
    gaps = certificate.uncovered(observed, DEFAULT_CASE1, certificate.RESOLUTION_RATIO)
    # The last 13 points (148 … 160 deg) hold the box around 160 deg clipped to the grid.
    assert set(DEFAULT_CASE1.grid[gaps, 0]) == set(np.arange(148.0, 161.0))
    observed[-1] = True
    gaps = certificate.uncovered(observed, DEFAULT_CASE1, certificate.RESOLUTION_RATIO)
    assert not gaps.any()
    observed[7 + 15 * 10] = False  # theta = -3: the box -10 … 4 and its neighbours open
    gaps = certificate.uncovered(observed, DEFAULT_CASE1, certificate.RESOLUTION_RATIO)
    assert gaps.any()
    theta = DEFAULT_CASE1.grid[gaps, 0]
    assert (theta.min(), theta.max()) == (-17.0, 11.0)  # between the observations at -18, 12


def _flat(verifier: Verifier) -> Verifier:
    """Run ``verifier`` on a landscape 0.6 everywhere to its verdict."""
    while verifier.verdict is Verdict.RUNNING and (point := verifier.ask()) is not None:
        verifier.tell(point, 0.6)
    return verifier


def _open_boxes(verifier: Verifier) -> bool:
    """Whether some box of the resolution holds none of ``verifier``'s observations."""
    observed = np.zeros(DEFAULT_CASE1.n_points, dtype=bool)
    observed[[o.index for o in verifier.state.observations]] = True
    return bool(certificate.uncovered(observed, DEFAULT_CASE1, certificate.RESOLUTION_RATIO).any())


def test_a_covered_verified_waits_until_every_box_of_its_resolution_holds_a_run():
    plain = _flat(Verifier(DEFAULT_CASE1, "safety", budget=300, seed=1, settings=CALIBRATED))
    covered = _flat(Verifier(DEFAULT_CASE1, "safety", budget=300, seed=1, settings=COVERED))
    assert plain.verdict is covered.verdict is Verdict.VERIFIED
    assert _open_boxes(plain)  # the calibrated search alone leaves a box unsampled
    assert not _open_boxes(covered)
    assert covered.n_obs >= certificate.simulation_floor(DEFAULT_CASE1, certificate.RESOLUTION_RATIO)
    assert "every box 1.5 length scales wide holds an observation" in covered.state.detail


def test_excluded_points_count_as_covered_so_a_search_never_stalls_on_them():
    verifier = Verifier(DEFAULT_CASE1, "safety", budget=321, seed=1, settings=COVERED)
    for theta in range(40, 60):  # a box's worth and more that can never be simulated
        verifier.exclude({"theta": float(theta)}, "invalid")
    assert _flat(verifier).verdict is Verdict.VERIFIED


def test_a_grid_narrower_than_the_resolution_is_one_box_that_needs_a_run():
    narrow = CaseDefinition("n", "case1_radial", (ParameterRange("theta", 0, 10, 1, 10, "deg"),),
                            {}, ("safety",))  # 11 points, a 15-deg box would not fit
    assert certificate.box_points(narrow, certificate.RESOLUTION_RATIO) == (11,)
    assert certificate.simulation_floor(narrow, certificate.RESOLUTION_RATIO) == 1
    assert certificate.uncovered(np.zeros(11, dtype=bool), narrow,
                                 certificate.RESOLUTION_RATIO).all()


def test_excluding_the_last_open_points_of_the_boxes_completes_the_verified():
    # Once eq. 20 passes, the asks fill the open boxes; if those runs are all invalid
    # (excluded), the search must end, not wait for a tell that never comes.
    verifier = Verifier(DEFAULT_CASE1, "safety", budget=321, seed=1, settings=COVERED)
    while verifier.state.detail != "covering the resolution":
        verifier.tell(verifier.ask(), 0.6)
    while verifier.verdict is Verdict.RUNNING:
        point = verifier.ask()
        assert point is not None, "a covering search asked nothing while running"
        verifier.exclude(point, "invalid twice")
    assert verifier.verdict is Verdict.VERIFIED and verifier.state.excluded
    assert "every box 1.5 length scales wide holds an observation" in verifier.state.detail
