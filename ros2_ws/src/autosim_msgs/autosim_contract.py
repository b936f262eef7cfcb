"""Topic names, QoS profiles and frame of the AutoSim node graph.

Installed with ``autosim_msgs`` so that every node (ours, or a third
party's written in Python) uses the very same names and QoS; nodes written
in other languages follow ``docs/interface.md``, which states the same.

The names of a worker graph (simulator, CA node, monitor) are relative, so
that N worker graphs run side by side under namespaces ``/w0``, ``/w1``, …
The test manager's names are absolute: one manager per campaign serves the
simulators of every namespace.
"""
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import (QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile,
                       QoSReliabilityPolicy)

FRAME_ID = "ned"  # x north, y east, angles clockwise from north [rad], SI units

CLOCK = "clock"
# The CA system's input, at decision samples (TrafficState; every sample only
# with the simulator's traffic_every_sample), and with perception its perceived
# picture (PerceivedTraffic), just before it.
TRAFFIC = "sim/traffic"
PERCEPTION = "sim/perception"
# The truth of every sample, in batches (TruthBatch), off the CA system's path:
# for the monitor, the recorder and the live view.
TRUTH = "sim/truth"
ROUTE = "mission/route"
SETPOINT = "ca/setpoint"
RUN_EVENT = "sim/run_event"
ODOMETRY = "sim/ownship/odom"
ROBUSTNESS = "monitor/robustness"  # RobustnessBatch, one per TruthBatch
VERDICT = "monitor/verdict"
NEXT_RUN = "/test_manager/next_run"
STATUS = "/test_manager/status"
# The run id of the simulator's start-up probe (docs/interface.md, "Start-up
# probe"): a request the CA node answers like any other, but no monitor,
# recorder or view treats it as a run.
PROBE_RUN_ID = "autosim/probe"

# std_msgs/String (JSON) published by the bench for worker graphs that run on
# other hosts (scripts/run_worker.py): which nodes to start, with which parameters.
WORKER_CONFIG = "/autosim/worker_config"

# Every sample must arrive: reliable + KEEP_LAST drops unacknowledged samples
# from the writer's history when a reader is slow, KEEP_ALL does not.
STREAM_QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_ALL,
                        reliability=QoSReliabilityPolicy.RELIABLE,
                        durability=QoSDurabilityPolicy.VOLATILE)

# Latched: a node that joins late still gets the current route / status.
LATCHED_QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=1,
                         reliability=QoSReliabilityPolicy.RELIABLE,
                         durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)

# Reliable and kept for a reader that matches late. A node's first message can
# go out before its writer has matched a reader that is already there
# (discovery is not symmetric), and a volatile message is then lost: a
# restarted monitor's first verdict was. One verdict per run: 16 are plenty.
KEPT_QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=16,
                      reliability=QoSReliabilityPolicy.RELIABLE,
                      durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)

TOPIC_QOS = {
    CLOCK: STREAM_QOS,  # compatible with the best-effort /clock readers of use_sim_time
    ODOMETRY: STREAM_QOS,
    TRAFFIC: STREAM_QOS,
    PERCEPTION: STREAM_QOS,
    TRUTH: STREAM_QOS,
    ROUTE: LATCHED_QOS,
    SETPOINT: STREAM_QOS,
    RUN_EVENT: STREAM_QOS,
    ROBUSTNESS: STREAM_QOS,
    VERDICT: KEPT_QOS,
    STATUS: LATCHED_QOS,
    WORKER_CONFIG: LATCHED_QOS,
}


def spin_until_shutdown(node: Node) -> None:
    """Spin ``node`` until SIGINT/SIGTERM, then destroy it and shut rclpy down.

    On rclpy's ``EventsExecutor``, which dispatches in C++ instead of
    rebuilding a wait set in Python on every wake-up (docs/RESULTS.md, "Speed
    of a run over DDS"); one ``spin_once`` at a time, because its ``spin()``
    stays in C++, where Python's signal handlers never run.
    """
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
