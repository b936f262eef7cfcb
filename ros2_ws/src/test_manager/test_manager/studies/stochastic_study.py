"""The stochastic study: is a Verified (p, δ) calibrated, and what does it cost?

Two measurements (docs/RESULTS.md, "Stochastic verdicts"):

- **Calibration** (:func:`calibrate`): synthetic worlds with a known mean and
  noise (:class:`Landscape`), each built so that its worst grid point violates
  with probability 2p: any Verified (p, δ) on it is false. Over many trials
  (noise and LHS seeds), the rate of false Verified claims must be at most δ,
  within its Clopper–Pearson interval. The worlds: Gaussian noise of one std
  (the homoscedastic model holds), noise that grows towards the failure
  region (the heteroscedastic model holds, the homoscedastic does not),
  heavy-tailed noise (Student t, 3 degrees of freedom: no Gaussian model
  holds) and a rare second outcome (a 1-in-200 run far below the others near
  the failure region: outside every model; what the claim does not cover),
  a safe world (every point far from violating) for the power, and an
  isolated noisy point (noise that changes faster than the length scale).
- **Cost** (:func:`cost`): the stochastic verifier against the baselines a
  user would pick for the same claim on the same grid: per-point
  Clopper–Pearson testing (every point run until n* runs without a
  violation, n* = ⌈ln(δ/|P|)/ln(1 − p)⌉, the union bound over the grid; a
  violation ends it FALSIFIED), and uniform random (point, seed) pairs with
  the verifier's budget. They play on the *empirical world* of a repeated
  ground truth (:class:`EmpiricalWorld`, :mod:`test_manager.studies.repeated_truth`),
  and each verdict is judged against that world's truth.

Every trial is deterministic for its seed (``numpy.random.Generator`` from
explicit seeds). No simulation is run.
"""
from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from ..search.case import CaseDefinition, ParameterRange
from ..search.claims import (NOISE_SHAPE_INFORMATION, NOISE_SHAPE_LEVEL, CoverResolution,
                             HeteroscedasticNoise, HomoscedasticNoise, NoiseModel,
                             NoiseShapeCheck, ViolationBound)
from ..search.noise import clopper_pearson, tail_test
from ..search.stochastic import StochasticVerifier
from ..search.verifier import GPSettings, Repetitions, Verdict
from .repeated_truth import RepeatedTruth

#: The claim the study tests: p = 10⁻³ (REFERENCE.md's example) at δ = 0.05 and 0.01.
VIOLATION_PROBABILITY = 1e-3
#: The calibration grid: Case 1's range every 8 deg (41 points), length scale 20 deg (16
#: length scales, as many grid points per length scale as Case 1's 2-deg grid has with
#: 10 deg: half the runs of Case 1's real grid, for thousands of trials).
CALIBRATION_CASE = CaseDefinition("synthetic", "synthetic",
                                  (ParameterRange("theta", -160, 160, 8, 20, "deg"),), {},
                                  ("safety",))
#: The worst point of a falsely verifiable world violates with this multiple of p.
EXCESS = 2.0


# --- worlds -------------------------------------------------------------------------------


class World:
    """Runs of a stochastic case, one requirement: ``violation`` the true probability
    that a run at each grid point violates; :meth:`draw` one run."""

    name: str
    violation: np.ndarray

    def draw(self, rng: np.random.Generator, index: int, repetition: int) -> float:
        """Run ``repetition`` of the grid point of flat ``index`` [-]."""
        raise NotImplementedError

    def draws(self, rng: np.random.Generator, index: int, count: int) -> np.ndarray:
        """Repetitions 0…count−1 of the grid point of flat ``index`` [-] (a baseline's
        runs; the same distribution as :meth:`draw`'s, drawn at once)."""
        raise NotImplementedError


