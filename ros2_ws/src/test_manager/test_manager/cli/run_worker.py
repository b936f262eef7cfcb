"""Run one worker graph of a campaign on this host: ``python3 scripts/run_worker.py --namespace /wK --domain-id D``.

The campaign runs on another host (``run_campaign.py --workers N
--remote-workers K --interface IF``), which prints this command for each of
its remote workers. This script joins that campaign's ROS domain, reads
what to start from the bench (``/autosim/worker_config``: the monitor's
requirements, the simulator's timing, which CA node), and starts the
simulator, the CA node and the STL monitor under the namespace ``/wK``. The
test manager on the campaign's host serves this simulator its runs and
records them; a node that dies here is reported and the graph restarted
(``--max-restarts``), its run going to the next worker that asks. The
script ends with 0 once the campaign is done.

DDS stays on localhost unless ``--interface`` or ``--peers`` is given:
then it uses that interface (a name or an IPv4 address of this host;
without it, the one that reaches the first peer) and discovers the hosts in
``--peers`` (the campaign's host, at least) by unicast. The host needs this
checkout, set up (``python3 scripts/run_tests.py --collect-only -q`` or any
script does it). Errors (a bad option, no bench, a namespace the campaign
does not wait for) are one line and exit status 2.
"""
from __future__ import annotations

import argparse
import re
import signal
import sys
import time

from ..orchestration.isolation import (LOCALHOST, DomainAllocationError, NetworkError,
                                       check_domain_id, domain_env, isolate_process,
                                       network_mode)
from ..orchestration.orchestrator import CampaignFailed, StatusListener, wait_for_external_ca
from ..orchestration.supervisor import Supervisor
from ..orchestration.workers import WorkerConfigError, WorkerGraph, check_worker_config
from .checkout import Checkout
from .outputs import OutputError, output_folder
from .parser import ArgumentParser

NAMESPACE = re.compile(r"/[A-Za-z_][A-Za-z0-9_]*")


class WorkerFailed(RuntimeError):
    """The worker graph cannot go on."""


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = ArgumentParser(prog="run_worker.py", description=__doc__.split("\n\n")[1],
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--namespace", required=True, metavar="/wK",
                        help="this worker's namespace, as the campaign's host printed it")
    parser.add_argument("--domain-id", type=int, required=True, metavar="D",
                        help="the campaign's ROS domain")
    parser.add_argument("--peers", default=None, metavar="HOST,...",
                        help="hosts to discover by unicast: the campaign's host, at least")
    parser.add_argument("--interface", default=None, metavar="IF_OR_ADDR",
                        help="this host's network interface for DDS (name or IPv4 address)")
    parser.add_argument("--wait-timeout", type=float, default=300.0, metavar="S",
                        help="how long to wait for the campaign's bench (default 300)")
    parser.add_argument("--max-restarts", type=int, default=2,
                        help="how often the worker graph is restarted after a node died "
                             "(default 2)")
    parser.add_argument("--logs", default=None, metavar="DIR",
                        help="node logs (default: runs/worker-<K>-<time>/)")
    args = parser.parse_args(argv)
    if NAMESPACE.fullmatch(args.namespace) is None:
        parser.error(f"--namespace {args.namespace!r} is not a ROS namespace like /w1")
    if not args.wait_timeout > 0:
        parser.error("--wait-timeout must be > 0")
    if args.max_restarts < 0:
        parser.error("--max-restarts must be >= 0")
    return args


def say(line: str) -> None:
    print(f"[autosim worker] {line}", flush=True)


def run(args: argparse.Namespace, checkout: Checkout) -> None:
    logs = output_folder("--logs", args.logs or checkout.runs /
                         f"worker-{args.namespace.strip('/')}-{time.strftime('%Y%m%d-%H%M%S')}")
    domain = check_domain_id(args.domain_id)
    peers = [p for p in (args.peers or "").split(",") if p]
    where = network_mode(args.interface, peers) if args.interface or peers else LOCALHOST
    env = domain_env(domain, where, base=checkout.env)
    isolate_process(env)  # the listener below is a participant too
    say(f"{args.namespace} joins ROS domain {domain} ({where.describe()}); waiting up to "
        f"{args.wait_timeout:g} s for the campaign's bench; node logs in {logs}")
    listener = StatusListener(domain)
    supervisor = Supervisor(env, logs)
    graph = None
    try:
        listener.follow_worker_config()
        deadline = time.monotonic() + args.wait_timeout
        while listener.worker_config is None:
            if time.monotonic() > deadline:
                raise WorkerFailed(
                    f"no campaign's bench heard in ROS domain {domain} within "
                    f"{args.wait_timeout:g} s ({where.describe()}); is run_campaign.py "
                    "running with --remote-workers, and do --interface/--peers reach it?")
            listener.spin(0.2)
        config = check_worker_config(listener.worker_config, args.namespace)
        say(f"campaign {config['campaign']!r}: starting {', '.join(config['nodes'])}")
        graph = WorkerGraph(supervisor, args.namespace, config["nodes"])
        graph.start_peers()
        if config["ca"] == "external":
            wait_for_external_ca(listener, (args.namespace,), env, where, args.wait_timeout,
                                 say, supervisor.exited)
        graph.start_simulator()
        while True:
            listener.spin(0.2)
            for exit_ in supervisor.exited():
                if not supervisor.has_exited(exit_.name):
                    continue  # restarted meanwhile, with the rest of the graph
                outcome = graph.handle(exit_, args.max_restarts, say)
                if outcome == "done":
                    say("campaign done")
                    return
                if outcome == "failed":
                    raise WorkerFailed(f"{graph.title} died {graph.restarts + 1} times; gave up "
                                       f"after {graph.restarts} restarts; logs in {logs}")
    finally:
        supervisor.stop(graph.stop_order() if graph is not None else ())
        listener.close()


def main(argv: list[str], checkout: Checkout) -> int:
    """``run_worker.py ARGV`` in ``checkout``: the exit status (module docstring)."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    args = parse_args(argv)
    try:
        run(args, checkout)
    except (DomainAllocationError, NetworkError, WorkerConfigError, CampaignFailed,
            OutputError) as error:
        print(f"run_worker: {error}", file=sys.stderr)
        return 2
    except WorkerFailed as error:
        print(f"run_worker: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("run_worker: interrupted; its run in progress goes to another worker",
              file=sys.stderr)
        return 130
    return 0
