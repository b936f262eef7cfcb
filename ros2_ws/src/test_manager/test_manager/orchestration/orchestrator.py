"""Run a campaign: the DDS node graph as supervised processes, or the direct backend.

DDS backend: the test manager, the STL monitor, the CA node (the built-in
BC-MPC or one of its flawed variants, ``ca="bcmpc:<variant>"``, unless the
user brings their own, ``ca="external"``; see ``ca.py``) and the simulator each run as
their own OS process, in a ROS domain of their own with localhost-only
discovery. The orchestrator listens to ``test_manager/status`` for progress
and watches the processes:

- a node that exits, or a campaign that makes no progress for
  ``stall_timeout`` seconds, is reported by name with the tail of its log;
  the whole graph is then stopped and started again on the same run folder,
  which resumes from the journal, so the interrupted run is simply run
  again (at most ``max_restarts`` times);
- the test manager ends with ``CA_STALLED_EXIT`` when runs in a row got no
  CA setpoint in time (a hung CA node): handled like a node that exited;
  with ``STORAGE_ERROR_EXIT`` when the run folder cannot take a run's file or
  journal line (e.g. a full disk): the campaign stops, as a restart cannot
  help, and says how to resume once there is space;
- Ctrl-C / SIGTERM stops every node in order (simulator first, test manager
  last, so the journal and every MCAP file are finished) and tells the user
  how to resume.

With a :class:`~.live_view.LiveView` (``--live``) the same listener also
forwards the graph's topics to it, for Foxglove.

Direct backend: the same ``CampaignSession`` drives ``direct.simulate``
(with the same CA choice) without DDS and without MCAP files: in this process with one worker, or
``workers`` at once on Ray (``test_manager.orchestration.pool``; a local Ray
by default, an existing cluster with ``ray_address``), deterministic for a
given number of workers (``test_manager.runs.schedule``). On Ctrl-C or
SIGTERM it waits for the runs in flight that finished runs wait for (their
results are journaled in ask order), so that every finished run is
journaled; a second Ctrl-C abandons them.
"""
from __future__ import annotations

import json
import signal
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from vessel_sim.core import EndReason

from .bench import SCENARIOS_DIR, complete_parameters, requirement_specs
from ..search.campaign import CampaignConfig
from .ca import BCMPC, EXTERNAL, bcmpc_variant
from .console import CampaignConsole
from .isolation import DomainLease
from .live_view import STATUS_TOPIC, STATUS_TYPE, WORKER_TOPICS, LiveView
from .pool import Job, JobResult, PoolError, SimSettings, SimulationPool, open_pool
from ..runs.journal import JournalWarning
from ..runs.session import CampaignSession, Progress
from ..search.verifier import Verdict
from .supervisor import (CA_STALLED_EXIT, CONFIG_ERROR_EXIT, STORAGE_ERROR_EXIT, Exit,
                         Supervisor)

# Stop order: the simulator ends its run (ABORTED), the manager goes last and
# finishes the journal and the run's MCAP file.
STOP_ORDER = ("vessel_sim", "bcmpc_ca", "stl_monitor", "test_manager")
# With a live view the simulator also waits, before every run, for the live
# view's readers of traffic and run events (its defaults: CA node, monitor and
# recorder; monitor and manager), so the view misses no run to slow discovery.
LIVE_READERS = {"traffic_subscribers": 3 + 1, "event_subscribers": 2 + 1}


class CampaignFailed(RuntimeError):
    """The campaign cannot go on; the message says why and what to look at."""


class Interrupted(Exception):
    """The user asked the campaign to stop (SIGINT or SIGTERM)."""


def _raise_interrupted(_signum: int, _frame: object) -> None:
    raise Interrupted()


@dataclass
class Options:
    run_dir: Path
    resume: bool
    ca: str = BCMPC
    """The CA system under test (``ca.py``)."""
    ca_wait_timeout: float = 300.0
    stall_timeout: float = 180.0
    max_restarts: int = 2
    workers: int = 1
    ray_address: str | None = None