@dataclass(frozen=True)
class Landscape(World):
    """A synthetic world: a run at x is ``mean`` + ``noise_std``·(standardised noise),
    the noise Gaussian (``tail`` "gaussian") or Student t with 3 degrees of freedom
    scaled to that std ("t3"); with ``rare`` q > 0, a run at a point inside the
    failure region (``region``) is instead ``rare_value`` with probability q."""

    name: str
    words: str
    mean: np.ndarray
    noise_std: np.ndarray
    tail: str = "gaussian"
    rare: float = 0.0
    rare_value: float = -0.2
    region: np.ndarray | None = None

    @property
    def violation(self) -> np.ndarray:  # type: ignore[override]
        if self.tail == "gaussian":
            bulk = stats.norm.cdf(-self.mean / self.noise_std)
        else:
            bulk = stats.t.cdf(-self.mean / (self.noise_std / math.sqrt(3.0)), 3)
        if not self.rare:
            return bulk
        rare = np.where(self.region, self.rare, 0.0)
        return rare * float(self.rare_value < 0) + (1.0 - rare) * bulk

    def draw(self, rng: np.random.Generator, index: int, repetition: int) -> float:
        if self.rare and self.region is not None and self.region[index] \
                and rng.random() < self.rare:
            return self.rare_value
        if self.tail == "gaussian":
            z = rng.standard_normal()
        else:
            z = rng.standard_t(3) / math.sqrt(3.0)
        return float(self.mean[index] + self.noise_std[index] * z)

    def draws(self, rng: np.random.Generator, index: int, count: int) -> np.ndarray:
        z = (rng.standard_normal(count) if self.tail == "gaussian"
             else rng.standard_t(3, count) / math.sqrt(3.0))
        values = self.mean[index] + self.noise_std[index] * z
        if self.rare and self.region is not None and self.region[index]:
            values = np.where(rng.random(count) < self.rare, self.rare_value, values)
        return values

    @property
    def falsely_verifiable(self) -> bool:
        """Some grid point violates with probability above p: a Verified (p, δ) is false."""
        return bool(self.violation.max() > VIOLATION_PROBABILITY)


def _dip(theta: np.ndarray, centre: float, width: float) -> np.ndarray:
    return np.exp(-0.5 * ((theta - centre) / width) ** 2)


def landscapes(case: CaseDefinition = CALIBRATION_CASE) -> tuple[Landscape, ...]:
    """The calibration worlds on ``case``'s 1-parameter grid (module docstring): a
    mean of 0.6 with a dip at 40 deg, 1.5 length scales wide (one std of a
    Gaussian bump), to the depth where the worst point violates with probability
    EXCESS·p (below it for the safe world)."""
    theta = case.grid[:, 0]
    bump = _dip(theta, 40.0, 1.5 * case.parameters[0].length_scale)
    worst = stats.norm.isf(EXCESS * VIOLATION_PROBABILITY)  # f/std at the worst point
    t3_worst = stats.t.isf(EXCESS * VIOLATION_PROBABILITY, 3) / math.sqrt(3.0)

    def dipped(depth_to: float) -> np.ndarray:
        return 0.6 - (0.6 - depth_to) * bump

    constant = np.full(theta.size, 0.08)
    growing = 0.04 + 0.12 * bump
    rare_region = bump > 0.5
    return (
        Landscape("gaussian", "Gaussian noise, std 0.08 everywhere", dipped(worst * 0.08),
                  constant),
        Landscape("growing", "Gaussian noise whose std grows from 0.04 to 0.16 at the failure "
                             "region", dipped(worst * 0.16), growing),
        Landscape("heavy", "Student-t noise (3 degrees of freedom), std 0.08 everywhere",
                  dipped(t3_worst * 0.08), constant, tail="t3"),
        Landscape("rare", "Gaussian noise, std 0.05, mean 0.5, and inside the failure region "
                          "a run of robustness -0.2 once in 200 (outside every model)",
                  np.full(theta.size, 0.5), np.full(theta.size, 0.05), rare=0.005,
                  region=rare_region),
        Landscape("safe", "Gaussian noise, std 0.08, the dip only to 0.45 (no point near "
                          "violating)", dipped(0.45), constant),
        Landscape("isolated", "Gaussian noise, std 0.05 and mean 0.6, except at the grid point "
                              "nearest 40 deg: std 0.20, mean 0.58 (noise that changes faster than "
                              "the length scale)", *_isolated(theta, 40.0, worst)),
    )


