"""The paper's case study on a ground truth: Algorithm 1 against brute force.

Every search method here is run on a :class:`~test_manager.studies.ground_truth.GroundTruth`
instead of a simulator: a point's robustness is looked up, never
re-simulated, so all methods face exactly the same robustness landscape
and a study of thousands of searches takes seconds.

Methods, per case x requirement pair:

- ``gp`` — Algorithm 1 (:class:`~test_manager.search.campaign_search.CampaignVerifier`
  in the paper's *separate* protocol, the campaign's GP settings). Its LHS
  seeds depend on the seed, so it is run for every seed; the campaign's own
  seed is the headline run.
- ``raster`` — exhaustive grid in flat grid order (first parameter slowest,
  :attr:`CaseDefinition.grid`); deterministic.
- ``random`` — the grid in a uniformly random order (a permutation).
- ``lhs+random`` — ``n_lhs`` Latin-hypercube points snapped to the grid
  (:func:`~test_manager.search.verifier.latin_hypercube_seeds`), then the rest
  in a random order.

A brute-force order stops at its first point with ρ < 0 (Falsified) and
otherwise has to visit **every** point before it can claim Verified: it has
no model to vouch for unvisited points. An invalid run costs one simulation
and gives no observation; an exhaustive search that met one can only end
Inconclusive (its claim would not cover all of P). The GP search handles an
invalid run as a campaign does (asked again, excluded after two).

"Simulations to verdict" counts every simulation run for that requirement
until its verdict (invalid ones too). Random choices use
``numpy.random.default_rng((seed, stream))`` with a fixed stream number per
method, so every method's randomness is independent and reproducible.

:func:`compare_modes` counts the simulations that settle all requirements
of a case in the *shared* mode (one simulation feeds every requirement's
GP) against the paper's *separate* protocol.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from ..search.campaign_search import CampaignVerifier, Mode
from ..search.case import CaseDefinition
from ..search.validation import NormalizedErrors, cross_validation_errors, reference_errors
from ..search.verifier import GPSettings, Verdict, VerifierState, latin_hypercube_seeds
from .ground_truth import GroundTruth

#: Budgets at which the rate of finding a counterexample is reported.
FIND_WITHIN = (50, 100, 300, 1000)

#: Independent random streams per method (second element of the rng seed).
_STREAMS = {"random": 1, "lhs+random": 2}

#: The paper's headline results (their simulator, their BC-MPC; REFERENCE.md).
PAPER_RESULTS: Mapping[tuple[str, str], tuple[str, int, str]] = {
    ("case1", "safety"): ("VERIFIED", 27, "min robustness 0.6"),
    ("case1", "mission"): ("FALSIFIED", 10, "at θ = 130 deg (deadlock, intercepted)"),
    ("case1", "colreg"): ("VERIFIED", 27, ""),
    ("case2", "safety"): ("FALSIFIED", 273, "at U = 18 m/s, θ = -24 deg (ρ = -0.38); "
                                            "5 of 2501 grid points violate"),
    ("case2", "mission"): ("VERIFIED", 267, "min observed robustness 0.29"),
    ("case2", "colreg"): ("FALSIFIED", 5, ""),
}

#: The paper's normalised-error validation (eq. 24): mean, std.
PAPER_VALIDATION: Mapping[tuple[str, str], tuple[float, float]] = {
    ("case1", "safety"): (-0.036, 0.59),
    ("case2", "mission"): (-0.032, 0.71),
}


class StudyError(ValueError):
    """Bad study input: an unknown requirement or method, bad seeds or settings."""


@dataclass(frozen=True)
class PairTruth:
    """What the ground truth says about one requirement of one case.

    ``values`` (n_points,) [-] NaN at invalid points; ``violating`` the flat
    indices with ρ < 0; ``verdict`` FALSIFIED if any, else VERIFIED if every
    point is valid, else INCONCLUSIVE.
    """

    case: str
    requirement: str
    n_points: int
    values: np.ndarray
    valid: np.ndarray
    violating: np.ndarray
    minimum: float
    argmin: int
    verdict: Verdict

    @property
    def falsifiable(self) -> bool:
        """True when some grid point violates the requirement."""
        return self.violating.size > 0


def pair_truth(truth: GroundTruth, requirement: str) -> PairTruth:
    """The ground truth of ``requirement`` (complete ground truths only)."""
    if not truth.complete:
        raise StudyError(f"ground truth of {truth.case.name!r} is incomplete "
                         f"({int(truth.done.sum())} of {truth.case.n_points} points)")
    values = truth.values(requirement)
    violating = np.flatnonzero(truth.valid & (np.nan_to_num(values, nan=np.inf) < 0))
    if violating.size:
        verdict = Verdict.FALSIFIED
    elif truth.valid.all():
        verdict = Verdict.VERIFIED
    else:
        verdict = Verdict.INCONCLUSIVE
    argmin = int(np.nanargmin(values)) if truth.valid.any() else -1
    return PairTruth(truth.case.name, requirement, truth.case.n_points, values,
                     truth.valid.copy(), violating,
                     float(values[argmin]) if argmin >= 0 else float("nan"), argmin, verdict)


def stricter(truth: GroundTruth, requirement: str, margin: float, name: str) -> GroundTruth:
    """A what-if ground truth: ``requirement`` with its robustness lowered by ``margin`` [-],
    as the single requirement ``name``.

    For a requirement □(s ≥ c) normalised by ν this is the requirement
    □(s ≥ c + margin·ν): exact wherever the original robustness is below 1
    (not saturated), a lower bound where it is saturated; the sign, and so
    every verdict of a brute-force search, is exact everywhere. For
    ``safety`` (c = ``D_MIN`` = 50 m, ν = 100 m, both from
    ``stl_monitor.core.requirements``) a margin of 0.1 is a 60 m safety distance.
    """
    if not np.isfinite(margin) or margin <= 0:
        raise StudyError(f"margin must be a finite number > 0, got {margin!r}")
    values = truth.values(requirement) - margin
    case = dataclasses.replace(truth.case, requirements=(name,))
    metadata = {**truth.metadata, "derived": f"{requirement} - {margin:g}"}
    return GroundTruth(case, (name,), values[None, :], truth.valid, truth.done,
                       truth.end_reason, truth.samples, metadata)


@dataclass(frozen=True)
class SearchRun:
    """One search of one method on one pair.

    ``simulations`` until the verdict (invalid runs included); ``seed`` None
    for a deterministic method; ``counterexample`` the flat index that
    falsified, or None.
    """

    method: str
    seed: int | None
    verdict: Verdict
    simulations: int
    counterexample: int | None


def raster_order(case: CaseDefinition) -> np.ndarray:
    """Flat grid order (first parameter slowest)."""
    return np.arange(case.n_points)


def random_order(case: CaseDefinition, seed: int) -> np.ndarray:
    """A uniformly random permutation of the grid."""
    return np.random.default_rng((seed, _STREAMS["random"])).permutation(case.n_points)


def lhs_then_random_order(case: CaseDefinition, seed: int, n_lhs: int) -> np.ndarray:
    """``n_lhs`` LHS points snapped to the grid, then the others in random order."""
    rng = np.random.default_rng((seed, _STREAMS["lhs+random"]))
    first = latin_hypercube_seeds(case, n_lhs, rng)
    rest = np.setdiff1d(np.arange(case.n_points), first)
    return np.concatenate([first, rng.permutation(rest)])


def run_order(pair: PairTruth, order: np.ndarray, method: str, seed: int | None) -> SearchRun:
    """A brute-force search visiting ``order`` (flat indices, a permutation of the grid)."""
    order = np.asarray(order)
    if order.shape != (pair.n_points,) or not np.array_equal(np.sort(order),
                                                             np.arange(pair.n_points)):
        raise StudyError(f"order for {method!r} must be a permutation of the {pair.n_points} "
                         f"grid points of {pair.case!r}")
    hits = np.isin(order, pair.violating)
    if hits.any():
        position = int(np.argmax(hits))
        return SearchRun(method, seed, Verdict.FALSIFIED, position + 1, int(order[position]))
    verdict = Verdict.VERIFIED if pair.valid.all() else Verdict.INCONCLUSIVE
    return SearchRun(method, seed, verdict, pair.n_points, None)


@dataclass(frozen=True)
class CaseSearch:
    """A GP search of a whole case in one mode (see :func:`run_gp`).

    Per requirement: ``runs`` (a :class:`SearchRun` each, method ``gp`` or
    ``gp-shared``) and ``states`` (the final verifier state); ``simulations``
    the case's total; ``verifier`` the CampaignVerifier (for models and
    validation; it holds the posterior caches, so drop it when done).
    """

    mode: Mode
    seed: int
    simulations: int
    runs: Mapping[str, SearchRun]
    states: Mapping[str, VerifierState]
    verifier: CampaignVerifier


def run_gp(truth: GroundTruth, requirements: Sequence[str], *, mode: Mode,
           settings: GPSettings, seed: int, budget: int, method: str = "gp") -> CaseSearch:
    """Algorithm 1 on the ground truth for ``requirements`` of its case, in ``mode``.

    Every asked point's robustness is looked up in ``truth`` for all the
    run's requirements (an invalid point is told as invalid).
    """
    unknown = [r for r in requirements if r not in truth.requirements]
    if unknown or not requirements:
        raise StudyError(f"requirements {list(requirements)} must be a non-empty subset of the "
                         f"ground truth's {list(truth.requirements)}")
    case = dataclasses.replace(truth.case, requirements=tuple(requirements))
    verifier = CampaignVerifier(case, mode=mode, budget=budget, seed=seed, settings=settings)
    spent = dict.fromkeys(requirements, 0)
    decided: dict[str, int] = {}
    simulations = 0
    while (ask := verifier.ask()) is not None:
        index = case.index_of(ask.point)
        simulations += 1
        for requirement in ask.requirements:
            spent[requirement] += 1
        if truth.valid[index]:
            verifier.tell(ask.point, {r: float(truth.values(r)[index]) for r in ask.requirements})
        else:
            verifier.tell_invalid(ask.point, "invalid in the ground truth")
        for requirement, single in verifier.verifiers.items():
            if requirement not in decided and single.verdict is not Verdict.RUNNING:
                decided[requirement] = spent[requirement]
    states = verifier.states
    runs = {r: SearchRun(method, seed, states[r].verdict, decided[r],
                         None if states[r].counterexample is None
                         else states[r].counterexample.index)
            for r in requirements}
    return CaseSearch(mode, seed, simulations, runs, states, verifier)


@dataclass(frozen=True)
class MethodSummary:
    """A method's searches of one pair over seeds.

    ``verdicts`` counts per verdict name; ``median``/``low``/``high`` of the
    simulations to verdict; ``find_rate`` the fraction of searches with a
    counterexample within each of :data:`FIND_WITHIN` simulations;
    ``correct`` the fraction whose verdict equals the ground truth's;
    ``exact_find_rate``/``exact_mean`` the closed-form values for a uniformly
    random order (hypergeometric), else None.
    """

    method: str
    n_runs: int
    verdicts: Mapping[str, int]
    median: float
    low: int
    high: int
    find_rate: Mapping[int, float]
    correct: float
    exact_find_rate: Mapping[int, float] | None = None
    exact_mean: float | None = None


def random_find_probability(n_points: int, n_violating: int, simulations: int) -> float:
    """P(a uniformly random order hits one of ``n_violating`` of ``n_points`` within
    ``simulations``) = 1 − C(N−K, m)/C(N, m)."""
    m = min(simulations, n_points)
    return float(1.0 - stats.hypergeom.pmf(0, n_points, n_violating, m))


def summarize(runs: Sequence[SearchRun], pair: PairTruth) -> MethodSummary:
    """Summary of one method's ``runs`` on ``pair``."""
    if not runs or len({r.method for r in runs}) != 1:
        raise StudyError(f"summarize needs runs of one method, got "
                         f"{sorted({r.method for r in runs})}")
    sims = np.array([r.simulations for r in runs])
    names = [r.verdict.name for r in runs]
    found = np.array([r.verdict is Verdict.FALSIFIED for r in runs])
    exact_rate = exact_mean = None
    if runs[0].method == "random" and pair.falsifiable:
        exact_rate = {m: random_find_probability(pair.n_points, pair.violating.size, m)
                      for m in FIND_WITHIN}
        exact_mean = (pair.n_points + 1) / (pair.violating.size + 1)
    return MethodSummary(
        method=runs[0].method, n_runs=len(runs),
        verdicts={name: names.count(name) for name in sorted(set(names))},
        median=float(np.median(sims)), low=int(sims.min()), high=int(sims.max()),
        find_rate={m: float(np.mean(found & (sims <= m))) for m in FIND_WITHIN},
        correct=float(np.mean([r.verdict is pair.verdict for r in runs])),
        exact_find_rate=exact_rate, exact_mean=exact_mean)


