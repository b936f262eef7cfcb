"""GP step cost: ask + tell on the 2501-point Case-2 grid, and on 3- and 4-parameter grids.

Prints the median wall time of one ask+tell at 10, 100 and 300 observations
for both variance modes (target <= 50 ms at 300), for a shared-mode case
with three requirements (three GPs per tell, plus the state snapshot the
manager publishes after every run), with 4 and 16 asks pending (N workers:
each step asks one more point and tells the oldest pending one, the std
conditioned on the pending ones), and, for scale, one refit + predict of
scikit-learn's GaussianProcessRegressor at 300 observations.

A stochastic case's verifier (``search/stochastic.py``: repeated runs, the
mean's GP on the replicate means and a noise model, refitted after every run)
is timed the same way, with the homoscedastic and the heteroscedastic noise
model, with 4 runs pending, and against the documented alternative for the
noise: a scikit-learn GaussianProcessRegressor with a ``WhiteKernel`` whose
noise level is fitted by marginal likelihood, on 300 runs.

With ``gp.fit_hyperparameters`` the verifier refits σ, the constant mean and
the length scales and rebuilds its grid posterior (after each of the first 50
observations, then on 10 % growth); with ``gp.validation_gate`` it runs the
surrogate check (leave-one-out errors and two marginal likelihoods) whenever
eq. 20 passes. Both are timed at 300 observations on the 2501-point grid and
set against the wall time of one direct-backend Case-2 simulation (issue 17:
a small fraction of it).

Then, for an Imazu crossing swept over 3 parameters (course offset 31 x speed
factor 21 x time to CPA 31 = 20,181 points) and 4 (x CPA offset 41 = 827,421
points, near the 1,000,000-point limit), each in a fresh process: the
shared-mode ask+tell time (3 GPs) at 10, 50 and 100 observations, the
process's peak resident memory, and the estimate the campaign loader checks
(``search_memory_bytes``, per GP) for comparison.

Last, the candidate search (search/falsifier.py) on 10 continuous parameters:
ask+tell at 300 and 1000 observations (median and mean: every 10th tell
refits the local GP's hyperparameters) and the peak resident memory, for one
requirement and for three in shared mode (targets: < 50 ms and < 1 GiB at
1000 observations).

    python3 bench/gp_bench.py            # everything (about 4 minutes)
    python3 bench/gp_bench.py --grid 4   # one of the large grids only
    python3 bench/gp_bench.py --candidates single   # the candidate search only
"""
from __future__ import annotations

import dataclasses
import math
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()

from test_manager.search.case import (CampaignError, CaseDefinition, ParameterRange,  # noqa: E402
                                      search_memory_bytes)
from test_manager.search.gp import GaussianProcess  # noqa: E402
from stl_monitor.core.requirements import requirements_from_spec  # noqa: E402
from test_manager.orchestration.composition import complete_parameters  # noqa: E402
from test_manager.orchestration.direct import simulate  # noqa: E402
from test_manager.search.campaign_search import CampaignVerifier  # noqa: E402
from test_manager.search.claims import (CalibratedScale, CoverResolution,  # noqa: E402
                                        HeteroscedasticNoise, HomoscedasticNoise,
                                        NoiseShapeCheck, StatedDelta, ValidationGate,
                                        ViolationBound)
from test_manager.search.falsifier import Falsifier  # noqa: E402
from test_manager.search.stochastic import StochasticVerifier  # noqa: E402
from test_manager.search.verifier import GPSettings, Verifier  # noqa: E402

CHECKPOINTS = (10, 100, 300)
TARGET_MS = 50.0
WINDOW = 5  # ask+tell steps timed around each checkpoint
REQUIREMENTS = ("safety", "mission", "colreg")
CASE2 = CaseDefinition("case2", "case2_headon_maneuver",
                       (ParameterRange("theta", -60, 60, 2, 6, "deg"),
                        ParameterRange("obstacle_speed", 0, 20, 0.5, 2, "m/s")), {}, REQUIREMENTS)


#: The swept axes of the 3- and 4-parameter Imazu crossing (imazu_02's parameters).
IMAZU_AXES = (ParameterRange("course_offset_1", -15, 15, 1, 3, "deg"),
              ParameterRange("speed_factor_1", 0.5, 1.5, 0.05, 0.1, "-"),
              ParameterRange("t_cpa", 90, 240, 5, 15, "s"),
              ParameterRange("cpa_1", -200, 200, 10, 40, "m"))
GRID_CHECKPOINTS = (10, 50, 100)


def robustness(point: dict[str, float], offset: float = 0.0) -> float:
    """Positive but never verifiable with 300 observations, so the search runs on."""
    return 0.05 + offset + 0.02 * math.sin(point["theta"] / 9.0) + 0.001 * point["obstacle_speed"]


