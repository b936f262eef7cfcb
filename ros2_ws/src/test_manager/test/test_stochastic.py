"""Stochastic cases: the noise models, the (p, δ) bound, repetitions and their seeds,
the stochastic verifier and the campaign keys (no simulator; docs/verification.md,
"Stochastic cases")."""
from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np
import pytest
from scipy import stats
from sklearn.gaussian_process import GaussianProcessRegressor

from test_manager.search import noise
from test_manager.search.campaign import parse_campaign
from test_manager.search.campaign_search import CampaignVerifier
from test_manager.search.case import CampaignError, CaseDefinition, ParameterRange
from test_manager.search.claims import (HeteroscedasticNoise, HomoscedasticNoise,
                                        NoiseShapeCheck, ViolationBound, ViolationClaim)
from test_manager.search.stochastic import StochasticVerifier
from test_manager.search.verifier import (GPSettings, Proposal, Repetitions, Verdict,
                                          VerifierError)
from vessel_sim.core import run_seed

# 41 points 8 deg apart, length scale 20 deg.
CASE = CaseDefinition("c", "case1_radial", (ParameterRange("theta", -160, 160, 8, 20, "deg"),),
                      {}, ("safety",))
CLAIM = ViolationBound(0.01, 0.001)


def stats_of(values_per_point: list[np.ndarray]) -> noise.ReplicateStats:
    runs = noise.ReplicateStats(len(values_per_point))
    for index, values in enumerate(values_per_point):
        for value in values:
            runs.add(index, float(value))
    return runs


# --- the noise models -----------------------------------------------------------------


def test_replicate_stats_are_the_sample_mean_and_variance():
    rng = np.random.default_rng(0)
    values = [rng.normal(0.3, 0.1, n) for n in (1, 2, 7)]
    runs = stats_of(values)
    assert runs.count.tolist() == [1, 2, 7]
    np.testing.assert_allclose(runs.mean, [v.mean() for v in values], rtol=1e-13)
    variance = runs.variance(floor=1e-6)
    assert np.isnan(variance[0])
    np.testing.assert_allclose(variance[1:], [v.var(ddof=1) for v in values[1:]], rtol=1e-12)


def test_the_homoscedastic_model_recovers_a_known_noise_and_bounds_it_at_its_level():
    rng = np.random.default_rng(1)
    true = 0.1**2
    fit = noise.pooled_noise(stats_of([rng.normal(0.5, 0.1, 10) for _ in range(30)]),
                             floor=0.02, level=0.05)
    assert fit.dof == 270 and abs(math.sqrt(fit.estimate[0]) / 0.1 - 1) < 0.1
    # The bound is exceeded by the true variance with probability ``level``.
    exceeded = sum(noise.pooled_noise(stats_of([rng.normal(0, 0.1, 4) for _ in range(5)]),
                                      floor=1e-6, level=0.1).upper[0] < true
                   for _ in range(1000))
    low, high = stats.binomtest(exceeded, 1000).proportion_ci(0.999)
    assert low <= 0.1 <= high, exceeded


def test_no_bound_before_any_point_has_two_runs_and_a_floor_on_equal_runs():
    assert np.all(np.isinf(noise.pooled_noise(stats_of([np.array([0.2])] * 3), floor=0.02,
                                              level=0.01).upper))
    fit = noise.pooled_noise(stats_of([np.full(5, 1.0)] * 3), floor=0.02, level=0.01)
    assert np.all(fit.estimate == 0.02**2) and np.all(fit.upper == 0.02**2)


def test_the_heteroscedastic_model_recovers_a_noise_that_grows_and_the_homoscedastic_misses_it():
    rng = np.random.default_rng(2)
    theta = CASE.grid[:, 0]
    true_std = 0.03 * np.exp(theta / 160 * math.log(4.0))  # 0.0075 at -160 to 0.12 at 160
    runs = stats_of([rng.normal(0.5, s, 12) for s in true_std])
    covariance = noise.log_noise_covariance(CASE.length_scales, CASE.grid)
    delta_share = 0.005
    c = stats.norm.isf(delta_share / CASE.n_points)
    fit, _ = noise.log_variance_noise(runs, covariance, floor=1e-4, multiplier=c, acquisition=2)
    ratio = np.sqrt(fit.estimate) / true_std  # a factor 16 from end to end
    assert np.all((ratio > 0.67) & (ratio < 1.5)), ratio
    assert np.median(np.abs(np.log(ratio))) < 0.1, ratio
    assert np.all(fit.upper >= true_std**2)
    pooled = noise.pooled_noise(runs, floor=1e-4, level=delta_share / 300)
    assert np.any(pooled.upper < true_std**2)  # one variance for all is too small at the end


