#!/usr/bin/env python3
"""Run an AutoSim test campaign: ``python3 scripts/run_campaign.py [options]``.

With no arguments it runs ``campaigns/default.yaml`` (Case 1 against the
safety, mission and COLREG requirements, shared mode) with the built-in
BC-MPC node, over DDS: the test manager, STL monitor, CA node and vessel
simulator run as separate processes in a ROS domain of their own
(localhost-only discovery). Progress is printed per case and requirement;
at the end a verdict table, and the run folder holds the journal, one MCAP
file per run, summary.json, figures and report.md.

Ctrl-C stops the campaign cleanly; ``--resume RUN_DIR`` continues it
without repeating a finished run. ``--ca external`` tests your own CA node
(see docs/interface.md): the bench prints the ROS domain to use and waits
for it. ``--backend direct`` runs the same campaign in-process, without DDS
and without MCAP files, for speed; with ``--workers N`` it runs N
simulations at once on Ray (a local Ray by default, an existing cluster
with ``--ray-address``). For a given N and seed, the asked points, the
verdicts and the journal are the same on every run, whatever the timing
(N = 2 may ask other points than N = 1). ``--resume`` uses the N of the
journal. ``--scenario FILE`` runs a quick single-case campaign on one
scenario file, without a campaign file (``--sweep NAME[=LOW:STEP:HIGH]``,
``--budget N``; the defaults are in ``test_manager/orchestration/quick.py``
and docs/scenarios.md).

A case's scenario is part of the campaign: the run folder keeps a copy of
every scenario file it uses (``scenarios/<case>.yaml``), resume and report
read that copy, and each run is simulated from its text.

Bad input (campaign file, options, a folder to resume) is refused with one
line naming it and exit status 2, before anything is written: a run folder
exists only once the campaign was accepted, holds its campaign from the
start (and its journal once the first node is up), so it can always be
resumed; summary.json and report.md appear only when the campaign is
complete.
"""
from __future__ import annotations

import argparse
import os
import shutil
import signal
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()

from test_manager.orchestration.bench import (load_bench_campaign, load_run_campaign,  # noqa: E402
                                              write_scenario_copies)
from test_manager.orchestration.quick import quick_campaign  # noqa: E402
from test_manager.search.campaign import CampaignConfig, campaign_differences  # noqa: E402
from test_manager.search.case import CampaignError  # noqa: E402
from test_manager.runs.journal import JournalError  # noqa: E402
from test_manager.runs.session import SessionError, check_journal  # noqa: E402
from test_manager.orchestration.isolation import DomainAllocationError, allocate_domain  # noqa: E402
from test_manager.orchestration.orchestrator import (CampaignFailed, DDSCampaign, Interrupted,  # noqa: E402
                                       Options, run_direct)