@dataclass(frozen=True)
class Validation:
    """Normalised errors (eq. 24) of a GP: against the ground truth and by k-fold CV."""

    reference: NormalizedErrors
    cross_validation: NormalizedErrors | None
    folds: int


def validate(search: CaseSearch, truth: GroundTruth, requirement: str, *,
             folds: int = 5) -> Validation:
    """Validate the GP of ``requirement`` in ``search`` against every valid grid point
    of ``truth``, and by ``folds``-fold cross-validation of its observations
    (None with fewer observations than folds)."""
    verifier = search.verifier.verifiers[requirement]
    model = verifier.model()
    valid = truth.valid
    reference = reference_errors(model, truth.case.grid[valid], truth.values(requirement)[valid])
    points, robustness = verifier.observed()
    cv = (cross_validation_errors(model, points, robustness, k=folds)
          if robustness.size >= max(folds, 2) else None)
    return Validation(reference, cv, folds)


@dataclass(frozen=True)
class PairStudy:
    """Everything the study found for one pair."""

    truth: PairTruth
    headline: SearchRun
    headline_state: VerifierState
    methods: tuple[MethodSummary, ...]
    validation: Validation | None


@dataclass(frozen=True)
class ModeComparison:
    """Simulations to settle all requirements of a case: shared against separate.

    ``separate``/``shared`` are the headline seed's totals, ``*_median`` over
    seeds; ``verdicts`` per mode and requirement (headline seed).
    """

    case: str
    separate: int
    shared: int
    separate_median: float
    shared_median: float
    n_seeds: int
    verdicts: Mapping[str, Mapping[str, str]]
    per_requirement: Mapping[str, Mapping[str, int]]


