"""Replay a recorded AutoSim run: ``python3 scripts/replay.py RUN.mcap [options]``.

Re-scores the run file (every sample of its truth, in order, through a fresh
STL scorer built from the requirements recorded in the file; a file of
autosim_msgs 1.x too) and prints, per
requirement, the recorded and the re-scored robustness. Exit status: 0
when the recorded verdict is reproduced exactly (or the run was recorded
INVALID, so there is nothing to reproduce), 1 on any mismatch, 2 when the
file cannot be replayed (missing, not an MCAP file, truncated, no traffic,
no verdict), with one line on stderr naming the file and the problem.

``--resimulate`` also simulates the run again from the file alone (the
scenario text, parameter values, timing, requirements and run seed it
records) with
the direct backend and the built-in BC-MPC, and compares its robustness with
the recorded one (exit 1 if they differ: another CA system was under test,
or the code changed).

``--plot OUT.png`` also draws the run's time-lapse (tracks and online
robustness, like the paper's Fig. 18). ``--publish`` also publishes every
recorded topic again over DDS, in the current ROS domain
(``ROS_DOMAIN_ID``), with the recorded QoS and the recorded timing
(log-time gaps) divided by ``--rate``; it first waits up to ``--wait``
seconds for subscribers to match. ``--foxglove OUT.mcap`` writes a copy for
Foxglove with the live view's scene added (``/autosim/scene``), to open with
docs/foxglove/autosim_layout.json, the layout of ``run_campaign.py --live``.
"""
from __future__ import annotations

import argparse
import importlib
import math
import signal
import sys
import time
from pathlib import Path

import yaml

from ..analysis.replay import ReplayError, RescoreResult, rescore, resimulate_run_file
from ..runs.mcap_log import McapLogError, RunLog, open_run
from .checkout import Checkout
from .outputs import OutputError, output_file
from .parser import ArgumentParser, input_path

EXIT_REPRODUCED = 0
EXIT_MISMATCH = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
PROG = "replay.py"


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[1],
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mcap", type=input_path, help="a run file, runs/<case>/<run_id>.mcap")
    parser.add_argument("--plot", metavar="OUT.png",
                        help="write the run's time-lapse figure to OUT.png")
    parser.add_argument("--foxglove", metavar="OUT.mcap",
                        help="write a copy with the live view's /autosim/scene for Foxglove")
    parser.add_argument("--resimulate", action="store_true",
                        help="also simulate the run again from the file alone (built-in "
                             "BC-MPC) and compare the robustness")
    parser.add_argument("--publish", action="store_true",
                        help="publish every recorded topic again over DDS")
    parser.add_argument("--rate", type=_positive,
                        help="with --publish: playback speed, recorded time / rate (default 1)")
    parser.add_argument("--wait", type=_positive, metavar="S",
                        help="with --publish: seconds to wait for subscribers (default 10)")
    args = parser.parse_args(argv)
    for option, default in (("rate", 1.0), ("wait", 10.0)):
        if getattr(args, option) is None:
            setattr(args, option, default)
        elif not args.publish:
            parser.error(f"--{option} only applies with --publish")
    return args


def _run_description(result: RescoreResult) -> str:
    lapse = result.time_lapse
    where = ", ".join(part for part in (f"case {lapse.case}" if lapse.case else "",
                                        f"scenario {lapse.scenario}" if lapse.scenario else "",
                                        f"CA {result.ca}" if result.ca else "")
                      if part)
    return (f"run {result.run_id}" + (f" ({where})" if where else "")
            + f": {lapse.samples} samples re-scored")


def report(result: RescoreResult) -> int:
    """Print the comparison; the exit status it calls for."""
    print(_run_description(result))
    rescored = result.time_lapse.final
    if result.status != "valid":
        what = ("recorded verdict INVALID" + (f" ({result.reason})" if result.reason else "")
                if result.status is not None else
                f"no verdict recorded (recording {result.recording_status or 'status unknown'})")
        print(f"{what}; re-scored robustness, for information:")
        for name, value in rescored.items():
            print(f"  {name:<14} {value!r}")
        if result.status is None:
            print(f"{PROG}: {result.path}: holds no verdict to compare with", file=sys.stderr)
            return EXIT_BAD_INPUT
        return EXIT_REPRODUCED
    header = ("requirement", "recorded (RunVerdict)", "recorded (metadata)", "re-scored", "")
    rows = [header] + [(c.name, "missing" if c.in_verdict is None else repr(c.in_verdict),
                        "missing" if c.in_metadata is None else repr(c.in_metadata),
                        repr(c.rescored), "equal" if c.matches else "MISMATCH")
                       for c in result.checks]
    widths = [max(len(row[i]) for row in rows) for i in range(len(header))]
    for row in rows:
        print("  ".join(cell.ljust(width) for cell, width in zip(row, widths)).rstrip())
    if result.online_compared:
        print(f"online robustness: {result.online_compared} of {result.time_lapse.samples} "
              "samples recorded, " + ("all equal to the re-scored stream"
                                      if not result.online_mismatches else
                                      f"{result.online_mismatches} DIFFER from the re-scored "
                                      "stream"))
    for problem in result.problems:
        print(f"MISMATCH: {problem}")
    if result.reproduced:
        print("verdict reproduced exactly")
        return EXIT_REPRODUCED
    print("verdict NOT reproduced")
    return EXIT_MISMATCH