ROOT = autosim_env.ROOT
CAMPAIGN_COPY = "campaign.yaml"


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="run_campaign.py", description=__doc__.split("\n\n")[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Outputs: RUN_DIR/journal.jsonl, RUN_DIR/runs/<case>/<run_id>.mcap, "
               "RUN_DIR/summary.json, RUN_DIR/report.md, RUN_DIR/figures/, RUN_DIR/logs/.")
    parser.add_argument("--campaign", type=Path, default=None,
                        help="campaign YAML file (default: campaigns/default.yaml; with "
                             "--resume, the run folder's own copy)")
    parser.add_argument("--resume", type=Path, metavar="RUN_DIR", default=None,
                        help="continue the campaign in RUN_DIR from its journal")
    parser.add_argument("--scenario", type=Path, metavar="FILE", default=None,
                        help="a quick single-case campaign on the scenario file FILE (the "
                             "three built-in requirements, shared mode, Table-4 GP settings)")
    parser.add_argument("--sweep", action="append", default=[], metavar="NAME[=LOW:STEP:HIGH]",
                        help="with --scenario: a parameter to sweep (repeatable; NAME alone: "
                             "its declared range in 40 steps; default: the first parameter)")
    parser.add_argument("--budget", type=int, default=None, metavar="N",
                        help="with --scenario: at most N simulations (default 100)")
    parser.add_argument("--out", type=Path, default=ROOT / "runs",
                        help="where new run folders are created (default: runs/)")
    parser.add_argument("--backend", choices=("dds", "direct"), default="dds",
                        help="dds: ROS 2 node processes (default); direct: in-process cores")
    parser.add_argument("--ca", choices=("bcmpc", "external"), default="bcmpc",
                        help="bcmpc: start the built-in BC-MPC node (default); external: "
                             "start none and wait for yours")
    parser.add_argument("--ca-wait-timeout", type=float, default=300.0, metavar="S",
                        help="with --ca external: how long to wait for your node (default 300)")
    parser.add_argument("--stall-timeout", type=float, default=180.0, metavar="S",
                        help="restart the graph when no run finishes for S seconds (default 180)")
    parser.add_argument("--domain-id", type=int, default=None, metavar="N",
                        help="use exactly ROS domain N (default: the first free one); e.g. "
                             "to meet a CA node in another container")
    parser.add_argument("--max-restarts", type=int, default=2,
                        help="how often a crashed or stalled graph is restarted (default 2)")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="simulations at once (default 1; with --resume, the journal's); "
                             "N > 1 needs --backend direct, which runs them on Ray")
    parser.add_argument("--ray-address", default=None, metavar="ADDR",
                        help="with --backend direct: join the Ray cluster at ADDR (e.g. "
                             "HOST:6379) instead of starting a local Ray")
    args = parser.parse_args(argv)
    if args.backend == "direct" and args.ca == "external":
        parser.error("--ca external needs --backend dds")
    if args.workers is not None and args.workers < 1:
        parser.error("--workers must be >= 1")
    if args.backend == "dds" and (args.workers or 1) > 1:
        parser.error("--workers N > 1 needs --backend direct (worker graphs over DDS are "
                     "not there yet)")
    if args.ray_address is not None and args.backend != "direct":
        parser.error("--ray-address needs --backend direct")
    for name in ("ca_wait_timeout", "stall_timeout"):
        if not getattr(args, name) > 0:
            parser.error(f"--{name.replace('_', '-')} must be > 0")
    if args.max_restarts < 0:
        parser.error("--max-restarts must be >= 0")
    if args.scenario is not None and (args.campaign is not None or args.resume is not None):
        parser.error("--scenario makes its own campaign: it cannot go with --campaign or "
                     "--resume (resume a quick campaign with --resume RUN_DIR alone)")
    if args.scenario is None and (args.sweep or args.budget is not None):
        parser.error("--sweep and --budget only apply with --scenario")
    return args


def campaign_text(args: argparse.Namespace) -> str | None:
    """The YAML of a campaign that is not in a file (``--scenario``), else None."""
    if args.scenario is None:
        return None
    return quick_campaign(args.scenario, args.sweep, args.budget)


def campaign_path(args: argparse.Namespace) -> Path:
    """The campaign file (for ``--scenario``: where its generated text is said to be)."""
    if args.scenario is not None:
        return Path.cwd() / "quick-campaign.yaml"
    return args.campaign or ROOT / "campaigns" / "default.yaml"


def check_inputs(args: argparse.Namespace) -> CampaignConfig:
    """The campaign, once every input of the run is known to be acceptable.

    Nothing is created before this passes, so a refused input leaves no
    output behind. For ``--resume``, the run folder's own campaign copy is
    the campaign, and the folder's journal must be that campaign's, replay
    without error and have been written with ``--workers`` workers. Fills in
    ``args.workers`` (default 1, on resume the journal's) and
    ``args.journal_warnings`` (the replay's warnings, to be shown).
    """
    args.journal_warnings = ()
    if args.resume is None:
        args.workers = args.workers or 1
        return load_bench_campaign(campaign_path(args), text=campaign_text(args))
    run_dir = args.resume.resolve()
    copy = run_dir / CAMPAIGN_COPY
    if not copy.is_file():
        raise SessionError(f"{run_dir} is not a campaign run folder (no {CAMPAIGN_COPY})")
    stored = load_run_campaign(run_dir)
    if args.campaign is not None:
        differences = campaign_differences(stored, load_bench_campaign(args.campaign))
        if differences:
            raise SessionError(f"{args.campaign} is not the campaign of {run_dir} "
                               f"({stored.name}): it differs in {'; '.join(differences)}; "
                               "resume without --campaign")
    check = check_journal(run_dir, stored)
    if args.workers is not None and args.workers != check.workers:
        raise SessionError(f"the journal of {run_dir} was written with {check.workers} "
                           f"worker(s), not --workers {args.workers}; the order of its runs "
                           f"depends on that number, so resume without --workers")
    if args.backend == "dds" and check.workers > 1:
        raise SessionError(f"the journal of {run_dir} was written with {check.workers} "
                           "workers; resume it with --backend direct")
    args.workers, args.journal_warnings = check.workers, check.warnings
    return stored