def run_direct(config: CampaignConfig, options: Options, console: CampaignConsole,
               env: Mapping[str, str] | None = None) -> None:
    """The campaign through the direct backend with ``options.workers`` workers
    (module docstring); ``env``: the bench's environment, for Ray workers on a
    cluster. Warnings of the journal's replay are left to the caller, which
    reports them when it checks the run folder (``session.check_journal``)."""
    settings = SimSettings(tuple(requirement_specs(config)), config.sim.sample_period,
                           config.sim.ca_period, options.ca)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", JournalWarning)
        session = CampaignSession(config, options.run_dir, complete_parameters,
                                  resume=options.resume, workers=options.workers)
    say = console.say
    previous = signal.signal(signal.SIGTERM, _raise_interrupted)
    runner = None
    try:
        if session.replayed:
            say(f"resumed: replayed {session.replayed} journaled runs")
        console.update(session.progress(), len(session.journal.records))
        pool = open_pool(settings, options.workers, address=options.ray_address, env=env)
        runner = _DirectRunner(session, pool, console)
        if options.workers > 1 or options.ray_address:
            say(f"{options.workers} workers on "
                + (f"the Ray cluster at {options.ray_address}" if options.ray_address
                   else "a local Ray"))
        runner.run()
    except (KeyboardInterrupt, Interrupted):
        if runner is not None:
            runner.drain()
        raise Interrupted() from None
    except PoolError as error:
        raise CampaignFailed(f"{error}\nevery finished run is journaled; continue with "
                             f"--resume {options.run_dir}") from None
    finally:
        signal.signal(signal.SIGTERM, previous)
        if runner is not None:
            runner.pool.close()
        session.close()


class _DirectRunner:
    """Hands the session's runs to the pool's workers and its results back."""

    def __init__(self, session: CampaignSession, pool: SimulationPool,
                 console: CampaignConsole) -> None:
        self.session = session
        self.pool = pool
        self.console = console
        self.say = console.say
        self.workers = [f"w{k}" for k in range(pool.workers)]
        self.busy: dict[str, str] = {}  # run id -> worker simulating it

    def run(self) -> None:
        while True:
            for worker in self.workers:
                if worker in self.busy.values():
                    continue
                run = self.session.next_run(worker)
                if run is None:
                    break
                self.pool.submit(run.run_id, Job(run.scenario, dict(run.scenario_parameters),
                                                 run.run_id, run.scenario_source))
                self.busy[run.run_id] = worker
            if not self.busy:
                if self.session.done:
                    return
                raise CampaignFailed("no run to simulate, but the campaign is not done "
                                     "(a bug in the schedule); every finished run is journaled")
            for run_id, result in self.pool.wait(timeout=1.0):
                self._complete(run_id, result)
            for run_id in [r for r in self.busy if self.session.is_cancelled(r)]:
                self.pool.abandon(run_id)  # its search is decided: the run is of no use
                del self.busy[run_id]

    def drain(self) -> None:
        """After an interrupt: finish the runs in flight that finished runs wait for,
        so that those are journaled too; abandon the rest."""
        blocking = self._blocking()
        if blocking:
            self.say(f"interrupted: finishing {len(blocking)} run(s) in flight that "
                     f"{len(self.session.held)} finished run(s) wait for, to journal them in "
                     "ask order (Ctrl-C again to abandon them)")
        try:
            while blocking:
                for run_id in [r for r in self.busy if r not in blocking]:
                    self.pool.abandon(run_id)
                    del self.busy[run_id]
                for run_id, result in self.pool.wait(timeout=1.0):
                    self._complete(run_id, result)
                blocking = self._blocking()
        except PoolError as error:
            self.say(f"interrupted: {error}; the runs after it are not journaled")

    def _blocking(self) -> list[str]:
        """Runs in flight that come before a finished run waiting for its turn."""
        held = set(self.session.held)
        if not held:
            return []
        runs = [run.run_id for run in self.session.outstanding]
        last = max(runs.index(run_id) for run_id in held)
        return [run_id for run_id in runs[:last] if run_id not in held and run_id in self.busy]

    def _complete(self, run_id: str, result: JobResult) -> None:
        self.busy.pop(run_id, None)
        journaled = len(self.session.journal.records)
        self.session.complete(
            run_id, valid=result.valid, robustness=result.robustness, reason=result.reason,
            end_reason=EndReason(result.end_reason).name.lower(), samples=result.samples,
            fallbacks=result.fallbacks, timings={"simulate": result.seconds})
        if run_id in self.session.held:
            self.say(f"{run_id}: finished; it is journaled after the runs asked before it")
        records = self.session.journal.records
        for position in range(journaled, len(records)):  # in ask order, when told
            record = records[position]
            self.console.update(self.session.progress(), position + 1,
                                record.run_id + (" (cancelled)" if record.status == "cancelled"
                                                 else ""))


