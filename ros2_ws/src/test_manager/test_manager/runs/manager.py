"""The test manager's core: hands runs to N workers, records them, reports them to the session.

The manager node (``test_manager.manager_node``) only translates: ROS
messages and the ``next_run`` service in, status out. Everything it decides
is here, without ROS, so it can be tested without DDS.

A *worker* is one worker graph (simulator, CA node, monitor), named by its
namespace: ``/`` for a graph at the root, ``/w0``, ``/w1``, … for N of
them. Its topics are the graph's relative names under that namespace
(:func:`worker_topic`). Per worker, a run goes through

    handed out (``serve`` → RUN) → started (START) → ended (END)
    → verdict and recording complete → reported to the session (journaled
    in ask order) → the worker is free for its next run.

- ``serve(worker)`` answers ``next_run``: the run the worker holds (a lost
  answer is repeated), WAIT while its run's verdict or recording is due,
  WAIT before every one of its streams reaches the manager (anything
  published before a reader matches is lost), DONE once the campaign is
  decided, else the session's next run for it (WAIT when the schedule has
  none now).
- Every raw message of a worker's topics goes to its run's MCAP file
  (``record``), ``<run_dir>/runs/<case>/<run_id>.mcap``, under a channel
  registered at the topic's first message of the run (a file has channels
  only for the topics that have messages: ``sim/perception`` only with
  perception, ``clock`` only when the simulator publishes it); the file's
  ``autosim.run`` metadata names the worker (and, for a stochastic
  scenario, the run seed and repetition), and ``autosim.datum`` the datum of
  a scenario in geographic coordinates. Decoded messages (events,
  setpoints, verdicts) carry their run id and are recorded only into
  their own run's file.
- A run is closed once its verdict and every announced sample are in
  (the samples of its truth batches, and of a valid run every sample's
  online robustness too; after the verdict, at most ``RECORDING_GRACE_S``
  for the recorder's copies of the last batches: other topics, no common
  order). Its file
  is finished, with the verdict in ``autosim.verdict`` metadata, and only
  then is it reported to the session (``CampaignSession.complete``). The
  CA system's fallback decisions are counted from its setpoints.
- A run is *abandoned*, not journaled and given to the next worker that
  asks (``CampaignSession.release``), when its worker is gone: its
  simulator ended it ABORTED (it was stopped), left the ROS graph
  (``check(gone=...)``: the DDS lease of its participant expired), asked
  for a new run ``RESTART_GRACE_S`` after asking during the run without an
  END (it was restarted), or its verdict did not come within
  ``VERDICT_TIMEOUT_S`` of its END (its monitor died). The file of an
  abandoned attempt is finished ``aborted`` and renamed
  ``<run_id>.aborted-<k>.mcap``; so is that of a run *cancelled* by the
  session (its search was decided while it ran), whose result is dropped.
  So ``<run_id>.mcap`` exists exactly for the runs journaled with a result.
- A run that cannot be recorded or journaled (a full disk) is never
  journaled: the manager stops with ``STORAGE_ERROR_EXIT``. After
  ``CA_STALL_RUNS`` runs in a row of one worker ended in CA_TIMEOUT its CA
  node counts as hung: the manager stops with ``CA_STALLED_EXIT``, for the
  orchestrator to restart the graph (``test_manager.orchestration.supervisor``).
- ``drain()`` (the first Ctrl-C): no new runs are handed out; the manager
  finishes once no run in flight is one that a finished run waits for (so
  every finished run is journaled, in ask order). ``close()`` ends every
  run still in progress as aborted, its file set aside like an abandoned one.
- The start barrier: no run is handed out until every worker has asked once,
  or ``start_barrier`` (``START_BARRIER_S``) after the first one asked, so that no worker graph
  runs the campaign alone while the others are still starting (a worker's
  first ask comes seconds after its process starts; a run may take less).
- The manager is ``finished`` once every worker has been told DONE, or
  ``DONE_LINGER_S`` after the campaign was decided (a worker still
  simulating a cancelled run, or one that is gone, is not waited for).
"""
from __future__ import annotations

import json
import time
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Protocol

from ..search.campaign import CampaignConfig
from .qos_profiles import OfferedQos
from .recorder import McapRunRecorder, RecorderError
from .run_folder import set_aside_interrupted
from .session import CampaignSession, PlannedRun, Progress

