"""The falsification study: how fast each search method finds a known flaw.

For a CA system with a known flaw (``bcmpc_ca.core.variants``,
docs/flaws.md) the ground truth of a case says where every requirement
fails. On that landscape (looked up, never re-simulated, as in
:mod:`test_manager.studies.study`) each method searches for a
counterexample:

- ``gp`` — Algorithm 1 in the paper's separate protocol with the
  campaign's GP settings (:func:`~test_manager.studies.study.run_gp`);
- ``raster``, ``random``, ``lhs+random`` — the brute-force orders of
  :mod:`test_manager.studies.study`.

Per pair (CA system × case × requirement) and method it reports the
simulations to the first counterexample over the seeds (median, range; a
search that ends without one counts as never finding it: ∞), the fraction
of seeds that find one within :data:`WITHIN` simulations, and the number of
**false Verified** verdicts: VERIFIED on a pair whose ground truth has a
grid point with ρ < 0. Brute force cannot give one (it claims Verified only
after visiting every point); the GP could, if its model vouched for a
failure region it never sampled. The failure region's size is the number
of valid grid points with ρ < 0.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..search.verifier import Verdict
from . import study
from .ground_truth import GroundTruth

#: Budgets at which the rate of finding a counterexample is reported.
WITHIN = (50, 100, 300)

#: The methods, in table order.
METHODS = ("gp", "raster", "random", "lhs+random")


@dataclass(frozen=True)
class FindSummary:
    """One method's searches of one pair.

    ``to_find`` the simulations to the first counterexample per search
    (``inf`` for one that ended without), ``verdicts`` counts per verdict
    name, ``false_verified`` the VERIFIED verdicts on a falsifiable pair.
    """

    method: str
    to_find: tuple[float, ...]
    verdicts: Mapping[str, int]
    false_verified: int

    @property
    def n_runs(self) -> int:
        return len(self.to_find)

    @property
    def found(self) -> int:
        """Searches that found a counterexample."""
        return int(np.isfinite(self.to_find).sum())

    @property
    def median(self) -> float:
        """Median simulations to the first counterexample (``inf`` if most never find one)."""
        return float(np.median(self.to_find))

    def within(self, simulations: int) -> float:
        """Fraction of searches with a counterexample within ``simulations``."""
        return float(np.mean(np.asarray(self.to_find) <= simulations))


@dataclass(frozen=True)
class FlawPair:
    """The study of one CA system × case × requirement.

    ``n_failing`` valid grid points with ρ < 0 out of ``n_points``;
    ``verified_sims`` the GP's simulations to verdict per seed (what it
    costs to *verify* a pair that holds); ``methods`` in :data:`METHODS` order.
    """

    ca: str
    case: str
    requirement: str
    n_points: int
    n_failing: int
    truth_verdict: Verdict
    methods: tuple[FindSummary, ...]
    verified_sims: tuple[int, ...]
    gp_counterexample: int | None  # the headline seed's, a flat grid index

    @property
    def falsifiable(self) -> bool:
        return self.n_failing > 0

    @property
    def share(self) -> float:
        """Failing share of the grid [-]."""
        return self.n_failing / self.n_points

    @property
    def random_expected(self) -> float:
        """Expected simulations to the first hit of a uniformly random order: (N + 1)/(K + 1)."""
        return (self.n_points + 1) / (self.n_failing + 1) if self.falsifiable else math.inf

    def method(self, name: str) -> FindSummary:
        return next(m for m in self.methods if m.method == name)


def summarize(runs: Sequence[study.SearchRun], falsifiable: bool) -> FindSummary:
    """Summary of one method's ``runs`` on a pair (``falsifiable``: it has a failing point)."""
    names = [r.verdict.name for r in runs]
    return FindSummary(
        method=runs[0].method,
        to_find=tuple(float(r.simulations) if r.verdict is Verdict.FALSIFIED else math.inf
                      for r in runs),
        verdicts={name: names.count(name) for name in sorted(set(names))},
        false_verified=sum(falsifiable and r.verdict is Verdict.VERIFIED for r in runs))


def study_pair(truth: GroundTruth, requirement: str, config: study.StudySettings,
               ca: str) -> FlawPair:
    """Every method of :data:`METHODS` on ``requirement`` of ``truth`` (CA system ``ca``)
    over ``config.seeds``."""
    pair = study.pair_truth(truth, requirement)
    case = truth.case
    gp = [study.run_gp(truth, [requirement], mode="separate", settings=config.settings,
                       seed=seed, budget=config.budget).runs[requirement]
          for seed in config.seeds]
    runs = {"gp": gp,
            "raster": [study.run_order(pair, study.raster_order(case), "raster", None)],
            "random": [study.run_order(pair, study.random_order(case, s), "random", s)
                       for s in config.seeds],
            "lhs+random": [study.run_order(pair, study.lhs_then_random_order(case, s, config.n_lhs),
                                           "lhs+random", s) for s in config.seeds]}
    headline = gp[config.seeds.index(config.seed)]
    return FlawPair(ca, case.name, requirement, case.n_points, int(pair.violating.size),
                    pair.verdict, tuple(summarize(runs[m], pair.falsifiable) for m in METHODS),
                    tuple(r.simulations for r in gp), headline.counterexample)


