"""Ground truth of a case: the robustness of every grid point, by brute force.

    python3 scripts/ground_truth.py case1 [--workers N] [--out DIR] [--plot]
    python3 scripts/ground_truth.py case2 --zoom [--window T0 T1 U0 U1]
    python3 scripts/ground_truth.py case1 --ca bcmpc:late_reaction

CASE is a case of the campaign (default ``campaigns/paper_case_study.yaml``).
Every grid point is simulated with the direct backend (in-process
simulator + built-in BC-MPC, or with ``--ca`` one of its flawed variants
(docs/flaws.md), + monitor, deterministic) and scored against
every requirement of the campaign: with ``--workers N`` > 1 on N Ray
workers (a local Ray by default, an existing cluster with
``--ray-address ADDR``; ``test_manager.orchestration.pool``), with one
worker in this process. A progress line (points done / total, rate, ETA)
goes to stderr. Ctrl-C saves the points done so far to the partial file.

The result is ``<out>/<case>.npz``, for a variant ``<out>/<case>-<variant>.npz``
(format: ``test_manager.analysis.ground_truth``; it records the CA system),
written atomically and only when every point is done. Progress is
checkpointed into ``<out>/<case>[-<variant>].partial.npz`` every ``--checkpoint``
points; a rerun continues from it, provided the case, the requirements, the
sim settings, the CA system and the source digest of the cores are unchanged
(otherwise it stops and says which; ``--fresh`` discards the partial file).
A finished file is kept and only plotted (``--plot``) if it is of the same
CA system and the same case definition (grid, length scales, requirements);
otherwise the script stops and says so (``--fresh`` recomputes it).

``--zoom`` (case 2 only) computes a dense 71 x 41 grid (as the paper's
Fig. 17) in a window around the lowest safety robustness of the finished
case-2 ground truth: theta +-2 deg and obstacle speed +-3.5 m/s about that
point (the paper's window is 4 deg x 7 m/s), shifted to stay inside the
case's range; ``--window`` sets it explicitly. It is saved as
``<case>_zoom.npz``.

``--plot`` renders the finished ground truth into ``docs/results/figures/``
(``ground_truth_<case>.png``): the curves of a 1-parameter case, a heat
map per requirement for a 2-parameter one.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis import ground_truth as gt
from ..analysis.figures import png_bytes
from ..orchestration.bench import complete_parameters, load_bench_campaign, requirement_specs
from ..orchestration.ca import BCMPC, CAChoiceError, bcmpc_variant
from ..orchestration.pool import Job, PoolError, SimSettings, open_pool
from ..search.campaign import CampaignConfig
from ..search.case import CampaignError, CaseDefinition, ParameterRange
from .checkout import Checkout
from .outputs import OutputError, output_folder
from .parser import ArgumentParser, input_path

# The paper's Fig. 17 grid and window half-widths about the lowest point.
ZOOM_SHAPE = (71, 41)
ZOOM_HALF_WIDTH = {"theta": 2.0, "obstacle_speed": 3.5}
PROGRESS_PERIOD = 10.0  # [s] between progress lines when stderr is not a terminal


class GroundTruthScriptError(Exception):
    """A bad argument or a partial file that cannot be continued; printed without traceback."""


class GroundTruthInterrupted(Exception):
    """Ctrl-C: the points done are saved; the message says where."""


# --- main side -------------------------------------------------------------------------

def code_version(case: CaseDefinition, checkout: Checkout) -> dict[str, object]:
    """The commit, whether the work tree is dirty, and the digest of the cores'
    sources and ``case``'s scenario file."""
    def git(*args: str) -> str:
        completed = subprocess.run(["git", *args], cwd=checkout.root, capture_output=True,
                                   text=True)
        return completed.stdout.strip() if completed.returncode == 0 else ""
    commit = git("rev-parse", "HEAD")
    return {"commit": commit or "unknown", "dirty": bool(git("status", "--porcelain")),
            "source_digest": gt.source_digest(checkout.sources, case.scenario_text)}


