"""Ground truth of a case by brute force: the robustness of every grid point.

:func:`compute` simulates every grid point of a case with the direct backend
(in-process simulator, a built-in BC-MPC or one of its flawed variants,
monitor) on a worker pool (``orchestration.pool``: in this process or on
Ray), checkpoints a partial file that a rerun continues (:func:`start_or_resume`
refuses one computed with another case, requirements, sim settings, CA system
or source digest), and saves the finished
:class:`~test_manager.studies.ground_truth.GroundTruth`. With ``repetitions``
R (a stochastic case) it simulates repetitions 0…R−1 of every point, each
with its run seed, into a
:class:`~test_manager.studies.repeated_truth.RepeatedTruth` the same way. :func:`zoom_case` is the
dense Fig. 17 grid about the lowest safety robustness, :func:`plot` renders a
finished ground truth. The command line is ``test_manager.cli.ground_truth``.
"""
from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.figures import png_bytes
from ..orchestration.composition import complete_parameters, requirement_specs
from ..orchestration.ca import BCMPC, is_python, policy
from ..orchestration.pool import Job, SimSettings, open_pool
from ..search.campaign import CampaignConfig
from ..search.case import CaseDefinition, ParameterRange
from . import ground_truth as gt
from . import repeated_truth as rt

# The paper's Fig. 17 grid and window half-widths about the lowest point.
ZOOM_SHAPE = (71, 41)
ZOOM_HALF_WIDTH = {"theta": 2.0, "obstacle_speed": 3.5}
PROGRESS_PERIOD = 10.0  # [s] between progress lines when stderr is not a terminal


class GroundTruthScriptError(Exception):
    """A bad argument or a partial file that cannot be continued; printed without traceback."""


class GroundTruthInterrupted(Exception):
    """Ctrl-C: the points done are saved; the message says where."""


def code_version(case: CaseDefinition, root: Path, sources: Path) -> dict[str, object]:
    """The commit of the checkout at ``root``, whether its work tree is dirty, and the
    digest of the cores' sources (``sources``, its ``ros2_ws/src``) and ``case``'s
    scenario file."""
    def git(*args: str) -> str:
        completed = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True)
        return completed.stdout.strip() if completed.returncode == 0 else ""
    commit = git("rev-parse", "HEAD")
    return {"commit": commit or "unknown", "dirty": bool(git("status", "--porcelain")),
            "source_digest": gt.source_digest(sources, case.scenario_text)}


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
            for key in ("case", "requirements", "sim", "ca", "ca_digest", "source_digest",
                        "campaign_seed", "run_key", "repetitions")}


