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
for it. ``--workers N`` runs N simulations at once: over DDS, N worker
graphs (simulator, CA node, monitor) under the namespaces /w0 ... /wN-1,
served and recorded by one test manager; ``--remote-workers K`` leaves the
last K of them to other hosts (``scripts/run_worker.py``, with
``--interface``/``--peers`` for DDS beyond localhost). ``--backend direct``
runs the same campaign in-process, without DDS and without MCAP files, for
speed; with ``--workers N`` on Ray (a local Ray by default, an existing
cluster with ``--ray-address``). For a given N and seed, the asked points,
the verdicts and the journal are the same on every run and on both
backends, whatever the timing (N = 2 may ask other points than N = 1).
``--resume`` uses the N of the journal.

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

from test_manager.orchestration.bench import load_bench_campaign  # noqa: E402
from test_manager.search.campaign import CampaignConfig  # noqa: E402
from test_manager.search.case import CampaignError  # noqa: E402
from test_manager.runs.journal import JournalError  # noqa: E402
from test_manager.runs.session import SessionError, check_journal  # noqa: E402
from test_manager.orchestration.isolation import (LOCALHOST, DomainAllocationError,  # noqa: E402
                                                  NetworkError, allocate_domain, network_mode,
                                                  participant_range)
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
                        help="simulations at once (default 1; with --resume, the journal's): "
                             "over DDS, N worker graphs under the namespaces /w0 ... /wN-1; "
                             "with --backend direct, N Ray workers")
    parser.add_argument("--remote-workers", type=int, default=0, metavar="K",
                        help="of the N workers, K (the last ones) run on other hosts, started "
                             "there with scripts/run_worker.py; the bench prints the command "
                             "and waits for them (default 0)")
    parser.add_argument("--remote-wait-timeout", type=float, default=300.0, metavar="S",
                        help="with --remote-workers: how long to wait for them (default 300)")
    parser.add_argument("--interface", default=None, metavar="IF_OR_ADDR",
                        help="network mode: DDS on this network interface (name or IPv4 "
                             "address) instead of localhost only, for workers on other hosts")
    parser.add_argument("--peers", default=None, metavar="HOST,...",
                        help="network mode: other hosts to discover by unicast (worker hosts "
                             "name this host in theirs; this host needs none)")
    parser.add_argument("--ray-address", default=None, metavar="ADDR",
                        help="with --backend direct: join the Ray cluster at ADDR (e.g. "
                             "HOST:6379) instead of starting a local Ray")
    args = parser.parse_args(argv)
    if args.backend == "direct" and args.ca == "external":
        parser.error("--ca external needs --backend dds")
    if args.workers is not None and args.workers < 1:
        parser.error("--workers must be >= 1")
    if args.remote_workers < 0:
        parser.error("--remote-workers must be >= 0")
    if args.remote_workers and args.backend != "dds":
        parser.error("--remote-workers needs --backend dds")
    if args.remote_workers and args.workers is not None and args.remote_workers > args.workers:
        parser.error(f"--remote-workers {args.remote_workers} exceeds --workers {args.workers}")
    if (args.interface is not None or args.peers is not None) and args.backend != "dds":
        parser.error("--interface and --peers need --backend dds")
    if args.ray_address is not None and args.backend != "direct":
        parser.error("--ray-address needs --backend direct")
    for name in ("ca_wait_timeout", "stall_timeout", "remote_wait_timeout"):
        if not getattr(args, name) > 0:
            parser.error(f"--{name.replace('_', '-')} must be > 0")
    if args.max_restarts < 0:
        parser.error("--max-restarts must be >= 0")
    return args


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
    args.network = None
    if args.interface is not None or args.peers is not None:
        peers = [p for p in (args.peers or "").split(",") if p]
        args.network = network_mode(args.interface, peers)
    if args.resume is None:
        args.workers = args.workers or 1
        check_remote_workers(args)
        return load_bench_campaign((args.campaign or ROOT / "campaigns" / "default.yaml"))
    run_dir = args.resume.resolve()
    copy = run_dir / CAMPAIGN_COPY
    if not copy.is_file():
        raise SessionError(f"{run_dir} is not a campaign run folder (no {CAMPAIGN_COPY})")
    stored = load_bench_campaign(copy)
    if args.campaign is not None and load_bench_campaign(args.campaign).fingerprint() \
            != stored.fingerprint():
        raise SessionError(f"{args.campaign} is not the campaign of {run_dir} "
                           f"({stored.name}); resume without --campaign")
    check = check_journal(run_dir, stored)
    if args.workers is not None and args.workers != check.workers:
        raise SessionError(f"the journal of {run_dir} was written with {check.workers} "
                           f"worker(s), not --workers {args.workers}; the order of its runs "
                           f"depends on that number, so resume without --workers")
    args.workers, args.journal_warnings = check.workers, check.warnings
    check_remote_workers(args)
    return stored


def check_remote_workers(args: argparse.Namespace) -> None:
    if args.remote_workers > args.workers:
        raise SessionError(f"--remote-workers {args.remote_workers} exceeds the campaign's "
                           f"{args.workers} worker(s)")


def prepare_run_dir(args: argparse.Namespace, config: CampaignConfig) -> tuple[Path, Path]:
    """The run folder and the campaign file inside it (the one every node reads).

    A new folder appears complete or not at all: the campaign copy is
    written under a temporary name and renamed, and a folder whose copy
    cannot be written is removed again.
    """
    if args.resume is not None:
        run_dir = args.resume.resolve()
        return run_dir, run_dir / CAMPAIGN_COPY
    source = (args.campaign or ROOT / "campaigns" / "default.yaml").resolve()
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
        shutil.copyfile(source, copy.with_name(CAMPAIGN_COPY + ".partial"))
        os.replace(copy.with_name(CAMPAIGN_COPY + ".partial"), copy)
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
        if args.backend == "dds":  # before the run folder: it may be refused
            lease = allocate_domain(args.domain_id, network=args.network or LOCALHOST,
                                    peers_range=participant_range(args.workers))
        run_dir, campaign_file = prepare_run_dir(args, config)
        say(f"campaign {config.name!r} ({len(config.cases)} case(s), "
            f"{len(config.requirements)} requirement(s), {config.mode} mode, "
            f"{args.backend} backend) in {run_dir}")
        for warning in args.journal_warnings:
            say(f"warning: {warning}")
        options = Options(run_dir=run_dir, resume=args.resume is not None, ca=args.ca,
                          ca_wait_timeout=args.ca_wait_timeout,
                          stall_timeout=args.stall_timeout, max_restarts=args.max_restarts,
                          workers=args.workers, ray_address=args.ray_address,
                          remote_workers=args.remote_workers,
                          remote_wait_timeout=args.remote_wait_timeout)
        started = time.monotonic()
        if args.backend == "direct":
            run_direct(config, options, say, autosim_env.runtime_env())
        else:
            DDSCampaign(config, campaign_file, options, autosim_env.runtime_env(), say,
                        lease).run()
        wall = time.monotonic() - started
    except (CampaignError, SessionError, JournalError, CampaignFailed,
            DomainAllocationError, NetworkError) as error:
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