def zoom_case(case: CaseDefinition, window: list[float] | None, out: Path,
              ca: str) -> CaseDefinition:
    """The dense 71 x 41 case inside ``window`` (theta low/high, speed low/high) or,
    without one, about the lowest safety robustness of ``case``'s ground truth."""
    if case.names != ("theta", "obstacle_speed"):
        raise GroundTruthScriptError(f"--zoom needs a (theta, obstacle_speed) case; "
                                     f"{case.name!r} sweeps {list(case.names)}")
    if window is None:
        path = out / gt.file_name(case.name, ca)
        if not path.is_file():
            raise GroundTruthScriptError(f"--zoom without --window needs the finished ground truth "
                                         f"{path}; compute it first")
        truth = gt.load(path)
        lowest = case.point(int(np.nanargmin(truth.values("safety"))))
        window = []
        for parameter in case.parameters:
            half = ZOOM_HALF_WIDTH[parameter.name]
            low = min(max(lowest[parameter.name] - half, parameter.low), parameter.high - 2 * half)
            window += [low, low + 2 * half]
    parameters = []
    for parameter, count, (low, high) in zip(case.parameters, ZOOM_SHAPE,
                                             (window[:2], window[2:])):
        if not parameter.low <= low < high <= parameter.high:
            raise GroundTruthScriptError(
                f"--window for {parameter.name} must satisfy {parameter.low:g} <= low < high <= "
                f"{parameter.high:g}, got [{low:g}, {high:g}]")
        parameters.append(ParameterRange(parameter.name, low, high, (high - low) / (count - 1),
                                         parameter.length_scale, parameter.unit))
    return CaseDefinition(f"{case.name}_zoom", case.scenario, tuple(parameters),
                          dict(case.fixed), case.requirements, case.scenario_source)


def _resume_key(metadata: dict[str, object]) -> dict[str, object]:
    return {key: metadata.get(key)
            for key in ("case", "requirements", "sim", "ca", "source_digest")}


def start_or_resume(case: CaseDefinition, requirements: list[str], metadata: dict[str, Any],
                    partial: Path, fresh: bool) -> gt.GroundTruth:
    """The partial ground truth to continue, or an empty one."""
    if fresh or not partial.is_file():
        return gt.GroundTruth.empty(case, requirements, metadata)
    previous = gt.load(partial, require_complete=False)
    wanted = {**metadata, "case": gt.case_to_dict(case), "requirements": list(requirements),
              "source_digest": metadata["code"]["source_digest"]}
    found = {**previous.metadata, "case": gt.case_to_dict(previous.case),
             "requirements": list(previous.requirements), "ca": gt.truth_ca(previous),
             "source_digest": previous.metadata["code"]["source_digest"]}
    differing = [key for key, value in _resume_key(wanted).items()
                 if _resume_key(found)[key] != value]
    if differing:
        raise GroundTruthScriptError(
            f"{partial} was computed with a different {', '.join(differing)}; its points would "
            f"not match new ones. Rerun with --fresh to discard it.")
    previous.metadata.update(code=metadata["code"], ca=metadata["ca"])
    return previous