@dataclass(frozen=True)
class StudySettings:
    """How the study runs: GP ``settings`` (the campaign's), the campaign ``seed``
    (headline), ``seeds`` for everything random, ``budget`` per search,
    ``n_lhs`` LHS points of the LHS variants, ``folds`` of the CV."""

    settings: GPSettings
    seed: int
    seeds: tuple[int, ...]
    budget: int
    n_lhs: int = 10
    folds: int = 5

    def __post_init__(self) -> None:
        if not self.seeds or len(set(self.seeds)) != len(self.seeds) or self.seed not in self.seeds:
            raise StudyError(f"seeds must be distinct and include the headline seed {self.seed}, "
                             f"got {list(self.seeds)}")
        if self.n_lhs < 1 or self.folds < 2 or self.budget < 1:
            raise StudyError(f"need n_lhs >= 1, folds >= 2, budget >= 1; got {self.n_lhs}, "
                             f"{self.folds}, {self.budget}")


@dataclass(frozen=True)
class CaseStudy:
    """The study of one case: a :class:`PairStudy` per requirement and the mode comparison."""

    case: str
    n_points: int
    pairs: tuple[PairStudy, ...]
    modes: ModeComparison


def study_case(truth: GroundTruth, requirements: Sequence[str],
               config: StudySettings) -> CaseStudy:
    """Run every method on every pair of ``truth``'s case, and the mode comparison."""
    case = truth.case
    pairs = {r: pair_truth(truth, r) for r in requirements}
    lhs_settings = dataclasses.replace(config.settings, n_seed=min(config.n_lhs, case.n_points))
    gp_runs: dict[str, dict[str, list[SearchRun]]] = {
        name: {r: [] for r in requirements} for name in ("gp", f"gp-lhs{config.n_lhs}")}
    totals: dict[str, list[int]] = {"separate": [], "shared": []}
    headline: dict[str, CaseSearch] = {}
    for seed in config.seeds:
        for method, settings in (("gp", config.settings), (f"gp-lhs{config.n_lhs}", lhs_settings)):
            search = run_gp(truth, requirements, mode="separate", settings=settings, seed=seed,
                            budget=config.budget, method=method)
            for r in requirements:
                gp_runs[method][r].append(search.runs[r])
            if method == "gp":
                totals["separate"].append(search.simulations)
                if seed == config.seed:
                    headline["separate"] = search
        shared = run_gp(truth, requirements, mode="shared", settings=config.settings, seed=seed,
                        budget=config.budget, method="gp-shared")
        totals["shared"].append(shared.simulations)
        if seed == config.seed:
            headline["shared"] = shared
    studies = []
    for r in requirements:
        pair = pairs[r]
        brute = {"raster": [run_order(pair, raster_order(case), "raster", None)],
                 "random": [run_order(pair, random_order(case, s), "random", s)
                            for s in config.seeds],
                 "lhs+random": [run_order(pair, lhs_then_random_order(case, s, config.n_lhs),
                                          "lhs+random", s) for s in config.seeds]}
        per_method = [by_requirement[r] for by_requirement in gp_runs.values()] + list(brute.values())
        summaries = tuple(summarize(runs, pair) for runs in per_method)
        search = headline["separate"]
        verified = search.runs[r].verdict is Verdict.VERIFIED
        studies.append(PairStudy(pair, search.runs[r], search.states[r], summaries,
                                 validate(search, truth, r, folds=config.folds) if verified
                                 else None))
    modes = ModeComparison(
        case=case.name, separate=headline["separate"].simulations,
        shared=headline["shared"].simulations,
        separate_median=float(np.median(totals["separate"])),
        shared_median=float(np.median(totals["shared"])), n_seeds=len(config.seeds),
        verdicts={mode: {r: s.runs[r].verdict.name for r in requirements}
                  for mode, s in headline.items()},
        per_requirement={mode: {r: s.runs[r].simulations for r in requirements}
                         for mode, s in headline.items()})
    return CaseStudy(case.name, case.n_points, tuple(studies), modes)