def test_log_chi2_moments_match_a_simulation():
    rng = np.random.default_rng(3)
    for dof in (1, 4, 19):
        draws = np.log(rng.chisquare(dof, 200_000) / dof)
        mean, var = noise.log_chi2_moments(np.array([dof]))
        assert abs(draws.mean() - mean[0]) < 0.02 and abs(draws.var() / var[0] - 1) < 0.02


# --- the bound ----------------------------------------------------------------------------


def test_the_violation_bound_for_known_inputs():
    bound = noise.violation_upper_bound(np.array([0.3, -0.1, 0.2, 0.0]),
                                        np.array([0.01, 0.01, np.inf, 0.04]))
    np.testing.assert_allclose(bound, [stats.norm.cdf(-3.0), 1.0, 0.5, 0.5])
    assert ViolationBound(0.01, 0.001).margin == pytest.approx(3.0902, abs=1e-4)
    np.testing.assert_allclose(noise.violation_probability(np.array([0.2]), np.array([0.01])),
                               stats.norm.cdf(-2.0))


def test_the_mean_posterior_equals_scikit_learns_gp_on_the_replicate_means():
    rng = np.random.default_rng(4)
    counts = rng.integers(0, 5, CASE.n_points)
    runs = stats_of([rng.normal(0.4, 0.05, n) for n in counts])
    noise_upper = rng.uniform(0.001, 0.01, CASE.n_points)
    covariance = noise.mean_covariance(0.5, CASE.length_scales, CASE.grid)
    posterior, _ = noise.mean_posterior(covariance, runs, noise_upper)
    seen = counts > 0
    reference = GaussianProcessRegressor(covariance.kernel, alpha=noise_upper[seen] / counts[seen],
                                         optimizer=None).fit(CASE.grid[seen], runs.mean[seen])
    mean, std = reference.predict(CASE.grid, return_std=True)
    np.testing.assert_allclose(posterior.mean, mean, atol=1e-10)
    np.testing.assert_allclose(posterior.std, std, atol=1e-9)


def test_the_pending_std_is_the_std_with_the_pending_runs_told():
    rng = np.random.default_rng(5)
    runs = stats_of([rng.normal(0.4, 0.05, n) for n in rng.integers(0, 3, CASE.n_points)])
    noise_upper = np.full(CASE.n_points, 0.0025)
    covariance = noise.mean_covariance(0.5, CASE.length_scales, CASE.grid)
    pending = np.zeros(CASE.n_points, dtype=int)
    pending[[3, 3, 20]] = [2, 2, 1]
    _, pending_std = noise.mean_posterior(covariance, runs, noise_upper, pending=pending)
    told = noise.ReplicateStats(CASE.n_points)
    told.count[:], told.mean[:] = runs.count + pending, 0.123  # the values do not matter
    expected, _ = noise.mean_posterior(covariance, told, noise_upper)
    np.testing.assert_allclose(pending_std, expected.std, atol=1e-12)


def test_a_verified_claims_what_the_state_shows():
    verifier = StochasticVerifier(CASE, "safety", budget=3000, seed=0,
                                  settings=GPSettings(confidence=CLAIM))
    rng = np.random.default_rng(6)
    drive(verifier, lambda theta: 0.6 + 0.05 * rng.standard_normal())
    state = verifier.state
    assert state.verdict is Verdict.VERIFIED and isinstance(state.claim, ViolationClaim)
    violation = state.violation
    c = stats.norm.isf(0.005 / CASE.n_points)
    assert verifier.n_conf == pytest.approx(c)
    expected = np.where(state.mean - c * state.std >= 0,
                        stats.norm.cdf(-(state.mean - c * state.std) / violation.noise_upper_std),
                        1.0)
    np.testing.assert_allclose(violation.upper, expected, rtol=1e-10, atol=1e-300)
    assert violation.upper.max() <= 0.001 and state.claim.max_bound == violation.upper.max()
    row = state.claim.row()
    assert row["p"] == "0.001" and row["δ"] == "0.01 = 0.005 (grid) + 0.005 (noise)"
    assert "probability that a run violates" in state.claim.words()
    assert "not Gaussian" in state.claim.not_covered()