def prepare_run_dir(args: argparse.Namespace, config: CampaignConfig) -> tuple[Path, Path]:
    """The run folder and the campaign file inside it (the one every node reads).

    A new folder appears complete or not at all: the campaign copy is
    written under a temporary name and renamed, and a folder whose copy
    cannot be written is removed again.
    """
    if args.resume is not None:
        run_dir = args.resume.resolve()
        return run_dir, run_dir / CAMPAIGN_COPY
    source = campaign_path(args).resolve()
    text = campaign_text(args)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    run_dir = (args.out / f"{config.name}-{stamp}").resolve()
    k = 1
    while run_dir.exists():
        k += 1
        run_dir = (args.out / f"{config.name}-{stamp}-{k}").resolve()
    try:
        run_dir.mkdir(parents=True)
    except OSError as error:
        raise SessionError(f"--out {args.out}: cannot create the run folder {run_dir}: "
                           f"{error.strerror or error}") from None
    copy = run_dir / CAMPAIGN_COPY
    try:
        # The scenarios first: a folder with its campaign copy is a complete one.
        write_scenario_copies(run_dir, config)
        partial = copy.with_name(CAMPAIGN_COPY + ".partial")
        if text is None:
            shutil.copyfile(source, partial)
        else:
            partial.write_text(text, encoding="utf-8")
        os.replace(partial, copy)
    except OSError as error:
        shutil.rmtree(run_dir, ignore_errors=True)
        raise SessionError(f"--out {args.out}: cannot write {copy}: "
                           f"{error.strerror or error}") from None
    return run_dir, copy


def say(line: str) -> None:
    print(f"[autosim] {line}", flush=True)


def main(argv: list[str]) -> int:
    # Ctrl-C (SIGINT) must stop the campaign cleanly even when this process was
    # started with SIGINT ignored (Python then keeps it ignored; seen when the
    # test suite's process had come to ignore it): every finished run journaled.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    args = parse_args(argv)
    lease = None
    run_dir = None
    try:
        config = check_inputs(args)
        if args.backend == "dds":
            lease = allocate_domain(args.domain_id)  # before the run folder: it may be refused
        run_dir, campaign_file = prepare_run_dir(args, config)
        say(f"campaign {config.name!r} ({len(config.cases)} case(s), "
            f"{len(config.requirements)} requirement(s), {config.mode} mode, "
            f"{args.backend} backend) in {run_dir}")
        for warning in args.journal_warnings:
            say(f"warning: {warning}")
        options = Options(run_dir=run_dir, resume=args.resume is not None, ca=args.ca,
                          ca_wait_timeout=args.ca_wait_timeout,
                          stall_timeout=args.stall_timeout, max_restarts=args.max_restarts,
                          workers=args.workers, ray_address=args.ray_address)
        started = time.monotonic()
        if args.backend == "direct":
            run_direct(config, options, say, autosim_env.runtime_env())
        else:
            DDSCampaign(config, campaign_file, options, autosim_env.runtime_env(), say,
                        lease).run()
        wall = time.monotonic() - started
    except (CampaignError, SessionError, JournalError, CampaignFailed,
            DomainAllocationError) as error:
        print(f"run_campaign: {error}", file=sys.stderr)
        return 2 if not isinstance(error, CampaignFailed) else 1
    except OSError as error:  # e.g. the direct backend's journal on a full disk
        if run_dir is None:
            print(f"run_campaign: {error}", file=sys.stderr)
            return 2
        print(f"run_campaign: cannot write to the run folder {run_dir}: "
              f"{error.strerror or error}; every finished run is journaled. Free space, then "
              f"continue with:\n    python3 scripts/run_campaign.py --resume {run_dir}",
              file=sys.stderr)
        return 1
    except (Interrupted, KeyboardInterrupt):
        if run_dir is None:
            print("run_campaign: interrupted before the campaign started; nothing was written",
                  file=sys.stderr)
        else:
            print(f"run_campaign: interrupted; every finished run is journaled. Continue "
                  f"with:\n    python3 scripts/run_campaign.py --resume {run_dir}",
                  file=sys.stderr)
        return 130
    finally:
        if lease is not None:
            lease.close()
    from test_manager.analysis.report import print_verdicts, write_report
    try:
        report = write_report(run_dir, backend=args.backend, wall_time_s=wall)
    except OSError as error:
        print(f"run_campaign: the campaign is complete and journaled, but its report cannot "
              f"be written to {run_dir}: {error.strerror or error}; free space, then write it "
              f"with:\n    python3 scripts/run_campaign.py --resume {run_dir}", file=sys.stderr)
        return 1
    print_verdicts(run_dir)
    say(f"done in {wall:.1f} s; report: {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