# --- tables ------------------------------------------------------------------------------

def _point(case: CaseDefinition, index: int | None) -> str:
    if index is None or index < 0:
        return "—"
    point = case.point(index)
    return ", ".join(f"{name} = {value:g}" for name, value in point.items())


def _table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def _verdicts(summary: MethodSummary) -> str:
    return ", ".join(f"{name} {count}/{summary.n_runs}" if summary.n_runs > 1 else name
                     for name, count in summary.verdicts.items())


def _sims(summary: MethodSummary) -> str:
    if summary.n_runs == 1:
        return f"{summary.low}"
    return f"{summary.median:g} [{summary.low}–{summary.high}]"


def headline_table(studies: Sequence[CaseStudy], cases: Mapping[str, CaseDefinition]) -> str:
    """Ours (headline GP run) beside the paper's, one row per pair."""
    rows = []
    for study in studies:
        case = cases[study.case]
        for pair in study.pairs:
            truth = pair.truth
            paper = PAPER_RESULTS.get((study.case, truth.requirement), ("—", "—", ""))
            run, state = pair.headline, pair.headline_state
            minimum = (f"{state.min_observed.robustness:+.3f}" if state.min_observed else "—")
            where = _point(case, run.counterexample)
            rows.append([study.case, truth.requirement, f"{run.verdict.name}", run.simulations,
                         minimum, where if run.counterexample is not None else "",
                         f"{paper[0]}", paper[1], paper[2],
                         f"{truth.verdict.name}: min {truth.minimum:+.3f} at "
                         f"{_point(case, truth.argmin)}; {truth.violating.size}/"
                         f"{truth.n_points} points < 0"])
    return _table(["case", "requirement", "ours: verdict", "ours: sims", "ours: min observed ρ",
                   "ours: counterexample", "paper: verdict", "paper: sims", "paper: note",
                   "ground truth (all grid points)"], rows)