# --- repetitions and seeds ------------------------------------------------------------------


def drive(verifier, robustness, *, workers: int = 1, case: CaseDefinition = CASE) -> None:
    """Ask and tell until the verdict, ``workers`` runs outstanding, first asked first told;
    a point's repetitions numbered on from the runs it has."""
    outstanding: list[tuple[dict, int]] = []
    while verifier.verdict is Verdict.RUNNING:
        while len(outstanding) < workers and (point := verifier.ask()) is not None:
            index = case.index_of(point)
            repetition = verifier.runs_at(index) + sum(p == point for p, _ in outstanding)
            outstanding.append((point, repetition))
        if not outstanding:
            break
        point, repetition = outstanding.pop(0)
        verifier.tell(point, robustness(point["theta"]), repetition)


def test_repetition_seeds_are_distinct_and_reproducible():
    seeds = {run_seed(1, "case1", CASE.point(i), r) for i in range(CASE.n_points)
             for r in range(50)}
    assert len(seeds) == CASE.n_points * 50
    assert run_seed(1, "case1", {"theta": 8.0}, 3) == run_seed(1, "case1", {"theta": 8.0}, 3)
    assert run_seed(1, "case1", {"theta": 8.0}, 3) != run_seed(2, "case1", {"theta": 8.0}, 3)


def test_a_campaign_verifier_numbers_the_repetitions_of_a_point_in_ask_order():
    settings = GPSettings(confidence=CLAIM, repetitions=Repetitions(initial=3))
    search = CampaignVerifier(CASE, budget=500, seed=0, settings=settings)
    asks = [search.ask() for _ in range(3)]
    assert [a.point for a in asks] == [asks[0].point] * 3  # the seed, three times
    assert [a.repetition for a in asks] == [0, 1, 2]
    with pytest.raises(VerifierError, match="repetition 5"):
        search.tell(asks[1].point, {"safety": 0.5}, 5)
    search.tell(asks[1].point, {"safety": 0.5}, 1)
    search.tell_invalid(asks[0].point, "timeout", 0)
    retry = search.ask()
    assert (retry.point, retry.repetition, retry.attempt) == (asks[0].point, 0, 2)


def test_replaying_the_asks_repeats_no_point_and_repetition_and_gives_the_same_search():
    def run(interrupt_after: int | None):
        rng = np.random.default_rng(7)
        draws = {}

        def value(point, repetition):  # a run's robustness depends only on its seed
            key = (point["theta"], repetition)
            if key not in draws:
                draws[key] = float(np.random.default_rng(run_seed(1, "c", point, repetition))
                                   .normal(0.5, 0.05))
            return draws[key]

        settings = GPSettings(confidence=CLAIM)
        search = CampaignVerifier(CASE, budget=400, seed=1, settings=settings)
        journal = []
        while not search.done and (ask := search.ask()) is not None:
            search.tell(ask.point, {"safety": value(ask.point, ask.repetition)}, ask.repetition)
            journal.append((dict(ask.point), ask.repetition))
            if interrupt_after is not None and len(journal) == interrupt_after:
                resumed = CampaignVerifier(CASE, budget=400, seed=1, settings=settings)
                for point, repetition in journal:  # the journal, replayed in order
                    again = resumed.ask(point, repetition)
                    resumed.tell(again.point, {"safety": value(point, repetition)}, repetition)
                search, interrupt_after = resumed, None
        del rng
        return journal, search.states["safety"]

    whole, state = run(None)
    resumed, resumed_state = run(60)
    assert whole == resumed and len(set(map(lambda r: (r[0]["theta"], r[1]), whole))) == len(whole)
    assert (state.verdict, state.n_obs) == (resumed_state.verdict, resumed_state.n_obs)
    assert state.verdict is Verdict.VERIFIED