def rough_robustness(point: dict[str, float]) -> float:
    """Positive, and too rough at the 6-deg length scale for even a calibrated σ to
    verify within 300 observations."""
    return 0.02 + 0.2 * (1.0 + math.sin(point["theta"] / 1.5 + point["obstacle_speed"]))


def imazu_robustness(point: dict[str, float], offset: float) -> float:
    """Like :func:`robustness`: positive, low, so the search runs to the last checkpoint."""
    return 0.05 + offset + 0.02 * math.sin(point["course_offset_1"] / 3.0) \
        + 0.01 * point["speed_factor_1"]


def bench_grid(k: int) -> None:
    """Shared-mode ask+tell on the k-parameter Imazu grid; prints one line."""
    case = CaseDefinition(f"imazu_02_{k}d", "imazu_02", IMAZU_AXES[:k], {}, REQUIREMENTS)
    try:
        campaign = CampaignVerifier(case, mode="shared", budget=max(GRID_CHECKPOINTS) + WINDOW,
                                    seed=1, settings=GPSettings())
    except CampaignError as error:  # the loader's memory limit refuses it too
        print(f"{k} parameters, {case.n_points:>9,d} points: refused: {error}")
        return

    def step() -> None:
        ask = campaign.ask()
        campaign.tell(ask.point, {r: imazu_robustness(ask.point, 0.01 * i)
                                  for i, r in enumerate(REQUIREMENTS)})
        campaign.states

    times = time_steps(step, max(GRID_CHECKPOINTS) + WINDOW)
    medians = {n: statistics.median(times[n - 1 - WINDOW // 2: n - 1 + WINDOW // 2 + 1])
               for n in GRID_CHECKPOINTS}
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB
    estimate = search_memory_bytes(case.n_points, k, max(GRID_CHECKPOINTS))
    print(f"{k} parameters, {case.n_points:>9,d} points: ask+tell "
          + ", ".join(f"{medians[n]:8.1f} ms at {n}" for n in GRID_CHECKPOINTS)
          + f" obs; peak RSS {peak / 2**20:7.0f} MiB; estimate {estimate / 2**20:6.0f} MiB "
            f"per GP at {max(GRID_CHECKPOINTS)} obs (x{len(REQUIREMENTS)} GPs = "
            f"{len(REQUIREMENTS) * estimate / 2**20:.0f} MiB)", flush=True)


#: Observations at which the candidate search is timed (10 continuous parameters).
CANDIDATE_CHECKPOINTS = (300, 1000)


def bench_candidates(shared: bool) -> None:
    """Ask+tell of the candidate search (search/falsifier.py) on 10 continuous
    parameters up to 1000 observations of a landscape with no failure; one
    requirement or, ``shared``, three (3 searches per tell). Prints the median
    and the mean (which includes the hyperparameter fit every 10th tell) around
    each checkpoint, and the process's peak memory."""
    params = tuple(ParameterRange(f"x{i}", 0.0, 1.0, None, 0.2, "-") for i in range(10))
    requirements = REQUIREMENTS if shared else REQUIREMENTS[:1]
    case = CaseDefinition("whole", "imazu_13", params, {}, requirements)
    budget = max(CANDIDATE_CHECKPOINTS) + WINDOW
    campaign = CampaignVerifier(case, mode="shared", budget=budget, seed=1,
                                settings=GPSettings(), factory=Falsifier)

    def step() -> None:
        ask = campaign.ask()
        x = np.array([ask.point[p.name] for p in params])
        campaign.tell(ask.point, {r: 0.3 + 0.2 * np.sin(3 * x[:3].sum() + i) + 0.1 * x[5]
                                  for i, r in enumerate(requirements)})
        campaign.states

    times = time_steps(step, budget)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB
    window = 100  # a mix of uniform and trust-region asks, refits included
    cells = []
    for n in CANDIDATE_CHECKPOINTS:
        around = times[n - window:n]
        cells.append(f"{statistics.median(around):7.1f} ms median, {statistics.fmean(around):7.1f}"
                     f" ms mean at {n}")
    print(f"candidate search, 10 continuous parameters, {len(requirements)} requirement(s): "
          f"ask+tell " + "; ".join(cells) + f" obs (last {window} steps); peak RSS "
          f"{peak / 2**20:.0f} MiB", flush=True)


def time_steps(step, n_steps: int) -> list[float]:
    """Wall time [ms] of each of ``n_steps`` calls of ``step``."""
    times = []
    for _ in range(n_steps):
        start = time.perf_counter()
        step()
        times.append(1e3 * (time.perf_counter() - start))
    return times


def at_checkpoints(times: list[float]) -> dict[int, float]:
    """Median step time around each checkpoint (step i adds observation i + 1)."""
    return {n: statistics.median(times[n - 1 - WINDOW // 2: n - 1 + WINDOW // 2 + 1])
            for n in CHECKPOINTS}


def bench_verifier(variance: str, pending: int = 0, landscape=robustness,
                   settings: GPSettings = GPSettings()) -> dict[int, float]:
    verifier = Verifier(CASE2, "safety", budget=400 + pending, seed=1,
                        settings=dataclasses.replace(settings, n_seed=1, variance=variance))
    asked = [verifier.ask() for _ in range(pending)]

    def step() -> None:
        asked.append(verifier.ask())
        point = asked.pop(0)  # the oldest pending run finishes first
        verifier.tell(point, landscape(point))

    return at_checkpoints(time_steps(step, max(CHECKPOINTS) + WINDOW))


def bench_shared(pending: int = 0) -> dict[int, float]:
    campaign = CampaignVerifier(CASE2, mode="shared", budget=400 + pending, seed=1,
                                settings=GPSettings())
    asked = [campaign.ask() for _ in range(pending)]

    def step() -> None:
        asked.append(campaign.ask())
        ask = asked.pop(0)
        campaign.tell(ask.point, {r: robustness(ask.point, 0.01 * i) for i, r in enumerate(REQUIREMENTS)})
        campaign.states  # the manager publishes CampaignStatus after every run

    return at_checkpoints(time_steps(step, max(CHECKPOINTS) + WINDOW))


def bench_stochastic(noise, pending: int = 0) -> dict[int, float]:
    """Ask+tell of a stochastic verifier: runs of ``robustness`` + 0.3 + N(0, 0.05²),
    never verifiable in 300 runs (the search goes on)."""
    settings = GPSettings(confidence=ViolationBound(0.01, 0.001), noise=noise,
                          checks=(NoiseShapeCheck(),))
    verifier = StochasticVerifier(CASE2, "safety", budget=400 + pending, seed=1,
                                  settings=settings)
    rng = np.random.default_rng(0)
    asked = [verifier.ask() for _ in range(pending)]

    def step() -> None:
        asked.append(verifier.ask())
        point = asked.pop(0)
        repetition = verifier.runs_at(CASE2.index_of(point))
        verifier.tell(point, robustness(point, 0.3) + 0.05 * float(rng.standard_normal()),
                      repetition)

    return at_checkpoints(time_steps(step, max(CHECKPOINTS) + WINDOW))


def bench_white_kernel(n_runs: int = 300, repeats: int = 3) -> float:
    """scikit-learn's GP with a WhiteKernel noise fitted by marginal likelihood on
    ``n_runs`` runs (100 points, 3 runs each), and its prediction on the grid [ms]."""
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel
    rng = np.random.default_rng(0)
    index = np.repeat(rng.choice(CASE2.n_points, n_runs // 3, replace=False), 3)
    X = CASE2.grid[index]
    y = np.array([robustness(dict(zip(CASE2.names, x))) for x in X]) \
        + 0.05 * rng.standard_normal(X.shape[0])
    kernel = (ConstantKernel(0.25, "fixed") * Matern(CASE2.length_scales, "fixed", nu=2.5)
              + WhiteKernel(0.01, (1e-6, 1.0)))

    def step() -> None:
        GaussianProcessRegressor(kernel).fit(X, y).predict(CASE2.grid, return_std=True)

    return statistics.median(time_steps(step, repeats))


def bench_sklearn_refit(n_obs: int = 300, repeats: int = 3) -> float:
    rng = np.random.default_rng(0)
    index = rng.choice(CASE2.n_points, n_obs, replace=False)
    X = CASE2.grid[index]
    y = np.array([robustness(dict(zip(CASE2.names, x))) for x in X])

    def step() -> None:
        GaussianProcess(CASE2.length_scales).fit(X, y).posterior(CASE2.grid)

    return statistics.median(time_steps(step, repeats))


def observations_300() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    index = rng.choice(CASE2.n_points, 300, replace=False)
    X = CASE2.grid[index]
    return X, np.array([robustness(dict(zip(CASE2.names, x))) for x in X])


def bench_fit(repeats: int = 3) -> tuple[float, float]:
    """One fit_hyperparameters update at 300 observations: (fit, fit + grid posterior) [ms]."""
    X, y = observations_300()
    model = GaussianProcess(CASE2.length_scales, fit_hyperparameters=True)
    fit = statistics.median(time_steps(lambda: model.fit(X, y), repeats))
    rebuild = statistics.median(time_steps(
        lambda: model.fit(X, y).grid_posterior(CASE2.grid, capacity=400), repeats))
    return fit, rebuild


def bench_surrogate_check(repeats: int = 3) -> float:
    """The validation gate's check at 300 observations [ms]."""
    verifier = Verifier(CASE2, "safety", budget=400, seed=1,
                        settings=GPSettings(checks=(ValidationGate(),)))
    X, y = observations_300()
    for x, value in zip(X, y):
        verifier.tell(dict(zip(CASE2.names, x)), float(value))
    return statistics.median(time_steps(verifier.surrogate_check, repeats))


def bench_simulation() -> float:
    """Wall time [ms] of one direct-backend Case-2 run (BC-MPC, monitors)."""
    requirements = requirements_from_spec(list(REQUIREMENTS))
    parameters = complete_parameters(CASE2, {"theta": 10.0, "obstacle_speed": 10.0})
    start = time.perf_counter()
    simulate("case2_headon_maneuver", parameters, requirements)
    return 1e3 * (time.perf_counter() - start)


def main() -> None:
    if sys.argv[1:2] == ["--grid"]:
        bench_grid(int(sys.argv[2]))
        return
    if sys.argv[1:2] == ["--candidates"]:
        bench_candidates(shared=sys.argv[2:3] == ["shared"])
        return
    print(f"ask+tell on the {CASE2.n_points}-point Case-2 grid, median of {WINDOW} steps [ms]")
    print(f"{'configuration':34s}" + "".join(f"{n:>9d} obs" for n in CHECKPOINTS))
    rows = {f"Verifier variance={v}": bench_verifier(v) for v in ("latent", "observation")}
    for pending in (4, 16):
        rows[f"Verifier latent, {pending} pending"] = bench_verifier("latent", pending)
    rows["Verifier rough landscape"] = bench_verifier("latent", landscape=rough_robustness)
    rows["Verifier rough, calibrated, covered"] = bench_verifier(
        "latent", landscape=rough_robustness, settings=GPSettings(
            confidence=StatedDelta(0.01), scale=CalibratedScale(), checks=(CoverResolution(),)))
    rows["shared, 3 GPs, + states"] = bench_shared()
    rows["shared, 3 GPs, + states, 16 pend."] = bench_shared(16)
    for name, result in rows.items():
        print(f"{name:34s}" + "".join(f"{result[n]:13.2f}" for n in CHECKPOINTS))
    stochastic = {"stochastic, homoscedastic": bench_stochastic(HomoscedasticNoise()),
                  "stochastic, heteroscedastic": bench_stochastic(HeteroscedasticNoise()),
                  "stochastic, heterosc., 4 pending": bench_stochastic(HeteroscedasticNoise(), 4)}
    for name, result in stochastic.items():
        print(f"{name:34s}" + "".join(f"{result[n]:13.2f}" for n in CHECKPOINTS))
    white_ms = bench_white_kernel()
    print(f"{'sklearn WhiteKernel fit (300 runs)':34s}{white_ms:13.2f}")
    sklearn_ms = bench_sklearn_refit()
    print(f"{'sklearn refit + predict (300 obs)':34s}{sklearn_ms:13.2f}")
    fit_ms, rebuild_ms = bench_fit()
    check_ms = bench_surrogate_check()
    sim_ms = bench_simulation()
    print(f"{'fit σ, mean, ℓ (300 obs)':34s}{fit_ms:13.2f}")
    print(f"{'fit + grid posterior (300 obs)':34s}{rebuild_ms:13.2f}")
    print(f"{'surrogate check (300 obs)':34s}{check_ms:13.2f}")
    print(f"{'one direct Case-2 simulation':34s}{sim_ms:13.2f}")
    print(f"fit + rebuild = {rebuild_ms / sim_ms:.3f} x one simulation; "
          f"surrogate check = {check_ms / sim_ms:.4f} x one simulation")
    for name, result in rows.items():
        at_300 = result[300]
        print(f"{name}: {at_300:.2f} ms at 300 obs = {at_300 / TARGET_MS:.3f} x the {TARGET_MS:.0f} ms target; "
              f"{sklearn_ms / at_300:.0f} x faster than a sklearn refit")
    print(f"\nshared mode (3 GPs) on larger grids, each in a fresh process, median of {WINDOW} steps")
    for k in (3, 4):
        subprocess.run([sys.executable, __file__, "--grid", str(k)], check=True)
    print(f"\nthe candidate search on 10 continuous parameters, each in a fresh process "
          f"(target < {TARGET_MS:.0f} ms and < 1 GiB at 1000 obs)")
    for mode in ("single", "shared"):
        subprocess.run([sys.executable, __file__, "--candidates", mode], check=True)


if __name__ == "__main__":
    main()