def methods_table(pairs: Sequence[PairStudy]) -> str:
    """Per pair and method: verdicts, simulations to verdict, find rates, correctness."""
    rows = []
    for pair in pairs:
        label = (f"{pair.truth.requirement} ({pair.truth.violating.size}/{pair.truth.n_points} "
                 f"< 0)")
        for summary in pair.methods:
            if pair.truth.falsifiable:
                rates = " / ".join(f"{summary.find_rate[m]:.2f}" for m in FIND_WITHIN)
                if summary.exact_find_rate is not None:
                    rates += (" (exact " + " / ".join(f"{summary.exact_find_rate[m]:.2f}"
                                                      for m in FIND_WITHIN)
                              + f"; exact mean sims {summary.exact_mean:.1f})")
            else:
                rates = "— (nothing to find)"
            rows.append([label, summary.method, summary.n_runs,
                         _verdicts(summary), _sims(summary), rates, f"{summary.correct:.2f}"])
    return _table(["requirement", "method", "runs", "verdicts", "sims to verdict: median "
                   "[range]", "found within " + "/".join(map(str, FIND_WITHIN)),
                   "verdict correct"], rows)


def validation_table(studies: Sequence[CaseStudy]) -> str:
    """Normalised-error mean/std of the headline GP of every verified pair, beside the paper's."""
    rows = []
    for study in studies:
        for pair in study.pairs:
            if pair.validation is None:
                continue
            ref, cv = pair.validation.reference, pair.validation.cross_validation
            paper = PAPER_VALIDATION.get((study.case, pair.truth.requirement))
            rows.append([study.case, pair.truth.requirement, ref.errors.size,
                         f"{ref.mean:+.3f}", f"{ref.std:.3f}",
                         "—" if cv is None else f"{cv.mean:+.3f} / {cv.std:.3f} "
                                                f"(n = {cv.errors.size}, k = {pair.validation.folds})",
                         "—" if paper is None else f"{paper[0]:+.3f} / {paper[1]:.2f}"])
    if not rows:
        return "No pair was verified by the headline GP run, so there is nothing to validate."
    return _table(["case", "requirement", "reference points", "e_n mean", "e_n std",
                   "k-fold CV mean / std", "paper mean / std"], rows)