def _format_seconds(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 3600:d}h{seconds // 60 % 60:02d}m{seconds % 60:02d}s"


def compute(case: CaseDefinition, config: CampaignConfig, ca: str, out: Path, workers: int,
            checkpoint: int, fresh: bool, checkout: Checkout,
            ray_address: str | None = None) -> Path:
    """Simulate every missing grid point of ``case`` with CA system ``ca``; return the
    final file's path."""
    final = out / gt.file_name(case.name, ca)
    partial = out / gt.file_name(case.name, ca, ".partial.npz")
    specs = requirement_specs(config)
    requirements = [spec.name for spec in config.requirements]
    metadata = {"sim": {"sample_period": config.sim.sample_period,
                        "ca_period": config.sim.ca_period},
                "campaign": {"name": config.name, "fingerprint": config.fingerprint()},
                "fixed_parameters": {name: value for name, value in complete_parameters(
                    case, case.scenario_parameters(case.point(0))).items()
                    if name not in case.names},
                "code": code_version(case, checkout), "ca": ca, "info": {}}
    truth = start_or_resume(case, requirements, metadata, partial, fresh)
    pending = np.flatnonzero(~truth.done)
    total, already = case.n_points, case.n_points - pending.size
    print(f"ground truth {case.name} of CA {ca}: {total} points, {already} already done, "
          f"{pending.size} to simulate with {workers} worker(s) -> {final}",
          file=sys.stderr, flush=True)
    jobs = [(str(int(i)), Job(case.scenario, complete_parameters(
        case, case.scenario_parameters(case.point(int(i)))), f"ground_truth_{int(i)}",
        case.scenario_text)) for i in pending]
    settings = SimSettings(tuple(specs), config.sim.sample_period, config.sim.ca_period, ca)
    pool = open_pool(settings, workers, address=ray_address, env=checkout.env)
    started = time.monotonic()  # Ray's start-up is not computation
    spent = float(truth.metadata["info"].get("wall_seconds", 0.0))
    last_line, since_checkpoint, finished = 0.0, 0, 0
    terminal = sys.stderr.isatty()
    queue = iter(jobs)
    in_flight = 0
    try:
        # A bounded window of jobs in flight: every worker busy, little left to cancel.
        for _, (key, job) in zip(range(2 * workers), queue):
            pool.submit(key, job)
            in_flight += 1
        while in_flight:
            for key, result in pool.wait(timeout=1.0):
                in_flight -= 1
                truth.record(int(key), result.robustness, result.valid, result.end_reason,
                             result.samples)
                finished += 1
                since_checkpoint += 1
                following = next(queue, None)
                if following is not None:
                    pool.submit(*following)
                    in_flight += 1
                now = time.monotonic()
                if since_checkpoint >= checkpoint and finished < len(jobs):
                    truth.metadata["info"] = {"workers": workers,
                                              "wall_seconds": spent + now - started}
                    gt.save(truth, partial)
                    since_checkpoint = 0
                if terminal or now - last_line >= PROGRESS_PERIOD or finished == len(jobs):
                    rate = finished / max(now - started, 1e-9)
                    eta = (len(jobs) - finished) / rate if rate > 0 else float("inf")
                    line = (f"{case.name}: {already + finished}/{total} points, "
                            f"{rate:.2f} points/s, elapsed {_format_seconds(now - started)}, "
                            f"ETA {_format_seconds(eta)}")
                    print(("\r" + line) if terminal else line, end="" if terminal else "\n",
                          file=sys.stderr, flush=True)
                    last_line = now
    except KeyboardInterrupt:
        truth.metadata["info"] = {"workers": workers,
                                  "wall_seconds": spent + time.monotonic() - started}
        gt.save(truth, partial)
        raise GroundTruthInterrupted(f"interrupted: {already + finished} of {total} points are "
                                     f"saved in {partial}; rerun the same command to continue")
    finally:
        pool.close()
    if terminal:
        print(file=sys.stderr)
    truth.metadata["info"] = {"workers": workers,
                              "wall_seconds": spent + time.monotonic() - started}
    gt.save(truth, final)
    partial.unlink(missing_ok=True)
    invalid = int((~truth.valid).sum())
    print(f"ground truth {case.name}: complete, {invalid} invalid run(s), "
          f"{truth.metadata['info']['wall_seconds']:.0f} s of computation -> {final}",
          file=sys.stderr, flush=True)
    return final


def plot(path: Path, figures: Path) -> Path:
    """Render a finished ground truth into the folder ``figures``; return the PNG's path."""
    truth = gt.load(path)
    case = truth.case
    ca = gt.truth_ca(truth)
    title = (f"ground truth {case.name} ({case.scenario}{', CA ' + ca if ca != BCMPC else ''}): "
             f"{case.n_points} simulations, {int((~truth.valid).sum())} invalid")
    figure = (gt.curves_figure(truth, title=title) if len(case.parameters) == 1
              else gt.surfaces_figure(truth, title=title))
    figures.mkdir(parents=True, exist_ok=True)
    target = figures / f"ground_truth_{gt.file_name(case.name, ca, '.png')}"
    target.write_bytes(png_bytes(figure))
    print(f"figure -> {target}", file=sys.stderr)
    return target


def main(argv: list[str], checkout: Checkout) -> int:
    """``ground_truth.py ARGV`` in ``checkout``: the exit status (module docstring)."""
    parser = ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("case", help="case name in the campaign, e.g. case1 or case2")
    parser.add_argument("--campaign", type=input_path,
                        default=checkout.campaign("paper_case_study"))
    parser.add_argument("--out", default=checkout.ground_truths,
                        help="folder of the .npz files")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="simulations at once (default: the cores); > 1 runs them on Ray")
    parser.add_argument("--ray-address", default=None, metavar="ADDR",
                        help="join the Ray cluster at ADDR instead of starting a local Ray")
    parser.add_argument("--checkpoint", type=int, default=10,
                        help="points between checkpoints of the partial file")
    parser.add_argument("--zoom", action="store_true",
                        help="dense 71 x 41 grid about the lowest safety robustness (case 2)")
    parser.add_argument("--window", type=float, nargs=4, metavar=("T0", "T1", "U0", "U1"),
                        help="zoom window: theta low high [deg], obstacle speed low high [m/s]")
    parser.add_argument("--fresh", action="store_true", help="discard a partial file")
    parser.add_argument("--ca", default=BCMPC, metavar="CA",
                        help="CA system: bcmpc (default) or bcmpc:VARIANT, a flawed variant "
                             "(docs/flaws.md)")
    parser.add_argument("--plot", action="store_true", help="render the finished ground truth")
    args = parser.parse_args(argv)
    try:
        if args.workers < 1:
            raise GroundTruthScriptError(f"--workers must be >= 1, got {args.workers}")
        if args.checkpoint < 1:
            raise GroundTruthScriptError(f"--checkpoint must be >= 1, got {args.checkpoint}")
        if args.window is not None and not args.zoom:
            raise GroundTruthScriptError("--window only applies with --zoom")
        args.out = output_folder("--out", args.out)
        if args.plot:
            output_folder("--plot", checkout.figures)
        bcmpc_variant(args.ca)  # refuses an unknown or external CA system
        config = load_bench_campaign(args.campaign)
        cases = {case.name: case for case in config.cases}
        if args.case not in cases:
            raise GroundTruthScriptError(f"campaign {config.name!r} has no case {args.case!r}; "
                                         f"its cases: {', '.join(cases)}")
        case = cases[args.case]
        if args.zoom:
            case = zoom_case(case, args.window, args.out, args.ca)
            print("zoom window: " + ", ".join(f"{p.name} [{p.low:g}, {p.high:g}] {p.unit} "
                                              f"step {p.step:g}" for p in case.parameters),
                  file=sys.stderr)
        final = args.out / gt.file_name(case.name, args.ca)
        if final.is_file() and not args.fresh:
            existing = gt.load(final)
            found = gt.truth_ca(existing)
            if found != args.ca:
                raise GroundTruthScriptError(f"{final} is the ground truth of CA {found}, not "
                                             f"of {args.ca}; --fresh recomputes it")
            if gt.case_to_dict(existing.case) != gt.case_to_dict(case):
                raise GroundTruthScriptError(
                    f"{final} was computed for another definition of case {case.name!r} than "
                    f"campaign {config.name!r} gives (grid, length scales or requirements); "
                    f"--fresh recomputes it")
            print(f"ground truth {case.name}: {final} is complete already "
                  f"(--fresh recomputes it)", file=sys.stderr)
        else:
            final = compute(case, config, args.ca, args.out, args.workers, args.checkpoint,
                            args.fresh, checkout, args.ray_address)
        if args.plot:
            plot(final, checkout.figures)
    except (GroundTruthScriptError, gt.GroundTruthError, PoolError, CAChoiceError,
            CampaignError, OutputError) as error:
        print(f"ground_truth: {error}", file=sys.stderr)
        return 2
    except GroundTruthInterrupted as interrupted:
        print(f"\nground_truth: {interrupted}", file=sys.stderr)
        return 130
    return 0