def _isolated(theta: np.ndarray, at: float, worst: float) -> tuple[np.ndarray, np.ndarray]:
    """Mean [-] and noise std [-] of the isolated world: the grid point nearest ``at``
    [deg] has std 0.2 and the mean that makes it violate with probability EXCESS·p,
    the others N(0.6, 0.05²)."""
    point = np.arange(theta.size) == np.argmin(np.abs(theta - at))
    return np.where(point, worst * 0.2, 0.6), np.where(point, 0.2, 0.05)


@dataclass(frozen=True)
class EmpiricalWorld(World):
    """A repeated truth's runs of ``requirement`` as a world: repetition r < R of a
    point is its recorded run r (invalid runs count as violations, the conservative
    reading), a later repetition one of the R recorded runs drawn uniformly. Its
    violation probability is exactly k/R."""

    name: str
    runs: np.ndarray  # (n_points, R) [-], invalid runs as -inf

    @classmethod
    def of(cls, truth: RepeatedTruth, requirement: str) -> EmpiricalWorld:
        """The world of ``requirement`` in ``truth``."""
        runs = np.where(truth.valid, truth.runs(requirement), -np.inf)
        ca = str(truth.metadata.get("ca", "bcmpc"))
        return cls(f"{truth.case.name} {ca} {requirement}", runs)

    @property
    def violation(self) -> np.ndarray:  # type: ignore[override]
        return np.mean(self.runs < 0, axis=1)

    def draw(self, rng: np.random.Generator, index: int, repetition: int) -> float:
        row = self.runs[index]
        value = row[repetition] if repetition < row.size else row[rng.integers(row.size)]
        return float(max(value, -1.0))

    def draws(self, rng: np.random.Generator, index: int, count: int) -> np.ndarray:
        row = self.runs[index]
        recorded = row[:count]
        extra = row[rng.integers(row.size, size=max(count - row.size, 0))]
        return np.maximum(np.concatenate([recorded, extra]), -1.0)


# --- the configurations of the claim -------------------------------------------------------


@dataclass(frozen=True)
class Configuration:
    """A stochastic claim's parts: the noise model, the checks and the repetitions."""

    noise: NoiseModel
    checks: tuple = ()
    repetitions: Repetitions = Repetitions()

    def settings(self, delta: float, base: GPSettings = GPSettings()) -> GPSettings:
        """``base`` (κ, σ, σ_ε, n_seed) with this claim at ``delta`` and p."""
        return dataclasses.replace(base, confidence=ViolationBound(delta, VIOLATION_PROBABILITY),
                                   noise=self.noise, checks=self.checks,
                                   repetitions=self.repetitions)

    @property
    def name(self) -> str:
        """The parts' labels joined by ``+`` (``het+shape``)."""
        labels = [self.noise.label, *(check.label for check in self.checks)]
        if self.repetitions.initial > 1:
            labels.append(f"init{self.repetitions.initial}")
        return "+".join(str(label) for label in labels)


CONFIGURATIONS: Mapping[str, Configuration] = {c.name: c for c in (
    Configuration(HomoscedasticNoise()),
    Configuration(HomoscedasticNoise(), (NoiseShapeCheck(),)),
    Configuration(HeteroscedasticNoise()),
    Configuration(HeteroscedasticNoise(), (NoiseShapeCheck(),)),
    Configuration(HeteroscedasticNoise(), (NoiseShapeCheck(), CoverResolution())),
)}


