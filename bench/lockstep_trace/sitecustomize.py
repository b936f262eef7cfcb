"""Wall-clock trace of the lock-step loop, injected into every bench node (no node code changes).

``bench/campaign_bench.py --trace`` puts this folder first on ``PYTHONPATH``
and sets ``AUTOSIM_TRACE=DIR``; Python then imports this module at start-up
in every process of the campaign. Outside the bench nodes (``-m
<pkg>.<name>_node``) or without ``AUTOSIM_TRACE`` it does nothing.

It wraps, in rclpy, ``Publisher.publish``, the subscription callbacks (via
``Node.create_subscription``), the executor's take of a subscription's
message (``Executor._take_subscription``: rcl take plus deserialisation),
and ``WaitSet.wait`` (the executor's block in rcl_wait; neither of these
two is Python's under the EventsExecutor), and stamps each
with ``time.monotonic_ns()`` (CLOCK_MONOTONIC: one clock for all
processes). Messages are keyed by (topic, run_id, stamp) read from the
message, or, for raw (CDR) subscriptions, from the bytes' leading
``std_msgs/Header`` and ``run_id``. At exit the process writes
``DIR/<node>.trace.json``: its events and its CPU time (getrusage).
"""
from __future__ import annotations

import atexit
import json
import os
import resource
import struct
import sys
import time

_DIR = os.environ.get("AUTOSIM_TRACE")
_ARGV = sys.orig_argv
_MODULE = _ARGV[_ARGV.index("-m") + 1] if "-m" in _ARGV[:-1] else ""
_NODE = _MODULE.rsplit(".", 1)[-1] if _MODULE.endswith("_node") else None


def _raw_key(data: bytes) -> tuple[str, int]:
    """(run_id, stamp ns) from CDR that starts with a std_msgs/Header and a run_id string."""
    try:
        sec, nanosec, frame_len = struct.unpack_from("<iII", data, 4)
        offset = 16 + frame_len
        offset += -(offset - 4) % 4  # CDR alignment, counted after the 4-byte encapsulation
        (run_len,) = struct.unpack_from("<I", data, offset)
        run_id = data[offset + 4:offset + 3 + run_len].decode()
        return run_id, sec * 1_000_000_000 + nanosec
    except (struct.error, UnicodeDecodeError):
        return "", -1


def _key(msg: object) -> tuple[str, int, bool]:
    """(run_id, stamp ns, setpoint_requested) of a message (bytes: raw CDR)."""
    if isinstance(msg, (bytes, bytearray)):
        run_id, stamp = _raw_key(bytes(msg))
        return run_id, stamp, False
    header = getattr(msg, "header", None)
    stamp = header.stamp if header is not None else getattr(msg, "clock", None)
    ns = stamp.sec * 1_000_000_000 + stamp.nanosec if stamp is not None else -1
    return getattr(msg, "run_id", ""), ns, bool(getattr(msg, "setpoint_requested", False))


def _install() -> None:
    import rclpy.executors
    import rclpy.node
    import rclpy.publisher
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

    events: list[tuple] = []
    now = time.monotonic_ns
    last_take = [0, 0]
    last_wait = [0, 0]

    publish = rclpy.publisher.Publisher.publish

    def traced_publish(self, msg):
        t0 = now()
        publish(self, msg)
        events.append(("pub", self.topic_name, *_key(msg), t0, now()))

    rclpy.publisher.Publisher.publish = traced_publish

    take = rclpy.executors.Executor._take_subscription

    def traced_take(self, sub):
        last_take[0] = now()
        result = take(self, sub)
        last_take[1] = now()
        return result

    rclpy.executors.Executor._take_subscription = traced_take

    wait = _rclpy.WaitSet.wait

    def traced_wait(self, timeout):
        last_wait[0] = now()
        wait(self, timeout)
        last_wait[1] = now()

    _rclpy.WaitSet.wait = traced_wait

    create_subscription = rclpy.node.Node.create_subscription

    def traced_create_subscription(self, msg_type, topic, callback, *args, **kwargs):
        def traced_callback(msg, *rest):
            t0 = now()
            result = callback(msg, *rest)
            events.append(("cb", topic, *_key(msg), t0, now(), *last_take, *last_wait))
            # Zeros on the next callback: its take was not Python's (EventsExecutor).
            last_take[:] = last_wait[:] = (0, 0)
            return result
        return create_subscription(self, msg_type, topic, traced_callback, *args, **kwargs)

    rclpy.node.Node.create_subscription = traced_create_subscription

    def dump() -> None:
        usage = resource.getrusage(resource.RUSAGE_SELF)
        path = os.path.join(_DIR, f"{_NODE}.trace.json")
        with open(path, "w") as out:
            json.dump({"node": _NODE, "pid": os.getpid(), "cpu_user": usage.ru_utime,
                       "cpu_system": usage.ru_stime, "events": events}, out)

    atexit.register(dump)


if _DIR and _NODE:
    _install()