class StatusListener:
    """An rclpy node in the campaign's domain that follows ``test_manager/status``."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from autosim_contract import SETPOINT, STATUS, TOPIC_QOS, TRAFFIC
        from autosim_msgs.msg import CampaignStatus

        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = rclpy.create_node("autosim_orchestrator", context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.status: CampaignStatus | None = None
        self.changed_at = time.monotonic()
        self._live: Callable[[object], None] | None = None  # forwards the status
        self._topics = (TRAFFIC, SETPOINT)
        self.node.create_subscription(CampaignStatus, STATUS, self._on_status,
                                      TOPIC_QOS[STATUS])

    def _on_status(self, msg) -> None:
        self.status = msg
        self.changed_at = time.monotonic()
        if self._live is not None:
            self._live(msg)

    def serve(self, live: LiveView) -> None:
        """Forward every worker's live topics (``live_view.served_topics``) to ``live``.

        Streams are read best effort: a live view that falls behind drops
        samples instead of slowing the lock-step loop (a reliable KEEP_ALL
        reader would hold the simulator back).
        """
        import autosim_msgs.msg
        from autosim_contract import ROUTE, TOPIC_QOS, TRAFFIC
        from rclpy.qos import QoSProfile, QoSReliabilityPolicy
        from rclpy.serialization import deserialize_message, serialize_message

        lossy = QoSProfile(depth=200, reliability=QoSReliabilityPolicy.BEST_EFFORT)
        decoders = {TRAFFIC: live.traffic, ROUTE: live.route}  # the scene's sources
        for namespace in live.namespaces:
            for topic, type_name in WORKER_TOPICS.items():
                name = f"{namespace}/{topic}"
                msg_type = getattr(autosim_msgs.msg, type_name.rsplit("/", 1)[1])

                def forward(data: bytes, name=name, type_name=type_name, msg_type=msg_type,
                            decode=decoders.get(topic), namespace=namespace) -> None:
                    live.forward(name, type_name, data)
                    if decode is not None:
                        decode(namespace, deserialize_message(data, msg_type))
                self.node.create_subscription(msg_type, name, forward,
                                              TOPIC_QOS[ROUTE] if topic == ROUTE else lossy,
                                              raw=True)
        # The status the console shows, from its own subscription (re-serialised:
        # CDR is deterministic), so the view and the console never disagree.
        self._live = lambda msg: live.forward(STATUS_TOPIC, STATUS_TYPE,
                                              serialize_message(msg))

    def spin(self, seconds: float) -> None:
        """Handle callbacks for ``seconds`` (all that arrive, e.g. a live view's stream)."""
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            self.executor.spin_once(timeout_sec=left)

    def external_ca_present(self) -> bool:
        """Something other than our nodes subscribes to traffic and publishes setpoints."""
        traffic, setpoint = self._topics
        ours = {"stl_monitor", "test_manager", "vessel_sim", "autosim_orchestrator"}
        subscribers = {i.node_name for i in self.node.get_subscriptions_info_by_topic(
            self.node.resolve_topic_name(traffic))}
        publishers = {i.node_name for i in self.node.get_publishers_info_by_topic(
            self.node.resolve_topic_name(setpoint))}
        return bool(subscribers - ours) and bool(publishers - ours)

    def progress(self) -> tuple[list[Progress], int]:
        """The last status: its entries and the runs finished (valid and invalid)."""
        msg = self.status
        if msg is None:
            return [], 0
        return [Progress(c, r, int(n), float(lcb), Verdict(v))
                for c, r, n, lcb, v in zip(msg.case_names, msg.requirement_names,
                                           msg.simulations, msg.min_lcb, msg.verdicts)], \
            int(msg.total_simulations + msg.invalid_runs)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


class DDSCampaign:
    """The campaign as a supervised graph of node processes (module docstring)."""

    def __init__(self, config: CampaignConfig, campaign_file: Path, options: Options,
                 env: dict[str, str], console: CampaignConsole, lease: DomainLease, *,
                 live: LiveView | None = None) -> None:
        """``lease``: the campaign's ROS domain, held (and closed) by the caller;
        ``live``: a live view to feed (``--live``), also the caller's to close."""
        self.config = config
        self.campaign_file = campaign_file
        self.options = options
        self.base_env = env
        self.console = console
        self.say = console.say
        self.lease = lease
        self.live = live

    def run(self) -> None:
        lease = self.lease
        env = lease.env(self.base_env)
        self.say(f"ROS domain {lease.domain_id} (ROS_DOMAIN_ID={lease.domain_id}, discovery "
                 "and transports on localhost only); node logs in "
                 f"{self.options.run_dir / 'logs'}")
        lease.isolate_this_process()  # the status listener below is a participant too
        listener = StatusListener(lease.domain_id)
        if self.live is not None:
            listener.serve(self.live)
        supervisor = Supervisor(env, self.options.run_dir / "logs")
        previous = signal.signal(signal.SIGTERM, _raise_interrupted)
        resume = self.options.resume
        try:
            for attempt in range(self.options.max_restarts + 1):
                problem = self._run_graph(supervisor, listener, resume)
                supervisor.stop(STOP_ORDER)
                if problem is None:
                    if self.live is not None:
                        listener.spin(0.5)  # the last status and samples reach the viewers
                    return
                self.say(problem)
                if attempt == self.options.max_restarts:
                    raise CampaignFailed(f"{problem}\ngave up after {attempt} restarts; "
                                         "node logs are in " + str(self.options.run_dir / "logs"))
                self.say("restarting the node graph; the campaign resumes from its journal")
                resume = True
        except KeyboardInterrupt:
            raise Interrupted() from None
        finally:
            signal.signal(signal.SIGTERM, previous)
            supervisor.stop(STOP_ORDER)
            listener.close()

    def _run_graph(self, supervisor: Supervisor, listener: StatusListener,
                   resume: bool) -> str | None:
        """Start the graph and watch it; None when the campaign is done, else the problem."""
        sim = self.config.sim
        copies = self.options.run_dir / SCENARIOS_DIR
        supervisor.start("test_manager", "test_manager.manager_node", {
            "campaign": str(self.campaign_file), "run_dir": str(self.options.run_dir),
            "scenario_copies": str(copies) if copies.is_dir() else "", "resume": resume,
            "ca": self.options.ca})
        supervisor.start("stl_monitor", "stl_monitor.monitor_node", {
            "requirements": json.dumps(requirement_specs(self.config))})
        if self.options.ca == EXTERNAL:
            self._wait_for_external_ca(supervisor, listener)
        else:
            supervisor.start("bcmpc_ca", "bcmpc_ca.ca_node",
                             {"variant": bcmpc_variant(self.options.ca)})
        if self.live is not None:
            self._wait_for_status(supervisor, listener)
        supervisor.start("vessel_sim", "vessel_sim.sim_node", {
            "sample_period": sim.sample_period, "ca_period": sim.ca_period,
            "ca_timeout": sim.ca_timeout, **(LIVE_READERS if self.live is not None else {})})
        listener.changed_at = time.monotonic()
        shown = None
        while True:
            listener.spin(0.2)
            if listener.status is not shown:
                shown = listener.status
                self.console.update(*listener.progress())
            for exit_ in supervisor.exited():
                outcome = self._judge_exit(exit_, supervisor)
                if outcome != "running":
                    return outcome
            if time.monotonic() - listener.changed_at > self.options.stall_timeout:
                return (f"no run finished in {self.options.stall_timeout:g} s: the campaign "
                        "is stalled; last lines of each node:\n" + "\n".join(
                            f"--- {name}\n{node.tail(8)}"
                            for name, node in supervisor.nodes.items()))

    def _judge_exit(self, exit_: Exit, supervisor: Supervisor) -> str | None:
        if exit_.name == "test_manager" and exit_.code == 0:
            return None  # campaign finished
        if exit_.name == "test_manager" and exit_.code == CONFIG_ERROR_EXIT:
            raise CampaignFailed(f"the test manager refused the campaign:\n{exit_.tail}")
        if exit_.name == "test_manager" and exit_.code == STORAGE_ERROR_EXIT:
            # Restarting cannot help: the run folder itself cannot take more.
            raise CampaignFailed(
                f"the test manager cannot write to the run folder {self.options.run_dir} "
                "(disk full or not writable); the run in progress was not journaled. Last "
                f"lines of its log:\n{exit_.tail}\nFree space, then continue with:\n"
                f"    python3 scripts/run_campaign.py --resume {self.options.run_dir}")
        if exit_.name == "test_manager" and exit_.code == CA_STALLED_EXIT:
            # A hung CA node is a stalled node: restart the graph (our CA node too).
            return ("the CA node stopped answering; last lines of the test manager's "
                    f"log:\n{exit_.tail}")
        if exit_.name == "vessel_sim" and exit_.code == 0:
            supervisor.wait("test_manager", 30.0)  # the manager exits right after DONE
            return "running"
        return (f"node {exit_.name} exited unexpectedly with code {exit_.code}; "
                f"last lines of its log:\n{exit_.tail}")

    def _wait_for_status(self, supervisor: Supervisor, listener: StatusListener,
                         timeout: float = 60.0) -> None:
        """Hold the first run until the listener hears the manager's status, so a live
        view shows the campaign from its start (discovery can take seconds)."""
        deadline = time.monotonic() + timeout
        while listener.status is None and time.monotonic() < deadline:
            if supervisor.exited():
                return  # a node died: the main loop judges it
            listener.spin(0.1)
        if listener.status is None:
            self.say(f"the live view has not heard the test manager within {timeout:g} s; "
                     "starting anyway")

    def _wait_for_external_ca(self, supervisor: Supervisor, listener: StatusListener) -> None:
        domain = supervisor.env["ROS_DOMAIN_ID"]
        self.say("waiting for your CA node: start it with\n"
                 f"    export ROS_DOMAIN_ID={domain} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST\n"
                 "it must subscribe to sim/traffic and publish ca/setpoint "
                 "(see docs/interface.md); waiting up to "
                 f"{self.options.ca_wait_timeout:g} s")
        deadline = time.monotonic() + self.options.ca_wait_timeout
        while not listener.external_ca_present():
            if time.monotonic() > deadline:
                raise CampaignFailed(
                    f"no CA node appeared in ROS domain {domain} within "
                    f"{self.options.ca_wait_timeout:g} s (nothing outside the bench "
                    "subscribes to sim/traffic and publishes ca/setpoint)")
            for exit_ in supervisor.exited():
                raise CampaignFailed(f"node {exit_.name} exited while waiting for the CA "
                                     f"node:\n{exit_.tail}")
            listener.spin(0.2)
        self.say("CA node found; starting the simulator")