def compare_resimulated(result: RescoreResult, path: Path) -> int:
    """Simulate the run again from its file; print the comparison; the exit status."""
    again, valid = resimulate_run_file(path)
    recorded = {check.name: check.in_verdict if check.in_verdict is not None
                else check.in_metadata for check in result.checks}
    print(f"simulated again from the file's scenario ({again.samples} samples, "
          f"{'valid' if valid else 'INVALID'}):")
    same = valid and bool(recorded)
    for name, value in again.final.items():
        equal = recorded.get(name) == value
        same = same and equal
        print(f"  {name:<14} {value!r}  {'equal' if equal else 'DIFFERS from ' + repr(recorded.get(name))}")
    print("simulation reproduced exactly" if same else "simulation NOT reproduced")
    return EXIT_REPRODUCED if same else EXIT_MISMATCH


def plot(result: RescoreResult, out: Path) -> None:
    from ..analysis import figures

    lapse = result.time_lapse
    values = ", ".join(f"{k}={v:g}" for k, v in lapse.parameters.items())
    where = " / ".join(part for part in (lapse.case, lapse.scenario) if part)
    figure = figures.time_lapse(lapse, title=f"{result.run_id} ({where})\n{values}")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(figures.png_bytes(figure))
    print(f"time-lapse written to {out}")


def _message_class(type_name: str) -> type | None:
    """The installed message class of ``pkg/msg/Type``; None when the installed
    interfaces have no such type (a 1.x file's ``Robustness``)."""
    package, _, name = type_name.split("/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError):
        return None


def _qos(log: RunLog, topic: str):
    """The QoS the recorded publisher offered (rosbag2 ``offered_qos_profiles``)."""
    from rclpy.qos import (QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile,
                           QoSReliabilityPolicy)

    text = log.channels[topic].offered_qos_profiles
    try:
        profile = (yaml.safe_load(text) or [None])[0]
        history = QoSHistoryPolicy[profile["history"].upper()]
        return QoSProfile(history=history, depth=max(int(profile["depth"]), 1),
                          reliability=QoSReliabilityPolicy[profile["reliability"].upper()],
                          durability=QoSDurabilityPolicy[profile["durability"].upper()])
    except (yaml.YAMLError, TypeError, KeyError, ValueError, AttributeError):
        raise ReplayError(f"{log.path}: topic {topic} has no usable offered_qos_profiles "
                          f"metadata ({text[:80]!r}); cannot re-offer its QoS") from None


def publish(path: Path, rate: float, wait: float) -> None:
    """Publish every recorded message again, raw CDR, with the recorded timing / ``rate``."""
    import rclpy
    from rclpy.duration import Duration
    from rclpy.executors import SingleThreadedExecutor

    log = open_run(path)
    rclpy.init()
    node = rclpy.create_node("autosim_replay")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        classes = {topic: _message_class(info.type_name) for topic, info in log.channels.items()}
        for topic in [t for t, cls in classes.items() if cls is None]:
            print(f"not published: {topic} ({log.channels[topic].type_name} is no type of the "
                  "installed interfaces; a file recorded with an older autosim_msgs)")
        publishers = {topic: node.create_publisher(cls, topic, _qos(log, topic))
                      for topic, cls in classes.items() if cls is not None}

        def matched() -> bool:
            # Every reader the graph knows of is matched, and there is at least one.
            counts = [(p.get_subscription_count(), node.count_subscribers(t))
                      for t, p in publishers.items()]
            return any(known for _, known in counts) and all(m >= k for m, k in counts)

        deadline = time.monotonic() + wait
        while not matched() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        if not matched():
            print(f"no subscriber matched within {wait:g} s; publishing anyway")
        duration = (log.end_time_ns - log.start_time_ns) / 1e9
        count = sum(log.channels[topic].message_count for topic in publishers)
        print(f"publishing {count} messages on {len(publishers)} topics "
              f"({duration:.2f} s recorded, {duration / rate:.2f} s at rate {rate:g})")
        start = time.monotonic()
        for message in log.raw_messages(list(publishers)):
            due = start + (message.log_time_ns - log.start_time_ns) / 1e9 / rate
            while (remaining := due - time.monotonic()) > 0:
                executor.spin_once(timeout_sec=remaining)
            publishers[message.topic].publish(message.data)
        for publisher in publishers.values():
            # Reliable readers must get everything before the writers disappear.
            publisher.wait_for_all_acked(Duration(seconds=10.0))
        print(f"published {count} messages")
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def main(argv: list[str], checkout: Checkout) -> int:
    """``replay.py ARGV``: the exit status (module docstring); ``checkout`` is not
    needed."""
    args = parse_args(argv)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        plot_file = output_file("--plot", args.plot)
        foxglove_file = output_file("--foxglove", args.foxglove)
        result = rescore(args.mcap)
        status = report(result)
        if args.resimulate:
            status = max(status, compare_resimulated(result, args.mcap))
        if plot_file is not None:
            plot(result, plot_file)
        if foxglove_file is not None:
            from ..analysis.foxglove_export import export

            foxglove_file.parent.mkdir(parents=True, exist_ok=True)
            counts = export(args.mcap, foxglove_file)
            scenes = counts.pop("/autosim/scene")
            rows = counts.pop("/autosim/robustness")
            print(f"Foxglove copy written to {foxglove_file}: {sum(counts.values())} recorded "
                  f"messages, {scenes} scene updates and {rows} robustness rows")
        if args.publish:
            publish(args.mcap, args.rate, args.wait)
    except (McapLogError, ReplayError, OutputError) as error:
        print(f"{PROG}: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:
        print(f"{PROG}: {error.filename or args.mcap}: {error.strerror or error}",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return status
