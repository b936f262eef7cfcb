"""The falsification benchmark: the bench's candidate search against the field's
optimisers, on the same simulations (ARCH-COMP style).

A *problem* is a flawed CA variant (``bcmpc_ca.core.variants``, docs/flaws.md)
on a scenario with all its parameters swept on continuous ranges, and one
requirement with a known failure there. Every method searches the same
simulator (the direct backend, ``orchestration/direct.py``) for a run whose
robustness of that requirement is < 0, within a budget of simulations, from
each of several seeds:

- ``bench``: the candidate search (``search/falsifier.py``) with its
  campaign defaults (uniform share 0.25, κ = 2, σ = 0.5, length scales one
  fifth of each range);
- ``random``: independent uniform draws (``numpy`` generator of the seed);
- ``sobol``: a scrambled Sobol sequence (``scipy.stats.qmc``, seeded);
- ``cma``: CMA-ES (``cma``, Hansen's reference implementation) on the unit
  cube with bounds, σ₀ = 0.3, default population, a uniform random start;
- ``psy-taliro``: PSY-TaLiRo's dual annealing (``staliro.optimizers.
  DualAnnealing``: scipy's generalized simulated annealing without local
  search), run through ``staliro.staliro`` with the requirement's robustness
  as its cost function (its seed is ours + 1: PSY-TaLiRo takes seeds > 0).

Per problem and method: the falsification rate over the seeds and the mean
and median simulations to the first counterexample of the successful
trials. Every simulation is cached on disk per (scenario, variant, code),
keyed by its exact parameter values, so the study resumes where it stopped
and the random and Sobol trials share their runs across a problem's
requirements; the code is the CA variant's, simulator's and monitor's
sources and the scenario file (``orchestration/provenance.py``), so a change
to any of them starts a new cache instead of reusing old robustness.
A peer that keeps asking after its counterexample is answered from the cache
or with its last value; only simulations up to the first counterexample
count.
"""
from __future__ import annotations

import hashlib
import json
import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.stats import qmc

from ..orchestration.direct import simulate
from ..orchestration.provenance import ca_identity, source_digest
from ..search.case import CaseDefinition, ParameterRange
from ..search.falsifier import Falsifier
from ..search.verifier import Verdict

#: The methods, in table order.
METHODS = ("bench", "random", "sobol", "cma", "psy-taliro")
REQUIREMENTS = ("safety", "mission", "colreg")


@dataclass(frozen=True)
class Problem:
    """A (variant, scenario, requirement) with every parameter of ``ranges``
    ((name, low, high, unit) continuous) swept and ``fixed`` ((name, value)) held."""

    scenario: str
    variant: str
    requirement: str
    ranges: tuple[tuple[str, float, float, str], ...]
    fixed: tuple[tuple[str, float], ...] = ()

    @property
    def name(self) -> str:
        return f"{self.scenario}/{self.variant}/{self.requirement}"

    @property
    def ca(self) -> str:
        return "bcmpc" if self.variant == "bcmpc" else f"bcmpc:{self.variant}"

    def case(self) -> CaseDefinition:
        """The case the bench searches: continuous ranges, ℓ one fifth of each."""
        return CaseDefinition(
            self.scenario.replace("_headon_maneuver", ""), self.scenario,
            tuple(ParameterRange(name, low, high, None, (high - low) / 5, unit)
                  for name, low, high, unit in self.ranges), dict(self.fixed), REQUIREMENTS)


@dataclass(frozen=True)
class Trial:
    """One search: ``first`` the simulations up to and including the first
    counterexample (None: none within the budget), ``robustness`` its value."""

    method: str
    seed: int
    first: int | None
    robustness: float | None


