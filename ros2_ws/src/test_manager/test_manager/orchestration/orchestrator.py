"""Run a campaign: the DDS node graph as supervised processes, or the direct backend.

DDS backend: the test manager and N worker graphs (``workers``: simulator,
STL monitor and CA node, the built-in BC-MPC or one of its flawed variants,
``ca="bcmpc:<variant>"``, unless the user brings their own CA,
``ca="external"``; see ``ca.py``), each node its own OS process, in a ROS domain of their
own (localhost-only discovery unless the lease names a network,
``isolation.network_mode``). One worker graph runs at the root namespace;
N run under ``/w0`` … ``/w{N-1}`` (``test_manager.orchestration.workers``),
the last ``remote_workers`` of them on other hosts (``scripts/run_worker.py``;
the bench prints the command and waits for them). The orchestrator listens
to ``/test_manager/status`` for progress and watches the processes:

- a node of a worker graph that exits is reported by name with the tail of
  its log, and that worker graph is stopped and started again (at most
  ``max_restarts`` times per graph; then the other workers go on without
  it); the test manager keeps running and gives the dead worker's run to
  the next worker that asks, so the campaign goes on;
- the test manager exiting, or a campaign that makes no progress for
  ``stall_timeout`` seconds, stops everything and starts it again on the
  same run folder, which resumes from the journal (at most ``max_restarts``
  times);
- the test manager ends with ``CA_STALLED_EXIT`` when runs in a row of one
  worker got no CA setpoint in time (a hung CA node): handled like a node
  that exited; with ``STORAGE_ERROR_EXIT`` when the run folder cannot take a
  run's file or journal line (e.g. a full disk): the campaign stops, as a
  restart cannot help, and says how to resume once there is space;
- Ctrl-C / SIGTERM: the test manager is asked (SIGINT) to finish the runs in
  flight that finished runs wait for, so that every finished run is
  journaled in ask order (a second Ctrl-C abandons them); then every node
  is stopped, simulators first, and the user told how to resume. The
  manager finishes every MCAP file, those of unfinished runs as aborted.

With a :class:`~.live_view.LiveView` (``--live``) the same listener also
forwards every worker's topics to it, for Foxglove.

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
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from vessel_sim.core import EndReason

from .composition import complete_parameters, loop_settings, requirement_specs, run_seed_of
from ..search.campaign import CampaignConfig
from . import nmea_gateway
from .ca import BCMPC, EXTERNAL, is_nmea
from .console import CampaignConsole
from .isolation import DomainLease, Network, user_exports
from .live_view import STATUS_TOPIC, STATUS_TYPE, WORKER_TOPICS, LiveView
from .pool import Job, JobResult, PoolError, SimSettings, SimulationPool, open_pool
from ..runs.journal import JournalWarning
from ..runs.manager import worker_namespaces, worker_topic
from ..runs.run_folder import RunFolder
from ..runs.session import CampaignSession, Progress
from ..search.verifier import Verdict
from .supervisor import (CA_STALLED_EXIT, CONFIG_ERROR_EXIT, STORAGE_ERROR_EXIT, Exit,
                         Supervisor)
from .workers import WORKER_STOP_ORDER, WorkerGraph, stop_order, worker_config

# Stop order of a one-worker graph: the simulator ends its run (ABORTED), the
# manager goes last and finishes the journal and the run's MCAP file
# (workers.stop_order for N workers).
STOP_ORDER = (*WORKER_STOP_ORDER, "test_manager")


class CampaignFailed(RuntimeError):
    """The campaign cannot go on; the message says why and what to look at."""


class Interrupted(BaseException):
    """The user asked the campaign to stop (SIGINT or SIGTERM).

    A ``BaseException``, as ``KeyboardInterrupt`` is: raised by the SIGTERM
    handler wherever the main thread is, it must not be caught by an
    ``except Exception`` on its way, such as the planner's failure guard
    (which turned it into a fallback decision of a run that was then
    journaled as valid, and the campaign went on)."""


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
    remote_workers: int = 0
    remote_wait_timeout: float = 300.0

    @property
    def folder(self) -> RunFolder:
        return RunFolder(self.run_dir)


def run_direct(config: CampaignConfig, options: Options, console: CampaignConsole,
               env: Mapping[str, str] | None = None) -> None:
    """The campaign through the direct backend with ``options.workers`` workers
    (module docstring); ``env``: the bench's environment, for Ray workers on a
    cluster. Warnings of the journal's replay are left to the caller, which
    reports them when it checks the run folder (``session.check_journal``)."""
    settings = SimSettings(tuple(requirement_specs(config)), config.sim.sample_period,
                           config.sim.ca_period, options.ca,
                           loop_settings(config.sim))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", JournalWarning)
        session = CampaignSession(config, options.run_dir, complete_parameters,
                                  resume=options.resume, workers=options.workers,
                                  run_seed=run_seed_of)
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
                                                 run.run_id, run.scenario_source, run.seed))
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
    """An rclpy node in the campaign's domain: it follows ``/test_manager/status``,
    watches the ROS graph and publishes the worker configuration (``offer``)."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from autosim_contract import STATUS, TOPIC_QOS, WORKER_CONFIG
        from autosim_msgs.msg import CampaignStatus
        from std_msgs.msg import String

        self._rclpy = rclpy
        self._string = String
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = rclpy.create_node("autosim_orchestrator", context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.status: CampaignStatus | None = None
        # Every status since the console last looked: it shows each finished
        # run, however fast the runs follow each other.
        self.unshown: list[CampaignStatus] = []
        self.worker_config: str | None = None
        self.changed_at = time.monotonic()
        self._live: Callable[[object], None] | None = None  # forwards the status
        self.node.create_subscription(CampaignStatus, STATUS, self._on_status,
                                      TOPIC_QOS[STATUS])
        self._config_qos = TOPIC_QOS[WORKER_CONFIG]
        self._config_topic = WORKER_CONFIG
        self._config_pub = None

    def _on_status(self, msg) -> None:
        self.status = msg
        self.unshown.append(msg)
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
        from autosim_contract import (PERCEPTION, PROBE_RUN_ID, ROBUSTNESS, ROUTE, RUN_EVENT,
                                      STATIC_OBSTACLES, TOPIC_QOS, TRUTH)
        from rclpy.qos import QoSProfile, QoSReliabilityPolicy
        from rclpy.serialization import deserialize_message, serialize_message

        lossy = QoSProfile(depth=200, reliability=QoSReliabilityPolicy.BEST_EFFORT)
        # The scene's sources, the robustness rows the plot reads, and the run's
        # case (its START), whose datum puts the run on the map.
        decoders = {TRUTH: live.truth, PERCEPTION: live.perception, ROUTE: live.route,
                    STATIC_OBSTACLES: live.static_obstacles, ROBUSTNESS: live.robustness,
                    RUN_EVENT: live.run_event}
        for namespace in live.namespaces:
            for topic, type_name in WORKER_TOPICS.items():
                name = f"{namespace}/{topic}"
                msg_type = getattr(autosim_msgs.msg, type_name.rsplit("/", 1)[1])

                def forward(data: bytes, name=name, type_name=type_name, msg_type=msg_type,
                            decode=decoders.get(topic), namespace=namespace) -> None:
                    if decode is not None:
                        msg = deserialize_message(data, msg_type)
                        if msg.run_id == PROBE_RUN_ID:
                            return  # the simulator's start-up probe is no run
                        decode(namespace, msg)
                    live.forward(name, type_name, data)
                self.node.create_subscription(msg_type, name, forward,
                                              TOPIC_QOS[topic]
                                              if topic in (ROUTE, STATIC_OBSTACLES) else lossy,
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

    def offer(self, worker_config: Mapping[str, object]) -> None:
        """Publish ``worker_config`` (latched) for worker graphs on other hosts."""
        if self._config_pub is None:
            self._config_pub = self.node.create_publisher(self._string, self._config_topic,
                                                          self._config_qos)
        self._config_pub.publish(self._string(data=json.dumps(worker_config)))

    def follow_worker_config(self) -> None:
        """Subscribe to the bench's worker configuration (``worker_config``, its JSON)."""
        def on_config(msg) -> None:
            self.worker_config = msg.data
        self.node.create_subscription(self._string, self._config_topic, on_config,
                                      self._config_qos)

    def external_ca_present(self, namespace: str) -> bool:
        """Something other than our nodes subscribes to ``namespace``'s traffic and
        publishes its setpoints."""
        from autosim_contract import SETPOINT, TRAFFIC

        ours = {"stl_monitor", "test_manager", "vessel_sim", "autosim_orchestrator"}
        subscribers = {i.node_name for i in self.node.get_subscriptions_info_by_topic(
            worker_topic(namespace, TRAFFIC))}
        publishers = {i.node_name for i in self.node.get_publishers_info_by_topic(
            worker_topic(namespace, SETPOINT))}
        return bool(subscribers - ours) and bool(publishers - ours)

    def simulator_present(self, namespace: str) -> bool:
        """A simulator publishes ``namespace``'s run events (it may be one whose
        process died, until its DDS lease expires, 20 s by default)."""
        from autosim_contract import RUN_EVENT

        return self.node.count_publishers(worker_topic(namespace, RUN_EVENT)) > 0

    def take_unshown(self) -> list[object]:
        """The statuses received since the last call, oldest first."""
        taken, self.unshown = self.unshown, []
        return taken

    def progress(self, msg: object | None = None) -> tuple[list[Progress], int]:
        """A status (by default the last): its entries and the runs finished (valid
        and invalid)."""
        msg = self.status if msg is None else msg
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
    """The campaign as supervised node processes: the test manager and the
    worker graphs of this host (module docstring)."""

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
        self.namespaces = worker_namespaces(options.workers)
        split = len(self.namespaces) - options.remote_workers
        self.local, self.remote = self.namespaces[:split], self.namespaces[split:]
        self.worker_config = worker_config(config, options.ca, self.namespaces, self.remote,
                                           live=live is not None)

    def run(self) -> None:
        lease = self.lease
        env = lease.env(self.base_env)
        self.say(f"ROS domain {lease.domain_id} (ROS_DOMAIN_ID={lease.domain_id}, "
                 f"{lease.network.describe()}); node logs in {self.options.folder.logs}")
        if len(self.namespaces) > 1:
            self.say(f"{len(self.namespaces)} worker graphs: "
                     + ", ".join(f"{ns} (remote)" if ns in self.remote else ns
                                 for ns in self.namespaces))
        if is_nmea(self.options.ca):
            self.say(nmea_gateway.announce(self.options.ca, self.namespaces))
        lease.isolate_this_process()  # the status listener below is a participant too
        listener = StatusListener(lease.domain_id)
        if self.live is not None:
            listener.serve(self.live)
        listener.offer(self.worker_config)
        supervisor = Supervisor(env, self.options.folder.logs)
        graphs = [WorkerGraph(supervisor, ns, self.worker_config["nodes"]) for ns in self.local]
        previous = signal.signal(signal.SIGTERM, _raise_interrupted)
        resume = self.options.resume
        try:
            for attempt in range(self.options.max_restarts + 1):
                problem = self._run_graph(supervisor, listener, graphs, resume)
                supervisor.stop(stop_order(graphs, ["test_manager"]))
                if problem is None:
                    if self.live is not None:
                        listener.spin(0.5)  # the last status and samples reach the viewers
                    return
                self.say(problem)
                if attempt == self.options.max_restarts:
                    raise CampaignFailed(f"{problem}\ngave up after {attempt} restarts; "
                                         "node logs are in " + str(self.options.folder.logs))
                self.say("restarting the node graph; the campaign resumes from its journal")
                resume = True
        except (KeyboardInterrupt, Interrupted):
            self._drain(supervisor, listener)
            raise Interrupted() from None
        finally:
            signal.signal(signal.SIGTERM, previous)
            supervisor.stop(stop_order(graphs, ["test_manager"]))
            listener.close()

    def _run_graph(self, supervisor: Supervisor, listener: StatusListener,
                   graphs: list[WorkerGraph], resume: bool) -> str | None:
        """Start the manager and this host's worker graphs and watch them; None when
        the campaign is done, else the problem that calls for restarting everything."""
        copies = self.options.folder.scenario_folder()
        supervisor.start("test_manager", "test_manager.manager_node", {
            "campaign": str(self.campaign_file), "run_dir": str(self.options.run_dir),
            "scenario_copies": str(copies or ""), "resume": resume,
            "ca": self.options.ca, "workers": json.dumps(self.namespaces)})
        live = [graph for graph in graphs if not graph.gave_up]
        for graph in live:
            graph.finished = False
            graph.start_peers()
        if self.options.ca == EXTERNAL:
            self._wait_for_external_ca(supervisor, listener, [g.namespace for g in live])
        self._wait_for_remote(supervisor, listener)
        if self.live is not None:
            self._wait_for_status(supervisor, listener)
        for graph in live:
            graph.start_simulator()
        listener.changed_at = time.monotonic()
        while True:
            listener.spin(0.2)
            for status in listener.take_unshown():
                self.console.update(*listener.progress(status))
            for exit_ in supervisor.exited():
                if not supervisor.has_exited(exit_.name):
                    continue  # restarted meanwhile, with the rest of its worker graph
                outcome = self._judge_exit(exit_, graphs)
                if outcome != "running":
                    return outcome
            if time.monotonic() - listener.changed_at > self.options.stall_timeout:
                return (f"no run finished in {self.options.stall_timeout:g} s: the campaign "
                        "is stalled; last lines of each node:\n" + "\n".join(
                            f"--- {name}\n{node.tail(8)}"
                            for name, node in supervisor.nodes.items()))

    def _judge_exit(self, exit_: Exit, graphs: list[WorkerGraph]) -> str | None:
        """What a node's exit means: None (campaign finished), "running" (handled
        here, the campaign goes on) or the problem that calls for a restart."""
        graph = next((g for g in graphs if g.owns(exit_.name)), None)
        if graph is not None:
            if graph.handle(exit_, self.options.max_restarts, self.say) == "failed":
                message = (f"{graph.title} died {graph.restarts + 1} times; gave up after "
                           f"{graph.restarts} restarts")
                if not self.remote and all(g.finished or g.gave_up for g in graphs):
                    raise CampaignFailed(f"{message}; node logs are in "
                                         f"{self.options.folder.logs}")
                self.say(f"{message}; the other workers go on")
            return "running"
        if exit_.code == 0:
            return None  # campaign finished
        if exit_.code == CONFIG_ERROR_EXIT:
            raise CampaignFailed(f"the test manager refused the campaign:\n{exit_.tail}")
        if exit_.code == STORAGE_ERROR_EXIT:
            # Restarting cannot help: the run folder itself cannot take more.
            raise CampaignFailed(
                f"the test manager cannot write to the run folder {self.options.run_dir} "
                "(disk full or not writable); the runs in progress were not journaled. Last "
                f"lines of its log:\n{exit_.tail}\nFree space, then continue with:\n"
                f"    python3 scripts/run_campaign.py --resume {self.options.run_dir}")
        if exit_.code == CA_STALLED_EXIT:
            # A hung CA node is a stalled node: restart the graph (our CA nodes too).
            return ("the CA node stopped answering; last lines of the test manager's "
                    f"log:\n{exit_.tail}")
        return (f"node {exit_.name} exited unexpectedly with code {exit_.code}; "
                f"last lines of its log:\n{exit_.tail}")

    def _drain(self, supervisor: Supervisor, listener: StatusListener) -> None:
        """After Ctrl-C: let the manager finish the runs in flight that finished runs
        wait for (so that they are journaled); a second Ctrl-C abandons them."""
        manager = supervisor.nodes.get("test_manager")
        if manager is None or manager.poll() is not None:
            return
        before = listener.status
        manager.send(signal.SIGINT)
        try:
            deadline = time.monotonic() + 2.0  # the manager's status as it starts to drain
            while listener.status is before and time.monotonic() < deadline:
                listener.spin(0.05)
            held = list(listener.status.held_runs) if listener.status is not None else []
            if held:
                self.say(f"interrupted: finishing the run(s) in flight that {len(held)} "
                         f"finished run(s) wait for ({', '.join(held)}), to journal them in "
                         "ask order (Ctrl-C again to abandon them)")
            deadline = time.monotonic() + self.options.stall_timeout
            while manager.poll() is None and time.monotonic() < deadline:
                listener.spin(0.2)
        except (KeyboardInterrupt, Interrupted):
            self.say("interrupted again: the runs in flight are not journaled")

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

    def _wait_for_remote(self, supervisor: Supervisor, listener: StatusListener) -> None:
        """Tell the user how to start the remote workers and wait until every one of
        them is up, so that all workers start together; CampaignFailed after
        ``remote_wait_timeout`` s, naming those missing."""
        missing = [ns for ns in self.remote if not listener.simulator_present(ns)]
        if not missing:
            return
        lease = self.lease
        peers = "" if lease.network.localhost else f" --peers {lease.network.address}"
        self.say(f"waiting up to {self.options.remote_wait_timeout:g} s for {len(missing)} "
                 "remote worker(s); on each worker host, in this checkout:\n" + "\n".join(
                     f"    python3 scripts/run_worker.py --namespace {ns} --domain-id "
                     f"{lease.domain_id}{peers}" for ns in missing))
        deadline = time.monotonic() + self.options.remote_wait_timeout
        while missing:
            if time.monotonic() > deadline:
                raise CampaignFailed(
                    f"remote worker(s) {', '.join(missing)} did not join within "
                    f"{self.options.remote_wait_timeout:g} s (no simulator publishes their run "
                    f"events in ROS domain {lease.domain_id}); start them with "
                    "scripts/run_worker.py as shown above, and check --interface/--peers")
            for exit_ in supervisor.exited():
                raise CampaignFailed(f"node {exit_.name} exited while waiting for the remote "
                                     f"workers:\n{exit_.tail}")
            listener.spin(0.2)
            joined = [ns for ns in missing if listener.simulator_present(ns)]
            for ns in joined:
                self.say(f"remote worker {ns} joined")
            missing = [ns for ns in missing if ns not in joined]

    def _wait_for_external_ca(self, supervisor: Supervisor, listener: StatusListener,
                              namespaces: Sequence[str]) -> None:
        wait_for_external_ca(listener, namespaces, supervisor.env, self.lease.network,
                             self.options.ca_wait_timeout, self.say, supervisor.exited)


def wait_for_external_ca(listener: StatusListener, namespaces: Sequence[str],
                         env: Mapping[str, str], network: Network, timeout: float,
                         say: Callable[[str], None], exited: Callable[[], list[Exit]]) -> None:
    """Wait until a CA node of the user's runs in every one of ``namespaces`` (the
    bench's nodes run in ``env``, on ``network``); raise CampaignFailed after
    ``timeout`` s naming those still missing one, or when one of our nodes exits
    meanwhile (``exited``)."""
    domain = env["ROS_DOMAIN_ID"]
    if tuple(namespaces) == ("/",):
        say(f"waiting for your CA node: start it with\n    {user_exports(env, network)}\n"
            "it must subscribe to sim/traffic and publish ca/setpoint (see "
            f"docs/interface.md); waiting up to {timeout:g} s")
    else:
        say("waiting for your CA node: start one in each worker namespace, in a shell with\n"
            f"    {user_exports(env, network)}\n" + "".join(
                f"    python3 your_ca_node.py --ros-args -r __ns:={ns}\n" for ns in namespaces)
            + "each must subscribe to sim/traffic and publish ca/setpoint, relative names "
            f"(see docs/interface.md); waiting up to {timeout:g} s")
    deadline = time.monotonic() + timeout
    reported: list[str] | None = None
    while missing := [ns for ns in namespaces if not listener.external_ca_present(ns)]:
        if time.monotonic() > deadline:
            raise CampaignFailed(
                f"no CA node appeared in ROS domain {domain} within {timeout:g} s "
                + ("" if tuple(namespaces) == ("/",) else f"in namespace(s) {', '.join(missing)} ")
                + "(nothing outside the bench subscribes to sim/traffic and publishes "
                "ca/setpoint there)")
        if len(namespaces) > 1 and missing != reported and len(missing) < len(namespaces):
            say(f"CA nodes found in {len(namespaces) - len(missing)} of {len(namespaces)} "
                f"namespaces; still missing: {', '.join(missing)}")
            reported = missing
        for exit_ in exited():
            raise CampaignFailed(f"node {exit_.name} exited while waiting for the CA "
                                 f"node:\n{exit_.tail}")
        listener.spin(0.2)
    say("CA node found; starting the simulator" if len(namespaces) == 1 else
        f"CA nodes found in all {len(namespaces)} namespaces; starting the simulators")