def start_or_resume(case: CaseDefinition, requirements: list[str], metadata: dict[str, Any],
                    partial: Path, fresh: bool, repetitions: int | None = None
                    ) -> gt.GroundTruth | rt.RepeatedTruth:
    """The partial ground truth (a repeated truth of ``repetitions`` runs per point,
    if given) to continue, or an empty one."""
    if fresh or not partial.is_file():
        if repetitions is None:
            return gt.GroundTruth.empty(case, requirements, metadata)
        return rt.RepeatedTruth.empty(case, requirements, repetitions, metadata)
    previous: gt.GroundTruth | rt.RepeatedTruth = (
        gt.load(partial, require_complete=False) if repetitions is None else
        rt.load(partial, require_complete=False))
    wanted = {**metadata, "case": gt.case_to_dict(case), "requirements": list(requirements),
              "source_digest": metadata["code"]["source_digest"], "repetitions": repetitions}
    found = {**previous.metadata, "case": gt.case_to_dict(previous.case),
             "requirements": list(previous.requirements), "ca": gt.truth_ca(previous),
             "source_digest": previous.metadata["code"]["source_digest"],
             "repetitions": getattr(previous, "repetitions", None)}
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
            checkpoint: int, fresh: bool, root: Path, sources: Path, env: Mapping[str, str],
            ray_address: str | None = None, repetitions: int | None = None) -> Path:
    """Simulate every missing grid point of ``case`` with CA system ``ca``; return the
    final file's path. ``root`` and ``sources`` are the checkout and its ``ros2_ws/src``
    (recorded in the ground truth), ``env`` the environment of Ray's workers.

    ``repetitions`` R: ``case`` is stochastic, and repetitions 0…R−1 of every point
    are simulated, each with ``run_seed(campaign seed, case name, point,
    repetition)`` (the seeds of a shared-mode campaign's runs), into a repeated
    truth (``<case>[-<variant>]-repeated.npz``)."""
    if repetitions is None:
        final = out / gt.file_name(case.name, ca)
        partial = out / gt.file_name(case.name, ca, ".partial.npz")
    else:
        final = out / rt.file_name(case.name, ca)
        partial = out / rt.file_name(case.name, ca, "-repeated.partial.npz")
    specs = requirement_specs(config)
    requirements = [spec.name for spec in config.requirements]
    metadata = {"sim": {"sample_period": config.sim.sample_period,
                        "ca_period": config.sim.ca_period},
                "campaign": {"name": config.name, "fingerprint": config.fingerprint()},
                "fixed_parameters": {name: value for name, value in complete_parameters(
                    case, case.scenario_parameters(case.point(0))).items()
                    if name not in case.names},
                "code": code_version(case, root, sources), "ca": ca,
                # A policy in Python is outside the sources' digest: its file's own.
                "ca_digest": policy(ca).digest() if is_python(ca) else None, "info": {}}
    if repetitions is not None:
        metadata.update(campaign_seed=config.seed, run_key=case.name)
    truth = start_or_resume(case, requirements, metadata, partial, fresh, repetitions)
    # A job per run: a grid point (index,) or a repetition of one (index, repetition).
    pending = [tuple(int(k) for k in key) for key in np.argwhere(~truth.done)]
    unit = "points" if repetitions is None else "runs"
    total, already = truth.done.size, truth.done.size - len(pending)
    print(f"ground truth {case.name} of CA {ca}: {total} {unit}, {already} already done, "
          f"{len(pending)} to simulate with {workers} worker(s) -> {final}",
          file=sys.stderr, flush=True)

    def job(key: tuple[int, ...]) -> Job:
        parameters = complete_parameters(case, case.scenario_parameters(case.point(key[0])))
        seed = None if repetitions is None else truth.seed(*key)  # type: ignore[union-attr]
        return Job(case.scenario, parameters, "ground_truth_" + "_".join(map(str, key)),
                   case.scenario_text, seed)

    save = gt.save if repetitions is None else rt.save
    jobs = [("/".join(map(str, key)), job(key)) for key in pending]
    settings = SimSettings(tuple(specs), config.sim.sample_period, config.sim.ca_period, ca)
    pool = open_pool(settings, workers, address=ray_address, env=env)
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
                where = [int(k) for k in key.split("/")]
                if repetitions is None:
                    truth.record(where[0], result.robustness, result.valid,  # type: ignore
                                 result.end_reason, result.samples)
                else:
                    truth.record(where[0], where[1], result.robustness,  # type: ignore
                                 result.valid, result.end_reason)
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
                    save(truth, partial)  # type: ignore[arg-type]
                    since_checkpoint = 0
                if terminal or now - last_line >= PROGRESS_PERIOD or finished == len(jobs):
                    rate = finished / max(now - started, 1e-9)
                    eta = (len(jobs) - finished) / rate if rate > 0 else float("inf")
                    line = (f"{case.name}: {already + finished}/{total} {unit}, "
                            f"{rate:.2f} {unit}/s, elapsed {_format_seconds(now - started)}, "
                            f"ETA {_format_seconds(eta)}")
                    print(("\r" + line) if terminal else line, end="" if terminal else "\n",
                          file=sys.stderr, flush=True)
                    last_line = now
    except KeyboardInterrupt:
        truth.metadata["info"] = {"workers": workers,
                                  "wall_seconds": spent + time.monotonic() - started}
        save(truth, partial)  # type: ignore[arg-type]
        raise GroundTruthInterrupted(f"interrupted: {already + finished} of {total} {unit} are "
                                     f"saved in {partial}; rerun the same command to continue")
    finally:
        pool.close()
    if terminal:
        print(file=sys.stderr)
    truth.metadata["info"] = {"workers": workers,
                              "wall_seconds": spent + time.monotonic() - started}
    save(truth, final)  # type: ignore[arg-type]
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