class Simulator:
    """The direct backend for one (scenario, variant), cached on disk (JSONL, one file
    per version of the code: module docstring).

    ``robustness(values)`` [units, in the problem's range order] gives every
    requirement's robustness of that run (None for an invalid run).
    """

    def __init__(self, problem: Problem, cache_dir: Path) -> None:
        from stl_monitor.core.requirements import requirements_from_spec
        from vessel_sim.core import SCENARIOS

        self.problem = problem
        self._spec = SCENARIOS[problem.scenario]
        self._requirements = requirements_from_spec(list(REQUIREMENTS))
        cache_dir.mkdir(parents=True, exist_ok=True)
        code = hashlib.sha256("\0".join((
            ca_identity(problem.ca, None) or "", source_digest("vessel_sim", "stl_monitor"),
            SCENARIOS.path(problem.scenario).read_text(encoding="utf-8"),
        )).encode("utf-8")).hexdigest()[:12]
        self.path = cache_dir / f"{problem.scenario}-{problem.variant}-{code}.jsonl"
        self._cache: dict[tuple[float, ...], dict[str, float] | None] = {}
        if self.path.is_file():
            for line in self.path.read_text().splitlines():
                if line.strip():
                    row = json.loads(line)
                    self._cache[tuple(row["x"])] = row["robustness"]
        self.simulated = 0
        self.cpu_seconds = 0.0

    def robustness(self, values: Sequence[float]) -> dict[str, float] | None:
        key = tuple(float(v) for v in values)
        if key not in self._cache:
            names = [name for name, *_ in self.problem.ranges]
            parameters = self._spec.with_defaults({**dict(self.problem.fixed),
                                                   **dict(zip(names, key))})
            started = time.process_time()
            result = simulate(self.problem.scenario, parameters, self._requirements,
                              ca=self.problem.ca)
            self.cpu_seconds += time.process_time() - started
            self.simulated += 1
            value = dict(result.robustness) if result.valid else None
            self._cache[key] = value
            with self.path.open("a") as cache:
                cache.write(json.dumps({"x": list(key), "robustness": value}) + "\n")
        return self._cache[key]


class Objective:
    """One problem's objective for one trial: the requirement's robustness at a point
    of the unit cube or of the parameter box, counting simulations to the first
    counterexample; an invalid run costs 1 (the largest robustness)."""

    def __init__(self, problem: Problem, simulator: Simulator, budget: int) -> None:
        self.problem = problem
        self.simulator = simulator
        self.budget = budget
        self.lows = np.array([low for _, low, _, _ in problem.ranges])
        self.spans = np.array([high - low for _, low, high, _ in problem.ranges])
        self.calls = 0
        self.first: int | None = None
        self.found: float | None = None

    @property
    def done(self) -> bool:
        return self.first is not None or self.calls >= self.budget

    def at_unit(self, unit: Sequence[float]) -> float:
        return self(self.lows + np.clip(np.asarray(unit, dtype=float), 0.0, 1.0) * self.spans)

    def __call__(self, values: Sequence[float]) -> float:
        """The robustness at ``values`` [units]; after the counterexample or the
        budget, the last answer without a simulation (peers that cannot stop)."""
        if self.done:
            return -1.0 if self.first is not None else 1.0
        values = np.clip(np.asarray(values, dtype=float), self.lows, self.lows + self.spans)
        self.calls += 1
        robustness = self.simulator.robustness(values)
        value = 1.0 if robustness is None else float(robustness[self.problem.requirement])
        if value < 0 and self.first is None:
            self.first, self.found = self.calls, value
        return value

    def trial(self, method: str, seed: int) -> Trial:
        return Trial(method, seed, self.first, self.found)


def run_bench(objective: Objective, seed: int) -> None:
    falsifier = Falsifier(objective.problem.case(), objective.problem.requirement,
                          budget=objective.budget, seed=seed)
    names = [name for name, *_ in objective.problem.ranges]
    while falsifier.verdict is Verdict.RUNNING and not objective.done:
        point = falsifier.ask()
        robustness = objective([point[name] for name in names])
        falsifier.tell(point, robustness)


def run_random(objective: Objective, seed: int) -> None:
    rng = np.random.default_rng(seed)
    while not objective.done:
        objective.at_unit(rng.random(len(objective.lows)))


def run_sobol(objective: Objective, seed: int) -> None:
    sequence = qmc.Sobol(len(objective.lows), scramble=True, seed=np.random.default_rng(seed))
    while not objective.done:
        objective.at_unit(sequence.random(1)[0])


def run_cma(objective: Objective, seed: int) -> None:
    import cma

    start = np.random.default_rng(seed).random(len(objective.lows))
    strategy = cma.CMAEvolutionStrategy(start, 0.3, {"bounds": [0.0, 1.0], "seed": seed + 1,
                                                     "verbose": -9})
    while not objective.done:
        candidates = strategy.ask()
        strategy.tell(candidates, [objective.at_unit(x) for x in candidates])