def test_pending_runs_make_the_asks_spread_and_the_verdict_holds_with_workers():
    rng = np.random.default_rng(8)
    one = StochasticVerifier(CASE, "safety", budget=3000, seed=0,
                             settings=GPSettings(confidence=CLAIM))
    four = StochasticVerifier(CASE, "safety", budget=3000, seed=0,
                              settings=GPSettings(confidence=CLAIM))
    first = [four.ask() for _ in range(4)]
    assert len({p["theta"] for p in first}) == 4  # each pending run lowers the std where it is
    for repetition, point in enumerate(first):
        four.tell(point, 0.6, 0)
    drive(one, lambda theta: 0.6 + 0.04 * rng.standard_normal())
    drive(four, lambda theta: 0.6 + 0.04 * rng.standard_normal(), workers=4)
    assert one.verdict is Verdict.VERIFIED and four.verdict is Verdict.VERIFIED


# --- verdicts -------------------------------------------------------------------------------


def test_a_violating_run_falsifies_with_the_probability_at_its_point():
    verifier = StochasticVerifier(CASE, "safety", budget=3000, seed=0,
                                  settings=GPSettings(confidence=CLAIM))
    point = verifier.ask()
    for repetition, value in enumerate([0.3, 0.25, 0.35]):
        verifier.tell(point, value, repetition)
    verifier.tell(point, -0.05, 3)
    state = verifier.state
    assert state.verdict is Verdict.FALSIFIED and state.counterexample.repetition == 3
    estimate = state.violation.counterexample
    assert (estimate.violations, estimate.runs) == (1, 4)
    low, high = stats.binomtest(1, 4).proportion_ci(0.95, method="exact")
    assert estimate.interval == pytest.approx((low, high))
    assert 0 < estimate.estimate < 1 and "repetition 3" in state.detail


def test_the_budget_ends_inconclusive_naming_the_points_where_the_bound_fails():
    verifier = StochasticVerifier(CASE, "safety", budget=60, seed=0,
                                  settings=GPSettings(confidence=CLAIM))
    rng = np.random.default_rng(9)
    drive(verifier, lambda theta: 0.25 + 0.08 * rng.standard_normal())
    assert verifier.verdict is Verdict.INCONCLUSIVE
    assert "exceeds p = 0.001 at" in verifier.state.detail
    assert verifier.state.violation.unmet.size > 0


def bimodal_at(hopeless: float, spread: float = 0.04, seed: int = 10):
    """Runs of mean 0.6 and std ``spread``, except at theta = ``hopeless``: 0.25 and
    0.65 in turn (mean 0.45, std 0.2: a Gaussian violation probability of 0.012 > p,
    though no run ever violates), a bimodal outcome such as two manoeuvres."""
    rng = np.random.default_rng(seed)
    turns = iter(np.tile([0.25, 0.65], 10_000))
    return lambda theta: next(turns) if theta == hopeless else 0.6 + spread * rng.standard_normal()


def test_a_hopeless_point_is_left_unmet_alone_and_gets_the_most_runs():
    verifier = StochasticVerifier(CASE, "safety", budget=1500, seed=0,
                                  settings=GPSettings(confidence=CLAIM))
    drive(verifier, bimodal_at(0.0))
    state = verifier.state
    hopeless = CASE.index_of({"theta": 0.0})
    assert state.verdict is Verdict.INCONCLUSIVE
    np.testing.assert_array_equal(state.violation.unmet, [hopeless])
    assert state.violation.runs.argmax() == hopeless  # the hunt for a counterexample
    assert "at 1 of 41 grid points: {'theta': 0.0}" in state.detail


def run_draw(theta: float, repetition: int, mean: float, std: float) -> float:
    """A Gaussian run of the given mean and std [-], fixed by its point and repetition
    (so a search's runs do not depend on its ask order)."""
    seed = [int(round(theta)) + 1000, repetition]
    return mean + std * float(np.random.default_rng(seed).standard_normal())


