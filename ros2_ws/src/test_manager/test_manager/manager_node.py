"""test_manager node: picks every run (Algorithm 1), records it, journals its verdict.

Serves ``test_manager/next_run``: RUN with the next point of the campaign's
search, WAIT while that run's verdict is outstanding, DONE once every case
and requirement has a verdict. Each run is recorded from raw subscriptions
(CDR as received) to ``<run_dir>/runs/<case>/<run_id>.mcap``; the file is
finished once the monitor's verdict and every announced sample are in, and
only then is the run journaled and fed to the GPs
(``test_manager.runs.session``). The CA system's decisions flagged
``fallback = true`` (its planner failed) are counted per run from the
recorded ``ca/setpoint`` messages, into the journal and the file's
``autosim.verdict`` metadata; such a run is scored like any other.
``test_manager/status`` is published, latched, after every run.

On SIGINT/SIGTERM the run in progress is not journaled (it will be run
again on ``--resume``) and its file is finished with status ``aborted``.
A run whose MCAP file or journal line cannot be written (a full disk) is
not journaled either: the node ends with ``STORAGE_ERROR_EXIT``. After
``CA_STALL_RUNS`` runs in a row ended in CA_TIMEOUT the CA node counts as
hung: the node ends with ``CA_STALLED_EXIT``, for the orchestrator to
restart the graph (exit codes: ``test_manager.orchestration.supervisor``).

Every RUN answer carries the text of the case's scenario file
(``scenario_source``), so a simulator needs no scenario files of its own,
and every run file holds it too (``autosim.scenario`` metadata), with the
parameters, requirements and simulator timing: a run file alone can be
re-scored and re-simulated.

Parameters: ``campaign`` (path of the campaign YAML), ``run_dir``, ``ca``
(the CA system under test, e.g. ``bcmpc:late_reaction``, recorded in every
run's MCAP metadata; ``test_manager.orchestration.ca``),
``scenario_copies`` (a folder with each case's scenario as ``<case>.yaml``,
read instead of the files the campaign names: the run folder's copies;
default: resolve the campaign's references), ``resume`` (replay the run
folder's journal first), ``record`` (write MCAP).
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import rclpy
from autosim_contract import (CLOCK, NEXT_RUN, ODOMETRY, ROBUSTNESS, ROUTE, RUN_EVENT,
                              SETPOINT, STATUS, TOPIC_QOS, TRAFFIC, VERDICT)
from autosim_msgs.msg import (CampaignStatus, CourseSpeedSetpoint, Robustness, Route,
                              RunEvent, RunVerdict, TrafficState)
from autosim_msgs.srv import NextRun
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock

from test_manager.orchestration.bench import complete_parameters, load_bench_campaign, requirement_specs
from test_manager.search.case import CampaignError
from test_manager.runs.recorder import (McapRunRecorder, OfferedQos, RecorderError,
                                        ament_share_dirs, ros2msg_schema)
from test_manager.runs.session import (CampaignSession, PlannedRun, SessionError,
                                       set_aside_interrupted)
from test_manager.orchestration.ca import check_ca
from test_manager.orchestration.supervisor import CA_STALLED_EXIT, CONFIG_ERROR_EXIT, STORAGE_ERROR_EXIT

RECORDED = {CLOCK: Clock, TRAFFIC: TrafficState, ROUTE: Route, SETPOINT: CourseSpeedSetpoint,
            RUN_EVENT: RunEvent, ODOMETRY: Odometry, ROBUSTNESS: Robustness,
            VERDICT: RunVerdict}
END_REASONS = {getattr(RunEvent, n): n[len("REASON_"):].lower()
               for n in dir(RunEvent) if n.startswith("REASON_")}
# After the verdict, how long to wait for the recorder's copies of the run's
# last samples (another topic: no common order) before closing anyway.
RECORDING_GRACE_S = 5.0
# CA_TIMEOUT runs in a row after which the CA node counts as stalled: the
# node stops (CA_STALLED_EXIT) so that the orchestrator restarts the graph,
# instead of the search excluding the whole grid one timed-out point at a time.
CA_STALL_RUNS = 2


def type_name(msg_type: type) -> str:
    module = msg_type.__module__.split(".")[0]
    return f"{module}/msg/{msg_type.__name__}"


def offered(profile: QoSProfile) -> OfferedQos:
    return OfferedQos(reliability=profile.reliability.name.lower(),
                      durability=profile.durability.name.lower(),
                      history=profile.history.name.lower(), depth=max(profile.depth, 0))


class RunInProgress:
    """A run handed out by next_run: its recorder and what has arrived."""

    def __init__(self, run: PlannedRun, recorder: McapRunRecorder | None) -> None:
        self.run = run
        self.recorder = recorder
        self.started = False
        self.end: RunEvent | None = None
        self.verdict: RunVerdict | None = None
        self.verdict_wall = 0.0
        self.recorded: dict[str, int] = {}
        self.fallback_stamps: set[tuple[int, int]] = set()  # decisions, not repeated replies

    def recording_complete(self) -> bool:
        return self.end is not None and self.recorded.get(TRAFFIC, 0) >= self.end.sample_count


class ManagerNode(Node):
    def __init__(self) -> None:
        super().__init__("test_manager")
        p = self.declare_parameter
        campaign_path = p("campaign", "").value
        self.run_dir = p("run_dir", "").value
        self.record = p("record", True).value
        self.ca = p("ca", "").value
        copies = p("scenario_copies", "").value
        if not campaign_path or not self.run_dir or not self.ca:
            raise SessionError("parameters 'campaign', 'run_dir' and 'ca' are required")
        check_ca(self.ca)
        self.config = load_bench_campaign(campaign_path,
                                          scenario_copies=Path(copies) if copies else None)
        self.session = CampaignSession(self.config, self.run_dir, complete_parameters,
                                       resume=p("resume", False).value)
        self.current: RunInProgress | None = None
        self.finished = False
        self.exit_code = 0
        self.ca_timeouts: list[str] = []  # the latest runs in a row that ended in CA_TIMEOUT
        self.schemas = {topic: ros2msg_schema(type_name(t), ament_share_dirs())
                        for topic, t in RECORDED.items()}
        self.status_pub = self.create_publisher(CampaignStatus, STATUS, TOPIC_QOS[STATUS])
        self.create_service(NextRun, NEXT_RUN, self.on_next_run)
        # One raw reader per topic; the manager's own inputs are decoded from the
        # same bytes after they are recorded, so a run's file always holds its
        # verdict, and no second reader per topic costs executor time.
        handlers = {RUN_EVENT: self.on_event, VERDICT: self.on_verdict,
                    SETPOINT: self.on_setpoint}
        self.readers = {topic: self.create_subscription(
            msg_type, topic, self._raw_callback(topic, msg_type, handlers.get(topic)),
            TOPIC_QOS[topic], raw=True) for topic, msg_type in RECORDED.items()}
        self.unmatched_logged = 0.0
        self.create_timer(0.2, self.try_close)
        if self.session.replayed:
            self.get_logger().info(f"resumed: replayed {self.session.replayed} journaled runs")
        self.publish_status()

    # --- next_run ---------------------------------------------------------------

    def on_next_run(self, request: NextRun.Request, response: NextRun.Response
                    ) -> NextRun.Response:
        if self.exit_code:  # stopping on a fault: hand out nothing more
            response.action = NextRun.Response.WAIT
            response.retry_after = 0.2
            return response
        if self.current is not None:
            if self.current.started:
                response.action = NextRun.Response.WAIT
                response.retry_after = 0.2
                return response
            return self.describe(self.current.run, response)  # our answer was lost: repeat
        unmatched = [topic for topic, reader in self.readers.items()
                     if reader.get_publisher_count() == 0 and topic != ODOMETRY]
        if unmatched:
            # Anything published before a reader matches is lost, even when
            # reliable: no run starts until every stream reaches us.
            if time.monotonic() - self.unmatched_logged > 5.0:
                self.get_logger().info("waiting for publishers on " + ", ".join(unmatched))
                self.unmatched_logged = time.monotonic()
            response.action = NextRun.Response.WAIT
            response.retry_after = 0.2
            return response
        run = self.session.next_run()
        if run is None:
            response.action = NextRun.Response.DONE
            self.finished = True
            return response
        try:
            recorder = self.open_recorder(run) if self.record else None
        except (RecorderError, OSError) as error:
            self.stop_on_storage_error(run, error)
            response.action = NextRun.Response.WAIT
            response.retry_after = 0.2
            return response
        self.current = RunInProgress(run, recorder)
        self.get_logger().info(f"run {run.run_id} for {request.worker_id}: "
                               + ", ".join(f"{k}={v:g}" for k, v in run.ask.point.items()))
        return self.describe(run, response)

    @staticmethod
    def describe(run: PlannedRun, response: NextRun.Response) -> NextRun.Response:
        response.action = NextRun.Response.RUN
        response.run_id = run.run_id
        response.case_name = run.case
        response.scenario = run.scenario
        response.scenario_source = run.scenario_source or ""
        response.parameter_names = list(run.scenario_parameters)
        response.parameter_values = [float(v) for v in run.scenario_parameters.values()]
        return response

    def open_recorder(self, run: PlannedRun) -> McapRunRecorder:
        run.mcap_path.parent.mkdir(parents=True, exist_ok=True)
        set_aside_interrupted(run.mcap_path)
        recorder = McapRunRecorder(run.mcap_path, metadata={
            "autosim.run": {"run_id": run.run_id, "case": run.case, "scenario": run.scenario,
                            "campaign": self.config.name, "run_key": run.ask.run_key,
                            "attempt": str(run.ask.attempt), "ca": self.ca},
            "autosim.parameters": {k: repr(float(v))
                                   for k, v in run.scenario_parameters.items()},
            # The scenario file's text: the run file alone can be simulated again.
            "autosim.scenario": {"name": run.scenario, "source": run.scenario_source or ""},
            "autosim.sim": {"sample_period": repr(self.config.sim.sample_period),
                            "ca_period": repr(self.config.sim.ca_period)},
            "autosim.requirements": {"spec": json.dumps(requirement_specs(self.config))}})
        for topic, msg_type in RECORDED.items():
            recorder.add_channel(self.resolve_topic_name(topic), type_name(msg_type),
                                 self.schemas[topic], offered(TOPIC_QOS[topic]))
        return recorder

    # --- the run's messages -----------------------------------------------------

    def _raw_callback(self, topic: str, msg_type: type, handler=None):
        full_name = self.resolve_topic_name(topic)

        def record(data: bytes) -> None:
            current = self.current
            if current is not None and current.recorder is not None:
                now = time.time_ns()
                try:
                    current.recorder.write(full_name, data, now, now)
                    current.recorded[topic] = current.recorded.get(topic, 0) + 1
                except RecorderError as error:
                    current.recorder = None
                    self.stop_on_storage_error(current.run, error)
            if handler is not None:
                handler(deserialize_message(data, msg_type))
        return record

    def on_event(self, msg: RunEvent) -> None:
        current = self.current
        if current is None or msg.run_id != current.run.run_id:
            return
        if msg.event == RunEvent.START:
            current.started = True
        else:
            current.end = msg

    def on_setpoint(self, msg: CourseSpeedSetpoint) -> None:
        current = self.current
        if current is not None and msg.run_id == current.run.run_id and msg.fallback:
            current.fallback_stamps.add((msg.header.stamp.sec, msg.header.stamp.nanosec))

    def on_verdict(self, msg: RunVerdict) -> None:
        current = self.current
        if current is None or msg.run_id != current.run.run_id:
            self.get_logger().warning(f"verdict for run {msg.run_id!r}, which is not in "
                                      "progress; ignored")
            return
        current.verdict = msg
        current.verdict_wall = time.monotonic()
        self.try_close()

    def try_close(self) -> None:
        """Finish the run once its verdict and its recording are complete."""
        current = self.current
        if current is None or current.verdict is None:
            return
        complete = current.recording_complete()
        if not complete and time.monotonic() - current.verdict_wall < RECORDING_GRACE_S:
            return
        verdict, run = current.verdict, current.run
        if current.end is not None and current.end.end_reason == RunEvent.REASON_ABORTED:
            # The bench itself is stopping: not a result of the CA system. The
            # run stays outstanding and is simulated again on resume.
            self.abort_current_run()
            self.current = None
            self.get_logger().info(f"run {run.run_id} aborted by shutdown; not journaled")
            return
        valid = verdict.status == RunVerdict.STATUS_VALID
        robustness = dict(zip(verdict.requirement_names, verdict.robustness))
        end_reason = END_REASONS.get(current.end.end_reason, "") if current.end else ""
        fallbacks = len(current.fallback_stamps)
        mcap = None
        if current.recorder is not None:
            detail = "" if complete else "recording incomplete: " + str(current.recorded)
            try:
                current.recorder.add_metadata("autosim.verdict", {
                    "status": "valid" if valid else "invalid", "reason": verdict.reason,
                    "samples": str(verdict.samples), "end_reason": end_reason,
                    "fallbacks": str(fallbacks),
                    **{f"robustness.{k}": repr(v) for k, v in robustness.items()}})
                mcap = current.recorder.finish(status="completed", detail=detail)
            except RecorderError as error:
                current.recorder = None
                self.stop_on_storage_error(run, error)
                return
        elif self.record:
            return  # its recording failed: the run was never complete (stop_on_storage_error)
        try:
            record = self.session.complete(
                run.run_id, valid=valid, robustness=robustness, reason=verdict.reason,
                end_reason=end_reason, samples=verdict.samples, mcap=mcap, fallbacks=fallbacks)
        except OSError as error:  # the journal cannot be written (a cut line is dropped on resume)
            self.stop_on_storage_error(run, error)
            return
        self.current = None
        self.get_logger().info(
            f"run {run.run_id} {record.status}"
            + (f" ({record.reason})" if record.reason else "")
            + (f" with {fallbacks} CA fallback decision(s)" if fallbacks else "") + ": "
            + ", ".join(f"{k}={v:.4f}" for k, v in robustness.items())
            + f" [{record.timings['wall']:.2f} s]")
        self.publish_status()
        self.ca_timeouts = self.ca_timeouts + [run.run_id] if end_reason == "ca_timeout" else []
        if len(self.ca_timeouts) >= CA_STALL_RUNS:
            self.stop(CA_STALLED_EXIT, f"the CA node stopped answering: runs "
                      f"{', '.join(self.ca_timeouts)} got no ca/setpoint within the timeout "
                      "(CA_TIMEOUT); stopping so that the node graph is restarted")

    def stop(self, code: int, problem: str) -> None:
        """End the node with exit ``code`` (see test_manager.orchestration.supervisor) after ``problem``."""
        self.get_logger().error(problem)
        self.exit_code = code
        self.finished = True

    def stop_on_storage_error(self, run: PlannedRun, error: Exception) -> None:
        """A run that cannot be recorded or journaled is not complete: never journal it."""
        if not self.exit_code:
            self.stop(STORAGE_ERROR_EXIT, f"run {run.run_id} cannot be recorded or journaled in "
                      f"{self.run_dir}: {error}; it is not journaled, and the campaign stops")

    def publish_status(self) -> None:
        entries = self.session.progress()
        msg = CampaignStatus(campaign=self.config.name,
                             case_names=[e.case for e in entries],
                             requirement_names=[e.requirement for e in entries],
                             simulations=[e.simulations for e in entries],
                             min_lcb=[float(e.min_lcb) for e in entries],
                             verdicts=[int(e.verdict) for e in entries],
                             total_simulations=len(self.session.journal.records)
                             - self.session.invalid_runs,
                             invalid_runs=self.session.invalid_runs,
                             done=self.session.done)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.status_pub.publish(msg)

    def abort_current_run(self) -> None:
        if self.current is not None and self.current.recorder is not None:
            try:
                self.current.recorder.finish(status="aborted",
                                             detail="test manager shut down during the run")
            except RecorderError as error:
                self.get_logger().error(str(error))


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    try:
        node = ManagerNode()
    except (CampaignError, SessionError, OSError, ValueError) as error:
        print(f"test_manager: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        sys.exit(CONFIG_ERROR_EXIT)
    code = 0
    try:
        while rclpy.ok() and not node.finished:
            rclpy.spin_once(node, timeout_sec=0.1)
        # Let the DONE answer leave before the service disappears.
        linger = time.monotonic() + 1.0
        while rclpy.ok() and time.monotonic() < linger:
            rclpy.spin_once(node, timeout_sec=0.05)
        code = node.exit_code
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 130
    finally:
        node.abort_current_run()
        node.session.close()
        node.destroy_node()
        rclpy.try_shutdown()
    sys.exit(code)


if __name__ == "__main__":
    main()