def run_psy_taliro(objective: Objective, seed: int) -> None:
    from staliro import TestOptions, costfunc, staliro
    from staliro.optimizers import DualAnnealing

    names = [name for name, *_ in objective.problem.ranges]

    @costfunc
    def cost(inputs) -> float:  # the requirement's robustness, PSY-TaLiRo's cost to minimise
        return objective([inputs.static[name] for name in names])

    options = TestOptions(static_inputs={name: (low, high) for name, low, high, _
                                         in objective.problem.ranges},
                          iterations=objective.budget, runs=1, seed=seed + 1)  # seeds > 0
    staliro(cost, DualAnnealing(min_cost=0.0), options)


RUNNERS: dict[str, Callable[[Objective, int], None]] = {
    "bench": run_bench, "random": run_random, "sobol": run_sobol, "cma": run_cma,
    "psy-taliro": run_psy_taliro}


def run_trial(problem: Problem, method: str, seed: int, budget: int, simulator: Simulator
              ) -> Trial:
    """One method's search of ``problem`` from ``seed`` within ``budget`` simulations."""
    objective = Objective(problem, simulator, budget)
    RUNNERS[method](objective, seed)
    return objective.trial(method, seed)


@dataclass(frozen=True)
class Row:
    """One method on one problem: its trials."""

    problem: Problem
    method: str
    trials: tuple[Trial, ...]

    @property
    def found(self) -> list[int]:
        return [t.first for t in self.trials if t.first is not None]

    @property
    def rate(self) -> str:
        return f"{len(self.found)}/{len(self.trials)}"

    @property
    def mean(self) -> float:
        return statistics.fmean(self.found) if self.found else math.nan

    @property
    def median(self) -> float:
        return statistics.median(self.found) if self.found else math.nan


def run_study(problems: Sequence[Problem], seeds: Sequence[int], budget: int, cache_dir: Path,
              methods: Sequence[str] = METHODS,
              progress: Callable[[str], None] = lambda line: None) -> list[Row]:
    """Every method on every problem from every seed (resumable: the cache)."""
    rows = []
    simulators: dict[tuple[str, str], Simulator] = {}
    for problem in problems:
        key = (problem.scenario, problem.variant)
        simulator = simulators.setdefault(key, Simulator(problem, cache_dir))
        for method in methods:
            trials = []
            for seed in seeds:
                before = simulator.simulated
                trials.append(run_trial(problem, method, seed, budget, simulator))
                progress(f"{problem.name} {method} seed {seed}: "
                         f"{trials[-1].first if trials[-1].first else 'none'} "
                         f"({simulator.simulated - before} new simulations, "
                         f"{simulator.cpu_seconds:.0f} CPU s in this process)")
            rows.append(Row(problem, method, tuple(trials)))
    return rows


def _number(value: float) -> str:
    return "—" if math.isnan(value) else f"{value:.1f}"


def table(rows: Sequence[Row]) -> list[str]:
    """The Markdown table: one line per problem and method."""
    lines = ["| problem | dims | method | falsified | mean sims | median sims |",
             "|---|---|---|---|---|---|"]
    for row in rows:
        lines.append(f"| {row.problem.name} | {len(row.problem.ranges)} | {row.method} | "
                     f"{row.rate} | {_number(row.mean)} | {_number(row.median)} |")
    return lines


def verdict(rows: Sequence[Row]) -> list[str]:
    """The targets, checked per problem: the bench's rate at least every peer's and,
    where every method falsifies in at least one seed, in the medians of simulations
    to the first counterexample, 3x fewer than random and fewer than CMA-ES and
    PSY-TaLiRo."""
    lines = []
    for problem in dict.fromkeys(row.problem for row in rows):
        mine = {row.method: row for row in rows if row.problem == problem}
        bench = mine.get("bench")
        if bench is None:
            continue
        rate_ok = all(len(bench.found) >= len(row.found) for row in mine.values())
        every = all(row.found for row in mine.values())
        text = [f"rate {'>=' if rate_ok else '<'} every peer's"]
        if every:
            for peer, factor in (("random", 3.0), ("cma", 1.0), ("psy-taliro", 1.0)):
                if peer in mine:
                    ok = bench.median * factor <= mine[peer].median if factor > 1 else \
                        bench.median < mine[peer].median
                    text.append(f"median vs {peer}: {_number(bench.median)} vs "
                                f"{_number(mine[peer].median)} ({'met' if ok else 'missed'})")
        lines.append(f"- {problem.name}: " + "; ".join(text))
    return lines