# After the verdict, how long to wait for the recorder's copies of the run's
# last samples before closing anyway [s, wall clock].
RECORDING_GRACE_S = 5.0
# CA_TIMEOUT runs in a row (of one worker) after which its CA node counts as
# stalled: the manager stops (CA_STALLED_EXIT) so that the orchestrator
# restarts the graph, instead of the search excluding the whole grid one
# timed-out point at a time.
CA_STALL_RUNS = 2
# A worker that asks for a run while its run has started and not ended was
# restarted, unless the END is still on its way (another topic than the
# service call, so no common order): how long to wait for it [s].
RESTART_GRACE_S = 2.0
# After END, how long the monitor's verdict may take before its worker is
# taken for broken [s]; above the monitor's own verdict_timeout (10 s), after
# which it judges a run with missing samples INVALID.
VERDICT_TIMEOUT_S = 30.0
# After the campaign is decided, how long to wait for every worker to ask
# and be told DONE [s].
DONE_LINGER_S = 10.0
# How long the first run waits for every worker to ask once [s, wall clock]
# (the start barrier); a worker that comes later gets runs as they come.
START_BARRIER_S = 30.0
# How often the same "waiting for ..." line is logged at most [s].
LOG_EVERY_S = 5.0
# Exit codes by which the manager says why it stopped, for the orchestrator
# (test_manager.orchestration.supervisor lists every node's).
CA_STALLED_EXIT = 3     # the CA node of a worker stopped answering (CA_TIMEOUT runs in a row)
STORAGE_ERROR_EXIT = 4  # the run folder cannot be written (e.g. the disk is full)


def worker_topic(worker: str, topic: str) -> str:
    """The fully qualified name of the graph's relative ``topic`` in ``worker``'s
    namespace: ``worker_topic("/w0", "sim/traffic") == "/w0/sim/traffic"``."""
    return f"{worker.rstrip('/')}/{topic}"


def worker_namespaces(workers: int) -> tuple[str, ...]:
    """The namespaces of a campaign's ``workers`` worker graphs: the root for
    one (as a one-graph campaign has always run), ``/w0`` … ``/w{N-1}`` else."""
    return ("/",) if workers == 1 else tuple(f"/w{k}" for k in range(workers))


class Log(Protocol):
    """What the core logs to: rclpy's node logger, or a ``logging.Logger``."""

    def info(self, message: str) -> object: ...

    def warning(self, message: str) -> object: ...

    def error(self, message: str) -> object: ...


@dataclass(frozen=True)
class Channel:
    """One recorded topic of every worker: ``topic`` relative (``sim/traffic``),
    ``type_name`` ``pkg/msg/Type``, its ros2msg ``schema`` and offered QoS."""

    topic: str
    type_name: str
    schema: str
    qos: OfferedQos


@dataclass(frozen=True)
class Answer:
    """The answer to ``next_run``: ``action`` "run" (simulate ``run``), "wait"
    (ask again after ``retry_after`` s) or "done" (the campaign is finished)."""

    action: str
    run: PlannedRun | None = None
    retry_after: float = 0.2


WAIT = Answer("wait")
DONE = Answer("done")


@dataclass(frozen=True)
class RunEnd:
    """The simulator's END of a run: ``reason`` its end reason in lower case
    (completed, collision, ca_timeout, aborted, …), ``samples`` it published."""

    run_id: str
    reason: str
    samples: int


@dataclass(frozen=True)
class MonitorVerdict:
    """The monitor's verdict of a run: robustness [-] per requirement."""

    run_id: str
    valid: bool
    robustness: Mapping[str, float]
    reason: str
    samples: int


@dataclass(frozen=True)
class Status:
    """What the manager publishes after every change: the session's progress,
    the run each worker simulates ("" when it has none) and the finished runs
    waiting for an earlier run to be journaled."""

    campaign: str
    progress: tuple[Progress, ...]
    valid_runs: int
    invalid_runs: int
    done: bool
    worker_runs: Mapping[str, str]
    held: tuple[str, ...]


@dataclass
class WorkerRun:
    """A run handed to a worker, and what has arrived of it."""

    run: PlannedRun
    recorder: McapRunRecorder | None
    started: bool = False
    end: RunEnd | None = None
    ended_at: float = 0.0
    verdict: MonitorVerdict | None = None
    verdict_at: float = 0.0
    asked_at: float | None = None  # its worker asked for a run while it had no END
    cancelled: bool = False  # its search was decided: its result is dropped
    recorded: dict[str, int] = field(default_factory=dict)  # per topic: messages (samples
    # for the sample topic)
    fallback_stamps: set[tuple[int, int]] = field(default_factory=set)  # decisions, not repeats