def test_in_stochastic_shared_mode_the_requirements_take_turns():
    """A point at colreg's boundary (mean 0.55, std 0.16: Gaussian violation probability
    3e-4, just below p; no run below 0.01) needs thousands of repetitions; safety (std
    0.05) a few runs a point. Taking turns, safety is verified within 3 times the runs
    it needs alone (three requirements); by the lowest value alone colreg takes every
    run and safety ends INCONCLUSIVE."""
    def runs(theta, repetition):
        colreg = (0.55, 0.16) if theta in (-96.0, -104.0) else (0.8, 0.03)
        return {"safety": run_draw(theta, repetition, 0.6, 0.05),
                "mission": run_draw(theta + 500, repetition, 0.7, 0.04),
                "colreg": max(run_draw(theta + 900, repetition, *colreg), 0.01)}  # never < 0

    alone = StochasticVerifier(CASE, "safety", budget=2000, seed=0,
                               settings=GPSettings(confidence=CLAIM))
    while alone.verdict is Verdict.RUNNING and (point := alone.ask()) is not None:
        repetition = alone.runs_at(CASE.index_of(point))
        alone.tell(point, runs(point["theta"], repetition)["safety"], repetition)
    assert alone.verdict is Verdict.VERIFIED
    case = CaseDefinition("c", "case1_radial", CASE.parameters, {},
                          ("safety", "mission", "colreg"))
    search = CampaignVerifier(case, budget=2000, seed=0, settings=GPSettings(confidence=CLAIM))
    while not search.done and (ask := search.ask()) is not None:
        search.tell(ask.point, runs(ask.point["theta"], ask.repetition), ask.repetition)
    safety = search.states["safety"]
    assert safety.verdict is Verdict.VERIFIED
    assert safety.decided_at <= 3 * alone.n_obs, (safety.decided_at, alone.n_obs)


def test_in_shared_mode_a_hunting_requirement_yields_to_the_others():
    case = CaseDefinition("c", "case1_radial", CASE.parameters, {}, ("colreg", "safety"))
    search = CampaignVerifier(case, budget=3000, seed=0, settings=GPSettings(confidence=CLAIM))
    hopeless, fine = bimodal_at(0.0, 0.02, seed=11), bimodal_at(None, 0.08, seed=12)
    colreg, safety = search.verifiers["colreg"], search.verifiers["safety"]

    def run_one() -> None:
        ask = search.ask()
        theta = ask.point["theta"]
        search.tell(ask.point, {"colreg": hopeless(theta), "safety": fine(theta)},
                    ask.repetition)

    for _ in range(1000):
        if colreg.propose().hunting:
            break
        run_one()
    assert colreg.propose().hunting, "colreg never hunted in 1,000 runs"
    for _ in range(4):  # turns alone would give colreg every other ask
        assert safety.verdict is Verdict.RUNNING and colreg.propose().hunting
        assert colreg.propose().point["theta"] == 0.0 and not safety.propose().hunting
        assert search.propose().point == safety.propose().point
        run_one()


def test_a_requirement_that_stops_hunting_takes_turns_without_a_debt():
    """colreg hunts (its proposals yield) for 20 asks, then proposes theta = 0 as an
    ordinary run: it takes turns with safety from there, not the next 20 asks in a row
    (a debt from the asks it did not want)."""
    case = CaseDefinition("c", "case1_radial", CASE.parameters, {}, ("colreg", "safety"))
    search = CampaignVerifier(case, budget=3000, seed=0, settings=GPSettings(confidence=CLAIM))
    colreg = search.verifiers["colreg"]
    at = MappingProxyType(case.point(case.index_of({"theta": 0.0})))
    hunting = [True]
    colreg.propose = lambda: Proposal(case.index_of(at), at, -10.0, hunting[0])
    rng = np.random.default_rng(13)

    def run_one() -> float:
        ask = search.ask()
        search.tell(ask.point, {"colreg": 0.8, "safety": 0.6 + 0.05 * rng.standard_normal()},
                    ask.repetition)
        return ask.point["theta"]

    assert 0.0 not in [run_one() for _ in range(20)]  # all safety's
    hunting[0] = False
    assert [run_one() for _ in range(10)].count(0.0) <= 6