def modes_table(studies: Sequence[CaseStudy]) -> str:
    """Simulations to settle every requirement of each case: separate vs shared."""
    rows = []
    for study in studies:
        m = study.modes
        detail = {mode: ", ".join(f"{r} {m.verdicts[mode][r]} @ {m.per_requirement[mode][r]}"
                                  for r in m.verdicts[mode]) for mode in ("separate", "shared")}
        rows.append([m.case, m.separate, m.shared, f"{m.shared / m.separate:.2f}",
                     f"{m.separate_median:g}", f"{m.shared_median:g}", m.n_seeds,
                     detail["separate"], detail["shared"]])
    return _table(["case", "separate (paper)", "shared", "shared / separate",
                   "separate median", "shared median", "seeds", "separate: verdict @ sims",
                   "shared: verdict @ sims"], rows)


def render(studies: Sequence[CaseStudy], cases: Mapping[str, CaseDefinition],
           config: StudySettings, what_if: Sequence[CaseStudy] = ()) -> str:
    """The study's tables as Markdown; ``what_if`` studies of derived (stricter)
    requirements get a section of their own."""
    s = config.settings
    parts = [
        f"GP: {s.describe()}; headline seed {config.seed}; "
        f"{len(config.seeds)} seeds ({config.seeds[0]}…{config.seeds[-1]}) for everything "
        f"random; LHS variants use {config.n_lhs} LHS points; budget {config.budget} per search.",
        "### Headline: our bench beside the paper", headline_table(studies, cases)]
    for study in studies:
        parts += [f"### {study.case} ({study.n_points} grid points): methods",
                  methods_table(study.pairs),
                  f"Brute force (raster, random, lhs+random) stops at its first ρ < 0; without "
                  f"one it can claim Verified only after all {study.n_points} points. "
                  f"`gp` is Algorithm 1 with the campaign's n_seed, `gp-lhs{config.n_lhs}` with "
                  f"{config.n_lhs} LHS seeds; both in the paper's separate protocol. "
                  f"\"exact\" is the hypergeometric rate of a uniformly random order."]
    parts += ["### Statistical validation of the verified pairs (eq. 24)", validation_table(studies),
              "### Shared vs separate: simulations to settle all three requirements",
              modes_table(studies)]
    if what_if:
        parts += ["### What-if: stricter requirements on the same ground truth "
                  "(not the paper's requirements)",
                  "Each derived requirement is the original with its robustness lowered by a "
                  "margin (`test_manager.studies.study.stricter`); neither the CA system nor the "
                  "scenario changes.",
                  methods_table([pair for study in what_if for pair in study.pairs])]
    return "\n\n".join(parts) + "\n"


__all__ = ["FIND_WITHIN", "PAPER_RESULTS", "PAPER_VALIDATION", "CaseSearch", "CaseStudy",
           "MethodSummary", "ModeComparison", "PairStudy", "PairTruth", "SearchRun",
           "StudyError", "StudySettings", "Validation",
           "lhs_then_random_order", "pair_truth", "random_find_probability", "random_order", "raster_order", "render", "run_gp",
           "run_order", "stricter", "study_case", "summarize", "validate"]