def study_truth(truth: GroundTruth, config: study.StudySettings, ca: str,
                requirements: Sequence[str] | None = None) -> list[FlawPair]:
    """:func:`study_pair` for every requirement of ``truth`` (or ``requirements``)."""
    return [study_pair(truth, r, config, ca) for r in (requirements or truth.requirements)]


# --- tables ------------------------------------------------------------------------------

def _count(value: float) -> str:
    return "∞" if math.isinf(value) else f"{value:g}"


def _median_range(summary: FindSummary) -> str:
    if summary.n_runs == 1:
        return _count(summary.to_find[0])
    low, high = min(summary.to_find), max(summary.to_find)
    return f"{_count(summary.median)} [{_count(low)}–{_count(high)}]"


def _rates(summary: FindSummary) -> str:
    return " / ".join(f"{summary.within(m):.2f}" for m in WITHIN)


def _label(pair: FlawPair) -> str:
    return pair.ca.split(":", 1)[-1]


def falsifiable_table(pairs: Sequence[FlawPair]) -> str:
    """One row per falsifiable pair: region size, every method's simulations to the
    first counterexample (median [range]; found within :data:`WITHIN`), random's
    expected number and false Verified."""
    within = "/".join(map(str, WITHIN))
    header = (["variant", "case", "requirement", "failing points (% of grid)"]
              + [f"{m}: sims to 1st cex, median [range]; found ≤ {within}" if m != "raster"
                 else "raster: sims to 1st cex" for m in METHODS]
              + ["random: expected sims (N+1)/(K+1)", "random expected / gp median",
                 "false Verified (gp)"])
    rows = []
    for pair in pairs:
        if not pair.falsifiable:
            continue
        row = [_label(pair), pair.case, pair.requirement,
               f"{pair.n_failing}/{pair.n_points} ({100 * pair.share:.1f} %)"]
        for method in METHODS:
            summary = pair.method(method)
            row.append(_median_range(summary) if method == "raster"
                       else f"{_median_range(summary)}; {_rates(summary)}")
        gp = pair.method("gp")
        row += [f"{pair.random_expected:.1f}",
                "—" if math.isinf(gp.median) else f"{pair.random_expected / gp.median:.1f}",
                f"{gp.false_verified}/{gp.n_runs}"]
        rows.append(row)
    return study._table(header, rows)


def holding_table(pairs: Sequence[FlawPair]) -> str:
    """The pairs with no failing grid point: the GP's verdicts and simulations to verdict."""
    rows = []
    for pair in pairs:
        if pair.falsifiable:
            continue
        gp = pair.method("gp")
        sims = np.array(pair.verified_sims)
        rows.append([_label(pair), pair.case, pair.requirement, pair.n_points,
                     pair.truth_verdict.name,
                     ", ".join(f"{name} {count}/{gp.n_runs}" for name, count in gp.verdicts.items()),
                     f"{np.median(sims):g} [{sims.min()}–{sims.max()}]"])
    if not rows:
        return "Every pair studied has a failing grid point."
    return study._table(["variant", "case", "requirement", "grid points", "ground truth",
                         "gp verdicts", "gp sims to verdict, median [range]"], rows)


def narrowest(pairs: Sequence[FlawPair]) -> FlawPair | None:
    """The falsifiable pair with the smallest failing share (ties: first)."""
    falsifiable = [p for p in pairs if p.falsifiable]
    return min(falsifiable, key=lambda p: p.share) if falsifiable else None


def render(pairs: Sequence[FlawPair], config: study.StudySettings) -> str:
    """The study's tables and its headline sentences as Markdown."""
    false_verified = sum(m.false_verified for p in pairs for m in p.methods)
    runs = sum(p.method("gp").n_runs for p in pairs)
    s = config.settings
    parts = [
        f"GP: the campaign's settings ({s.describe()}), separate protocol, budget "
        f"{config.budget}; {len(config.seeds)} seeds ({config.seeds[0]}…{config.seeds[-1]}) for "
        f"the GP, random and lhs+random ({config.n_lhs} LHS points, then random); raster is "
        f"deterministic. A search that ends without a counterexample counts as ∞.",
        f"**False Verified across the whole study: {false_verified}** "
        f"(of {runs} GP searches on {len(pairs)} pairs).",
        "#### Pairs with a failure region", falsifiable_table(pairs)]
    narrow = narrowest(pairs)
    if narrow is not None:
        gp = narrow.method("gp")
        ratio = ("it finds none in most seeds" if math.isinf(gp.median)
                 else f"random's expected number is {narrow.random_expected:.1f}, "
                      f"{narrow.random_expected / gp.median:.1f} times the GP's median")
        parts.append(f"Narrowest region: {_label(narrow)} / {narrow.case} / {narrow.requirement}, "
                     f"{narrow.n_failing} of {narrow.n_points} points "
                     f"({100 * narrow.share:.2f} %). The GP's median simulations to the first "
                     f"counterexample is {_count(gp.median)}: {ratio}.")
    parts += ["#### Pairs that hold (no grid point fails): what the GP verifier costs there",
              holding_table(pairs)]
    return "\n\n".join(parts) + "\n"


__all__ = ["FindSummary", "FlawPair", "METHODS", "WITHIN", "narrowest", "render", "study_pair",
           "study_truth", "summarize"]