def test_a_told_repetition_is_never_told_again():
    verifier = StochasticVerifier(CASE, "safety", budget=100, seed=0,
                                  settings=GPSettings(confidence=CLAIM))
    point = verifier.ask()
    verifier.tell(point, 0.5, 0)
    with pytest.raises(VerifierError, match="already told"):
        verifier.tell(point, 0.5, 0)
    with pytest.raises(VerifierError, match="repetition must be"):
        verifier.tell(point, 0.5, -1)


# --- the heavy-tail check --------------------------------------------------------------------


def test_the_tail_test_holds_its_level_on_gaussian_runs_and_finds_student_t_noise():
    rng = np.random.default_rng(10)
    design = [30] * 10 + [3] * 20

    def p_value(draw):
        return noise.tail_test([draw(n) * rng.uniform(0.01, 0.2) + rng.uniform(-1, 1)
                                for n in design]).p_value

    gaussian = np.array([p_value(rng.standard_normal) for _ in range(300)])
    heavy = np.array([p_value(lambda n: rng.standard_t(3, n)) for _ in range(50)])
    assert np.mean(gaussian < 0.01) < 0.04  # ~1 %, a little more (a right-skewed sum)
    assert np.mean(heavy < 0.01) > 0.9


def test_a_rejection_of_gaussian_tails_is_final_and_withholds_the_verified():
    rng = np.random.default_rng(11)
    settings = GPSettings(confidence=CLAIM, checks=(NoiseShapeCheck(),))
    coarse = CaseDefinition("c", "case1_radial",
                            (ParameterRange("theta", -160, 160, 40, 40, "deg"),), {}, ("safety",))
    verifier = StochasticVerifier(coarse, "safety", budget=1500, seed=0, settings=settings)
    rejected_at = None
    while verifier.verdict is Verdict.RUNNING and (point := verifier.ask()) is not None:
        verifier.tell(point, 0.7 + 0.02 * float(rng.standard_t(2)),
                      verifier.runs_at(coarse.index_of(point)))
        if rejected_at is None and verifier.state.detail.startswith("noise-shape check: a heavier"):
            rejected_at = verifier.n_obs
        if rejected_at is not None and verifier.n_obs == rejected_at + 100:
            break
    assert rejected_at is not None and verifier.verdict is Verdict.RUNNING
    shape = verifier.noise_shape()
    assert shape.rejected and verifier.noise_shape() is shape  # kept, never tested again
    assert verifier.violation_map().upper.max() <= 0.001  # the bound alone would verify


def test_no_point_is_exempt_from_the_noise_shape_check():
    """Runs whose margin clears the Cantelli bound with g_U are still tested: g_U is a
    Gaussian-model bound, so the exemption would rest on the assumption the check
    guards. Too little information: no Verified, whatever the margin."""
    case = CaseDefinition("s", "case1_radial", (ParameterRange("theta", -10, 10, 10, 10, "deg"),),
                          {}, ("safety",))
    claim = ViolationBound(0.01, 0.01)  # Cantelli margin √(g_U·99), about 0.4 here
    settings = GPSettings(n_seed=1, confidence=claim, checks=(NoiseShapeCheck(),))
    verifier = StochasticVerifier(case, "safety", budget=30, seed=0, settings=settings)
    rng = np.random.default_rng(3)
    while verifier.verdict is Verdict.RUNNING and (point := verifier.ask()) is not None:
        verifier.tell(point, 0.9 + 1e-4 * float(rng.standard_normal()),
                      verifier.runs_at(case.index_of(point)))
    assert verifier.violation_map().upper.max() <= claim.violation_probability  # bound met
    cantelli = np.sqrt(verifier.violation_map().noise_upper_std ** 2 * 99)
    assert (verifier._lower() >= cantelli).all()  # every point clears the Cantelli margin
    shape = verifier.noise_shape()
    assert not shape.passed and shape.note.startswith("not run yet: information")
    assert verifier.verdict is Verdict.INCONCLUSIVE


# --- settings and the campaign file -----------------------------------------------------------