@lru_cache(maxsize=32)
def datum_metadata(scenario: str, source: str | None) -> dict[str, dict[str, str]]:
    """``{"autosim.datum": ...}`` for a run file of a scenario with a datum (its
    ``origin: {lat, lon}``, the projection and the frame), else empty; ``source``
    the scenario file's text (None: the library scenario ``scenario``)."""
    from vessel_sim.core import SCENARIOS
    from vessel_sim.core.scenario_file import scenario_datum

    text = source if source is not None else SCENARIOS.path(scenario).read_text("utf-8")
    datum = scenario_datum(text)
    return {} if datum is None else {"autosim.datum": datum.record()}


class ManagerCore:
    """The campaign's runs on its workers (module docstring)."""

    def __init__(self, config: CampaignConfig, session: CampaignSession,
                 workers: Sequence[str], channels: Sequence[Channel], *, ca: str,
                 sample_topic: str, robustness_topic: str | None = None,
                 requirement_specs: object, log: Log, record: bool = True,
                 on_status: Callable[[Status], None] = lambda status: None,
                 now: Callable[[], float] = time.monotonic,
                 start_barrier: float = START_BARRIER_S) -> None:
        """``session``: the campaign's, opened with ``len(workers)`` workers; ``ca``:
        the CA system under test, for the files' metadata;
        ``sample_topic``: the channel whose samples END counts (the truth batches:
        ``record``'s ``samples``); ``robustness_topic``: the channel of the
        monitor's stream, whose rows (``samples``) a valid run's file holds
        for every sample too;
        ``requirement_specs``: the monitor's, for the files' metadata;
        ``record``: write MCAP files; ``on_status``: called after every change;
        ``start_barrier``: how long the first run waits for every worker to ask [s]."""
        self.config = config
        self.session = session
        self.workers = tuple(workers)
        self.channels = {channel.topic: channel for channel in channels}
        self.ca = ca
        self.sample_topic = sample_topic
        self.robustness_topic = robustness_topic
        self.requirement_specs = json.dumps(requirement_specs)
        self.log = log
        self.record_runs = record
        self.on_status = on_status
        self.now = now
        self.runs: dict[str, WorkerRun] = {}  # worker -> its run in progress
        self.exit_code = 0
        self.draining = False
        self.told_done: set[str] = set()
        self.done_at: float | None = None
        self._ca_timeouts: dict[str, list[str]] = {}  # worker -> its latest CA_TIMEOUT runs
        self._logged: dict[str, float] = {}
        self._asked: set[str] = set()  # workers that asked before the start barrier opened
        self._first_ask: float | None = None
        self.start_barrier = start_barrier
        self._barrier_open = len(self.workers) == 1

    # --- next_run -----------------------------------------------------------------

    def serve(self, worker: str, unmatched: Sequence[str] = ()) -> Answer:
        """The answer to ``worker``'s ``next_run``; ``unmatched``: its topics that
        have no publisher on the manager's side yet."""
        if self.exit_code or self.draining:
            return WAIT  # stopping: hand out nothing more
        if worker not in self.workers:
            self._log_every(f"unknown {worker}", "warning",
                            f"next_run from {worker!r}, which is not a worker of this campaign "
                            f"(its workers: {', '.join(self.workers)}); it is told to wait")
            return WAIT
        current = self.runs.get(worker)
        if current is not None and current.cancelled and not current.started:
            del self.runs[worker]  # never started, now of no use: the worker takes another
            current = None
        if current is not None:
            if not current.started:
                return Answer("run", current.run)  # our answer was lost: repeat it
            if current.end is not None:
                return WAIT  # its verdict and recording are due
            current.asked_at = current.asked_at or self.now()
            if self.now() - current.asked_at < RESTART_GRACE_S:
                return WAIT  # its END may still be on its way
            self.abandon(worker, "its worker asked for a new run without ending it (the "
                                 "worker was restarted)")
        if unmatched:
            self._log_every(f"unmatched {worker}", "info",
                            f"worker {worker}: waiting for publishers on {', '.join(unmatched)}")
            return WAIT
        if not self._start_barrier_open(worker):
            return WAIT
        if self.session.done:
            self.told_done.add(worker)
            self.done_at = self.done_at or self.now()
            return DONE
        run = self.session.next_run(worker)
        if run is None:
            return WAIT
        try:
            recorder = self._open_recorder(run, worker) if self.record_runs else None
        except (RecorderError, OSError) as error:
            self.session.release(worker)
            self.stop_on_storage_error(run, error)
            return WAIT
        self.runs[worker] = WorkerRun(run, recorder)
        self.log.info(f"run {run.run_id} for {worker}: "
                      + ", ".join(f"{k}={v:g}" for k, v in run.ask.point.items()))
        self._status_changed()
        return Answer("run", run)

    def _start_barrier_open(self, worker: str) -> bool:
        """True once every worker has asked (ready, with its streams matched), or
        ``self.start_barrier`` seconds after the first one did."""
        if self._barrier_open:
            return True
        self._asked.add(worker)
        self._first_ask = self._first_ask if self._first_ask is not None else self.now()
        missing = [w for w in self.workers if w not in self._asked]
        if missing and self.now() - self._first_ask < self.start_barrier:
            self._log_every("start barrier", "info",
                            f"waiting for worker(s) {', '.join(missing)} to ask before the "
                            f"first run (at most {self.start_barrier:g} s)")
            return False
        if missing:
            self.log.warning(f"worker(s) {', '.join(missing)} did not ask within "
                             f"{self.start_barrier:g} s; starting without them")
        self._barrier_open = True
        return True

    # --- a run's messages ---------------------------------------------------------

    def record(self, worker: str, topic: str, data: bytes, time_ns: int,
               run_id: str | None = None, samples: int = 1) -> None:
        """Record one raw CDR message of ``worker``'s ``topic`` into its run's file.
        ``run_id`` is the message's own, for every type that has one: a message
        of another run (a late start-up probe) is left out. ``samples``: how many
        samples of the run it holds (a truth batch's; counted for the sample topic)."""
        current = self.runs.get(worker)
        if current is None or current.recorder is None:
            return
        if run_id is not None and run_id != current.run.run_id:
            return
        name = worker_topic(worker, topic)
        try:
            if topic not in current.recorded:
                channel = self.channels[topic]
                current.recorder.add_channel(name, channel.type_name, channel.schema,
                                             channel.qos)
            current.recorder.write(name, data, time_ns, time_ns)
        except RecorderError as error:
            current.recorder = None
            self.stop_on_storage_error(current.run, error)
            return
        count = samples if topic in (self.sample_topic, self.robustness_topic) else 1
        current.recorded[topic] = current.recorded.get(topic, 0) + count

    def started(self, worker: str, run_id: str) -> None:
        current = self._current(worker, run_id)
        if current is not None:
            current.started = True

    def ended(self, worker: str, end: RunEnd) -> None:
        current = self._current(worker, end.run_id)
        if current is None:
            return
        if end.reason == "aborted":
            # The simulator was stopped: not a result of the CA system.
            self.abandon(worker, "its simulator was stopped during the run (ABORTED)")
            return
        current.end = end
        current.ended_at = self.now()
        current.asked_at = None

    def fallback(self, worker: str, run_id: str, stamp: tuple[int, int]) -> None:
        """The CA system flagged its decision at ``stamp`` (sec, nanosec) a fallback."""
        current = self._current(worker, run_id)
        if current is not None:
            current.fallback_stamps.add(stamp)

    def verdict(self, worker: str, verdict: MonitorVerdict) -> None:
        current = self._current(worker, verdict.run_id)
        if current is None:
            self.log.info(f"verdict of run {verdict.run_id!r} from {worker}, which is not in "
                          "progress there (abandoned or cancelled); ignored")
            return
        current.verdict = verdict
        current.verdict_at = self.now()
        self._try_close(worker)

    # --- time and the graph -------------------------------------------------------

    def check(self, gone: Collection[str] = ()) -> None:
        """Periodic: close runs whose recording grace is over, abandon the runs of
        workers that are ``gone`` (their simulator left the ROS graph), restarted
        or broken, and decide whether the manager is finished."""
        for worker in list(self.runs):
            self._try_close(worker)
            current = self.runs.get(worker)
            if current is None:
                continue
            now = self.now()
            if worker in gone:
                self.abandon(worker, "its simulator left the ROS graph")
            elif current.asked_at is not None and now - current.asked_at >= RESTART_GRACE_S:
                self.abandon(worker, "its worker asked for a new run without ending it (the "
                                     "worker was restarted)")
            elif current.end is not None and current.verdict is None \
                    and now - current.ended_at > VERDICT_TIMEOUT_S:
                self.abandon(worker, f"no verdict came within {VERDICT_TIMEOUT_S:g} s of its "
                                     "end (is the worker's monitor running?)")
        if self.session.done and self.done_at is None:
            self.done_at = self.now()

    @property
    def finished(self) -> bool:
        """True when the manager node should end (module docstring)."""
        if self.exit_code:
            return True
        if self.draining:
            return not self.blocking()
        if self.done_at is None:
            return False
        return set(self.workers) <= self.told_done or self.now() - self.done_at > DONE_LINGER_S

    def drain(self) -> None:
        """Hand out no more runs; finish once no finished run waits for one in flight."""
        if self.draining:
            return
        self.draining = True
        blocking = self.blocking()
        if blocking:
            self.log.info(f"interrupted: finishing {len(blocking)} run(s) in flight that "
                          f"{len(self.session.held)} finished run(s) wait for, to journal them "
                          "in ask order")
        self._status_changed()

    def blocking(self) -> list[str]:
        """Runs in flight that come before a finished run waiting for its turn."""
        held = set(self.session.held)
        if not held:
            return []
        in_flight = {current.run.run_id for current in self.runs.values()}
        order = [run.run_id for run in self.session.outstanding]
        last = max(order.index(run_id) for run_id in held)
        return [run_id for run_id in order[:last] if run_id not in held and run_id in in_flight]

    def status(self) -> Status:
        return Status(
            campaign=self.config.name, progress=tuple(self.session.progress()),
            valid_runs=self.session.valid_runs, invalid_runs=self.session.invalid_runs,
            done=self.session.done,
            worker_runs={w: self.runs[w].run.run_id if w in self.runs else ""
                         for w in self.workers},
            held=self.session.held)

    # --- ending runs --------------------------------------------------------------

    def abandon(self, worker: str, why: str) -> None:
        """``worker``'s run is not finished there: not journaled, run again."""
        current = self.runs.pop(worker)
        self._set_aside(current, f"abandoned: {why}")
        self.session.release(worker)
        if not current.cancelled:
            self.log.warning(f"run {current.run.run_id} on worker {worker} abandoned: {why}; "
                             "it is not journaled and is simulated again by the next worker "
                             "that asks")
        self._status_changed()

    def stop(self, code: int, problem: str) -> None:
        """Stop the manager with exit ``code`` after ``problem``."""
        self.log.error(problem)
        self.exit_code = code

    def stop_on_storage_error(self, run: PlannedRun, error: Exception) -> None:
        """A run that cannot be recorded or journaled is not complete: never journal it."""
        if not self.exit_code:
            self.stop(STORAGE_ERROR_EXIT, f"run {run.run_id} cannot be recorded or journaled "
                      f"in {self.session.run_dir}: {error}; it is not journaled, and the "
                      "campaign stops")

    def close(self, why: str = "test manager shut down during the run") -> None:
        """End every run still in progress as aborted (not journaled), then the session."""
        for worker in list(self.runs):
            self._set_aside(self.runs.pop(worker), why)
        self.session.close()

    def _try_close(self, worker: str) -> None:
        """Report ``worker``'s run once its verdict and recording are complete."""
        current = self.runs.get(worker)
        if current is None or current.verdict is None:
            return
        if current.cancelled:
            del self.runs[worker]  # its file was set aside when it was cancelled
            return
        counted = [self.sample_topic] + ([self.robustness_topic] if self.robustness_topic
                                         and current.verdict.valid else [])
        complete = not self.record_runs or (
            current.end is not None
            and all(current.recorded.get(topic, 0) >= current.end.samples for topic in counted))
        if not complete and self.now() - current.verdict_at < RECORDING_GRACE_S:
            return
        if self.record_runs and current.recorder is None:
            return  # its recording failed: never complete (stop_on_storage_error)
        verdict, run = current.verdict, current.run
        end_reason = current.end.reason if current.end is not None else ""
        fallbacks = len(current.fallback_stamps)
        mcap = None
        if current.recorder is not None:
            detail = "" if complete else f"recording incomplete: {current.recorded}"
            try:
                current.recorder.add_metadata("autosim.verdict", {
                    "status": "valid" if verdict.valid else "invalid",
                    "reason": verdict.reason, "samples": str(verdict.samples),
                    "end_reason": end_reason, "fallbacks": str(fallbacks),
                    **{f"robustness.{k}": repr(v) for k, v in verdict.robustness.items()}})
                mcap = current.recorder.finish(status="completed", detail=detail)
            except RecorderError as error:
                current.recorder = None
                self.stop_on_storage_error(run, error)
                return
        try:
            record = self.session.complete(
                run.run_id, valid=verdict.valid, robustness=verdict.robustness,
                reason=verdict.reason, end_reason=end_reason, samples=verdict.samples,
                mcap=mcap, fallbacks=fallbacks)
        except OSError as error:  # the journal cannot be written (a cut line is dropped on resume)
            self.stop_on_storage_error(run, error)
            return
        del self.runs[worker]
        if record is not None:
            held = " (journaled after the runs asked before it)" \
                if run.run_id in self.session.held else ""
            self.log.info(
                f"run {run.run_id} on {worker} {record.status}"
                + (f" ({record.reason})" if record.reason else "")
                + (f" with {fallbacks} CA fallback decision(s)" if fallbacks else "") + ": "
                + ", ".join(f"{k}={v:.4f}" for k, v in verdict.robustness.items())
                + f" [{record.timings['wall']:.2f} s]{held}")
        self._cancel_decided()
        self._status_changed()
        timeouts = self._ca_timeouts.get(worker, [])
        self._ca_timeouts[worker] = timeouts + [run.run_id] if end_reason == "ca_timeout" else []
        if len(self._ca_timeouts[worker]) >= CA_STALL_RUNS:
            self.stop(CA_STALLED_EXIT, f"the CA node stopped answering: runs "
                      f"{', '.join(self._ca_timeouts[worker])} got no ca/setpoint within the "
                      f"timeout (CA_TIMEOUT) on worker {worker}; stopping so that the node "
                      "graph is restarted")

    def _cancel_decided(self) -> None:
        """Runs in flight whose search is decided now: their files are set aside."""
        for worker, current in self.runs.items():
            if not current.cancelled and self.session.is_cancelled(current.run.run_id):
                current.cancelled = True
                self._set_aside(current, "cancelled: its search was decided while it ran")
                self.log.info(f"run {current.run.run_id} on {worker} cancelled: its search "
                              "was decided; its result will be dropped")

    def _set_aside(self, current: WorkerRun, detail: str) -> None:
        """Finish ``current``'s file as aborted, under a name no reader takes for the run."""
        recorder, current.recorder = current.recorder, None
        if recorder is None:
            return
        try:
            set_aside_interrupted(recorder.finish(status="aborted", detail=detail))
        except (RecorderError, OSError) as error:
            self.log.error(f"run {current.run.run_id}: its aborted attempt's file: {error}")

    def _current(self, worker: str, run_id: str) -> WorkerRun | None:
        current = self.runs.get(worker)
        return current if current is not None and current.run.run_id == run_id else None

    def _open_recorder(self, run: PlannedRun, worker: str) -> McapRunRecorder:
        run.mcap_path.parent.mkdir(parents=True, exist_ok=True)
        set_aside_interrupted(run.mcap_path)
        seed = {} if run.seed is None else {"seed": str(run.seed),
                                            "repetition": str(run.repetition)}
        recorder = McapRunRecorder(run.mcap_path, metadata={
            "autosim.run": {"run_id": run.run_id, "case": run.case, "scenario": run.scenario,
                            "campaign": self.config.name, "run_key": run.ask.run_key,
                            "attempt": str(run.ask.attempt), "worker": worker, "ca": self.ca,
                            **seed},
            "autosim.parameters": {k: repr(float(v))
                                   for k, v in run.scenario_parameters.items()},
            # The scenario file's text: the run file alone can be simulated again.
            "autosim.scenario": {"name": run.scenario, "source": run.scenario_source or ""},
            "autosim.sim": {"sample_period": repr(self.config.sim.sample_period),
                            "ca_period": repr(self.config.sim.ca_period)},
            "autosim.requirements": {"spec": self.requirement_specs},
            **datum_metadata(run.scenario, run.scenario_source)})
        return recorder

    def _status_changed(self) -> None:
        self.on_status(self.status())

    def _log_every(self, key: str, level: str, message: str) -> None:
        if self.now() - self._logged.get(key, -LOG_EVERY_S) >= LOG_EVERY_S:
            self._logged[key] = self.now()
            getattr(self.log, level)(message)


__all__ = ["Answer", "CA_STALL_RUNS", "Channel", "DONE", "ManagerCore", "MonitorVerdict", "RunEnd",
           "Status", "WAIT", "WorkerRun", "worker_namespaces", "worker_topic"]