# --- trials --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Trial:
    """One search on a world: its ``verdict``, the ``runs`` it took, the grid points it
    ran (``points_run``) and the most runs of one point."""

    verdict: Verdict
    runs: int
    points_run: int
    most_runs: int


def run_trial(world: World, case: CaseDefinition, settings: GPSettings, *, budget: int,
              seed: int) -> Trial:
    """The stochastic verifier on ``world`` (one requirement, ``case``'s grid) until its
    verdict; the noise from ``seed``, the LHS from ``seed`` too."""
    rng = np.random.default_rng([seed, 24])
    verifier = StochasticVerifier(case, case.requirements[0], budget=budget, seed=seed,
                                  settings=settings)
    while verifier.verdict is Verdict.RUNNING and (point := verifier.ask()) is not None:
        index = case.index_of(point)
        repetition = verifier.runs_at(index)
        verifier.tell(point, world.draw(rng, index, repetition), repetition)
    runs = verifier.state.violation.runs  # type: ignore[union-attr]
    return Trial(verifier.verdict, verifier.n_obs, int(np.count_nonzero(runs)),
                 int(runs.max()))


def clopper_pearson_runs(n_points: int, delta: float, p: float = VIOLATION_PROBABILITY) -> int:
    """n*: the runs without a violation that bound one point's violation probability by
    ``p`` at confidence 1 − δ/|P| (Clopper–Pearson with no failure: (δ/|P|)^(1/n) ≤ 1 − p)."""
    return math.ceil(math.log(delta / n_points) / math.log1p(-p))


def clopper_pearson_trial(world: World, n_points: int, delta: float, seed: int) -> Trial:
    """Per-point Clopper–Pearson testing: the points in grid order, each run n* times
    unless a run violates (FALSIFIED at once); VERIFIED after every point's n*."""
    rng = np.random.default_rng([seed, 25])
    needed = clopper_pearson_runs(n_points, delta)
    runs = 0
    for index in range(n_points):
        values = world.draws(rng, index, needed)
        bad = np.flatnonzero(values < 0)
        if bad.size:
            return Trial(Verdict.FALSIFIED, runs + int(bad[0]) + 1, index + 1, needed)
        runs += needed
    return Trial(Verdict.VERIFIED, runs, n_points, needed)


def random_trial(world: World, n_points: int, budget: int, seed: int) -> Trial:
    """Uniform random (point, seed) pairs, ``budget`` of them: FALSIFIED at the first
    violation, else INCONCLUSIVE (no point has n* runs for the claim)."""
    rng = np.random.default_rng([seed, 26])
    counts = np.zeros(n_points, dtype=np.int64)
    for run in range(budget):
        index = int(rng.integers(n_points))
        if world.draw(rng, index, int(counts[index])) < 0:
            counts[index] += 1
            return Trial(Verdict.FALSIFIED, run + 1, int(np.count_nonzero(counts)),
                         int(counts.max()))
        counts[index] += 1
    return Trial(Verdict.INCONCLUSIVE, budget, int(np.count_nonzero(counts)), int(counts.max()))


# --- calibration ---------------------------------------------------------------------------


@dataclass(frozen=True)
class CalibrationRow:
    """One configuration on one world at one δ over ``trials`` trials: the verdict
    counts, ``false_verified`` (a VERIFIED where the world's worst point violates
    above p), its rate's Clopper–Pearson 95 % interval, and the median runs."""

    configuration: str
    world: str
    delta: float
    trials: int
    verified: int
    falsified: int
    inconclusive: int
    false_verified: int
    interval: tuple[float, float]
    median_runs: float
    seconds: float

    @property
    def calibrated(self) -> bool:
        """The false-Verified rate is at most δ within its interval (its lower end ≤ δ)."""
        return self.interval[0] <= self.delta