def campaign(gp: dict, budget: int = 300, stochastic: bool = True) -> dict:
    return {"campaign": "c", "budget": budget, "gp": gp, "requirements": ["safety"],
            "cases": [{"name": "case1", "scenario": "case1_radial", "parameters": {
                "theta": {"low": -160, "high": 160, "step": 8, "length_scale": 20,
                          "unit": "deg"}}}]}, stochastic


def parse(data):
    data, stochastic = data
    return parse_campaign(data, scenario_validator=lambda case: stochastic)


def test_the_stochastic_keys_make_the_claims_parts():
    config = parse(campaign({"confidence": {"delta": 0.01, "violation_probability": 0.001},
                             "noise": "homoscedastic", "repetitions": {"initial": 2,
                                                                       "maximum": 50}}))
    gp = config.gp
    assert gp.stochastic and gp.confidence == CLAIM and gp.noise == HomoscedasticNoise()
    assert gp.checks == (NoiseShapeCheck(),)  # on by default in a stochastic claim
    assert gp.repetitions == Repetitions(2, 50) and config.cases[0].stochastic
    default = parse(campaign({"confidence": {"delta": 0.01, "violation_probability": 0.001},
                              "noise_check": False}))
    assert default.gp.noise == HeteroscedasticNoise() and default.gp.checks == ()
    assert config.fingerprint() != default.fingerprint()


@pytest.mark.parametrize("gp, budget, stochastic, message", [
    ({"confidence": {"delta": 0.01, "violation_probability": 0}}, 300, True,
     "gp.confidence.violation_probability: must be > 0"),
    ({"confidence": {"delta": 0.01, "violation_probability": 1.0}}, 300, True,
     "gp.confidence.violation_probability: must be < 1"),
    ({"confidence": {"delta": 1.5, "violation_probability": 0.001}}, 300, True,
     "gp.confidence.delta: must be < 1"),
    ({"confidence": {"delta": 0.01, "violation_probability": 0.001},
      "repetitions": {"initial": 0}}, 300, True, "gp.repetitions.initial: must be >= 1"),
    ({"confidence": {"delta": 0.01, "violation_probability": 0.001},
      "repetitions": {"maximum": 301}}, 300, True,
     "gp.repetitions.maximum: must be <= the budget (300), got 301"),
    ({"confidence": {"delta": 0.01, "violation_probability": 0.001},
      "repetitions": {"initial": 5, "maximum": 4}}, 300, True,
     "gp.repetitions.maximum: must be >= repetitions.initial (5), got 4"),
    ({"confidence": {"delta": 0.01, "violation_probability": 0.001},
      "repetitions": {"first": 2}}, 300, True, "gp.repetitions.first: unknown key"),
    ({"confidence": {"delta": 0.01, "violation_probability": 0.001}, "noise": "pink"}, 300,
     True, "gp.noise: must be one of heteroscedastic, homoscedastic"),
    ({"confidence": {"delta": 0.01}, "noise": "homoscedastic"}, 300, False,
     "gp.noise: applies only to a stochastic claim"),
    ({"confidence": {"delta": 0.01}, "repetitions": {"initial": 2}}, 300, False,
     "gp.repetitions: apply only to a stochastic claim"),
    ({"confidence": {"delta": 0.01, "violation_probability": 0.001},
      "calibrate_sigma": True}, 300, True, "gp.calibrate_sigma: is for a deterministic"),
    ({"confidence": {"delta": 0.01, "violation_probability": 0.001},
      "validation_gate": True}, 300, True, "gp.validation_gate: checks a deterministic"),
    ({"confidence": {"delta": 0.01, "violation_probability": 0.001}}, 300, False,
     "gp.confidence.violation_probability: states a stochastic claim, but the scenario of "
     "cases[0] ('case1') is deterministic"),
    ({"confidence": {"delta": 0.01}}, 300, True, "cases[0].scenario: is stochastic"),
])
def test_bad_stochastic_settings_name_the_key(gp, budget, stochastic, message):
    with pytest.raises(CampaignError) as error:
        parse(campaign(gp, budget, stochastic))
    assert message in str(error.value)