def calibrate(configuration: Configuration, world: Landscape, delta: float, trials: int, *,
              case: CaseDefinition = CALIBRATION_CASE, budget: int = 3000,
              first_seed: int = 0) -> CalibrationRow:
    """``trials`` searches of ``configuration`` at ``delta`` on ``world``."""
    started = time.process_time()
    settings = configuration.settings(delta)
    results = [run_trial(world, case, settings, budget=budget, seed=first_seed + k)
               for k in range(trials)]
    verdicts = [r.verdict for r in results]
    verified = verdicts.count(Verdict.VERIFIED)
    false = verified if world.falsely_verifiable else 0
    return CalibrationRow(configuration.name, world.name, delta, trials, verified,
                          verdicts.count(Verdict.FALSIFIED), verdicts.count(Verdict.INCONCLUSIVE),
                          false, clopper_pearson(false, trials),
                          float(np.median([r.runs for r in results])),
                          time.process_time() - started)


# --- cost ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class CostRow:
    """A method on an empirical world over ``trials`` seeds: the verdicts, whether each
    is right against the world (VERIFIED right iff every point violates with
    probability ≤ p; FALSIFIED always right: a run violated), and the runs to the
    verdict (median; the CP baseline's are exact when it verifies)."""

    method: str
    world: str
    trials: int
    verdicts: Mapping[str, int]
    wrong: int
    median_runs: float
    max_runs: int


def _cost_row(method: str, world: World, results: Sequence[Trial]) -> CostRow:
    holds = bool(world.violation.max() <= VIOLATION_PROBABILITY)
    counts = {v.name: sum(r.verdict is v for r in results) for v in
              (Verdict.VERIFIED, Verdict.FALSIFIED, Verdict.INCONCLUSIVE)}
    wrong = sum(r.verdict is Verdict.VERIFIED and not holds for r in results)
    return CostRow(method, world.name, len(results), counts, wrong,
                   float(np.median([r.runs for r in results])), max(r.runs for r in results))


def cost(world: World, case: CaseDefinition, configuration: Configuration, delta: float,
         trials: int, *, budget: int) -> list[CostRow]:
    """The verifier, per-point Clopper–Pearson and uniform random on ``world`` over
    ``trials`` seeds; random gets each seed's verifier runs as its budget."""
    settings = configuration.settings(delta)
    ours = [run_trial(world, case, settings, budget=budget, seed=k) for k in range(trials)]
    cp = [clopper_pearson_trial(world, case.n_points, delta, seed=k) for k in range(trials)]
    rand = [random_trial(world, case.n_points, trial.runs, seed=k)
            for k, trial in enumerate(ours)]
    return [_cost_row(f"stochastic verifier ({configuration.name})", world, ours),
            _cost_row("per-point Clopper–Pearson", world, cp),
            _cost_row("uniform random, same budget", world, rand)]


# --- the noise-shape check's power --------------------------------------------------------

#: Designs of the check's power table: runs per point, as a search leaves them (a few
#: points with many runs where the margin is tight, many with a few); each reaches the
#: information Σ (n_i − 1)² at which the verifier runs the check.
TAIL_DESIGNS: Mapping[str, tuple[int, ...]] = {
    "10 × 33 + 70 × 3": (33,) * 10 + (3,) * 70, "2 × 80 + 80 × 3": (80, 80) + (3,) * 80,
    "40 × 20": (20,) * 40, "1 × 150 + 80 × 3": (150,) + (3,) * 80}
#: Noise shapes of the power table, standardised draws of n runs.
TAIL_NOISES: Mapping[str, Callable[[np.random.Generator, int], np.ndarray]] = {
    "Gaussian": lambda rng, n: rng.standard_normal(n),
    "Student t, 3 dof": lambda rng, n: rng.standard_t(3, n),
    "Student t, 5 dof": lambda rng, n: rng.standard_t(5, n),
    "lower outlier 1 in 33 (−4 std)": lambda rng, n: rng.standard_normal(n) - 4.0 * (
        rng.random(n) < 0.03),
    "skewed, heavy lower tail (−gamma)": lambda rng, n: -rng.gamma(2.0, 1.0, n),
    "skewed, heavy upper tail (gamma)": lambda rng, n: rng.gamma(2.0, 1.0, n)}


def tail_power(draws: int, seed: int = 0,
               designs: Mapping[str, tuple[int, ...]] = TAIL_DESIGNS
               ) -> list[tuple[str, str, float]]:
    """How often the check refutes a Gaussian lower tail (:func:`~test_manager.search.noise.tail_test`
    at :data:`~test_manager.search.claims.NOISE_SHAPE_LEVEL`) for every design × noise,
    over ``draws`` draws, each point with its own mean and scale: (noise, design, rate).
    Raises ValueError for a design below the information the verifier decides on
    (:data:`~test_manager.search.claims.NOISE_SHAPE_INFORMATION`): the check would
    not run on it."""
    for design_name, design in designs.items():
        if (information := sum((n - 1) ** 2 for n in design)) < NOISE_SHAPE_INFORMATION:
            raise ValueError(f"tail design {design_name!r} has information {information} < "
                             f"{NOISE_SHAPE_INFORMATION:.0f}: the verifier would not run the "
                             "check on it")
    rng = np.random.default_rng(seed)
    rows = []
    for noise_name, draw in TAIL_NOISES.items():
        for design_name, design in designs.items():
            rejected = sum(tail_test([rng.uniform(-1, 1) + rng.uniform(0.01, 0.2) * draw(rng, n)
                                      for n in design]).rejected(NOISE_SHAPE_LEVEL)
                           for _ in range(draws))
            rows.append((noise_name, design_name, rejected / draws))
    return rows


def tail_power_markdown(rows: Sequence[tuple[str, str, float]], draws: int) -> str:
    """The power table: one row per noise, one column per design."""
    designs = list(dict.fromkeys(design for _, design, _ in rows))
    lines = ["| noise | " + " | ".join(f"{d} (Σν² {sum((n - 1) ** 2 for n in TAIL_DESIGNS[d])})"
                                       for d in designs) + " |",
             "|---|" + "---|" * len(designs)]
    for noise_name in dict.fromkeys(name for name, _, _ in rows):
        rates = {design: rate for name, design, rate in rows if name == noise_name}
        lines.append(f"| {noise_name} | " + " | ".join(f"{rates[d]:.3f}" for d in designs)
                     + " |")
    return "\n".join(lines) + f"\n\n({draws} draws per cell; refuted = the Verified is " \
                               "withheld.)"


# --- tables --------------------------------------------------------------------------------


def calibration_markdown(rows: Sequence[CalibrationRow]) -> str:
    """The calibration table."""
    lines = ["| configuration | world | δ | trials | Verified | Falsified | Inconclusive | false "
             "Verified | rate (95 % CP) | ≤ δ | median runs |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        rate = r.false_verified / r.trials
        lines.append(f"| {r.configuration} | {r.world} | {r.delta:g} | {r.trials} | {r.verified} "
                     f"| {r.falsified} | {r.inconclusive} | {r.false_verified} | {rate:.3f} "
                     f"({r.interval[0]:.3f}–{r.interval[1]:.3f}) | "
                     f"{'yes' if r.calibrated else '**no**'} | {r.median_runs:g} |")
    return "\n".join(lines)


def cost_markdown(rows: Sequence[CostRow]) -> str:
    """The cost table."""
    lines = ["| world | method | trials | Verified / Falsified / Inconclusive | wrong | median "
             "runs to verdict | most runs |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        v = r.verdicts
        lines.append(f"| {r.world} | {r.method} | {r.trials} | {v['VERIFIED']} / "
                     f"{v['FALSIFIED']} / {v['INCONCLUSIVE']} | {r.wrong} | {r.median_runs:g} | "
                     f"{r.max_runs} |")
    return "\n".join(lines)


Progress = Callable[[str], None]
