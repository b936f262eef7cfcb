"""Start, watch and stop the node processes of a campaign (there is no ROS launch here).

Each node runs as its own OS process in its own session (process group),
with its combined output appended to ``<log_dir>/<name>.log``. The
supervisor reports a node that exits, gives the tail of its log, and stops
everything in a stated order: SIGTERM first (nodes finish their files), then
SIGKILL after a grace period.

Profiling: with ``AUTOSIM_PROFILE=DIR`` in the environment every node runs
under ``cProfile`` and writes ``DIR/<name>.prof`` when it exits normally
(read them with ``python -m pstats``); ``bench/campaign_bench.py --profile``
uses it to break a run's time down by process.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

from ..runs.manager import CA_STALLED_EXIT, STORAGE_ERROR_EXIT

# Exit codes by which a bench node says why it stopped (besides 0, done, and
# 130, interrupted); the orchestrator acts on them. The test manager's own
# (CA_STALLED_EXIT, STORAGE_ERROR_EXIT) are defined with its core.
CONFIG_ERROR_EXIT = 2   # the node refused its configuration (e.g. the campaign file)

__all__ = ["CA_STALLED_EXIT", "CONFIG_ERROR_EXIT", "STORAGE_ERROR_EXIT", "Exit", "NodeProcess",
           "Supervisor", "ros_args"]


def ros_args(parameters: Mapping[str, object], namespace: str = "/") -> list[str]:
    """``--ros-args -p name:=value ...`` for a node's parameters, in ``namespace``.

    Under a namespace other than the root, ``/clock`` (absolute: the one name a
    namespace does not move) is remapped to the namespace's ``clock``, so that a
    node reading simulation time reads its own worker's simulator.
    """
    args = ["--ros-args"]
    if namespace != "/":
        args += ["-r", f"__ns:={namespace}", "-r", "/clock:=clock"]
    for name, value in parameters.items():
        # Parameter values are parsed as YAML; JSON is YAML, and a JSON string
        # stays a string even when it looks like a list or a number.
        text = json.dumps(value)
        args += ["-p", f"{name}:={text}"]
    return args


class NodeProcess:
    """One child process whose stdout and stderr go to a log file."""

    def __init__(self, name: str, argv: Sequence[str], env: Mapping[str, str], log: Path,
                 cwd: Path | None = None) -> None:
        self.name = name
        self.log = log
        log.parent.mkdir(parents=True, exist_ok=True)
        self._out = log.open("ab")
        self.popen = subprocess.Popen(list(argv), env=dict(env), cwd=cwd, stdout=self._out,
                                      stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                      start_new_session=True)

    @property
    def pid(self) -> int:
        return self.popen.pid

    def poll(self) -> int | None:
        return self.popen.poll()

    def output(self) -> str:
        return self.log.read_text(errors="replace")

    def tail(self, lines: int = 20) -> str:
        return "\n".join(self.output().splitlines()[-lines:])

    def send(self, sig: int) -> None:
        if self.popen.poll() is None:
            try:
                os.killpg(self.popen.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, grace: float = 10.0) -> int:
        """SIGTERM, then SIGKILL after ``grace`` seconds; returns the exit code."""
        self.send(signal.SIGTERM)
        self.send(signal.SIGCONT)  # a stopped (hung) node acts on SIGTERM only once continued
        try:
            self.popen.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            self.send(signal.SIGKILL)
            self.popen.wait(timeout=10)
        self._out.close()
        return self.popen.returncode


@dataclass(frozen=True)
class Exit:
    """A node that has exited: its name, exit code and the tail of its log."""

    name: str
    code: int
    tail: str


class Supervisor:
    """The node processes of one campaign worker graph."""

    def __init__(self, env: Mapping[str, str], log_dir: Path, cwd: Path | None = None) -> None:
        self.env = dict(env)
        self.log_dir = log_dir
        self.cwd = cwd
        self.nodes: dict[str, NodeProcess] = {}

    def start(self, name: str, module: str, parameters: Mapping[str, object] | None = None,
              namespace: str = "/") -> NodeProcess:
        """Start ``python -m module`` as node ``name`` with ROS parameters, in ``namespace``."""
        profile = self.env.get("AUTOSIM_PROFILE")
        profiler = (["-m", "cProfile", "-o", str(Path(profile) / f"{name}.prof")]
                    if profile else [])
        argv = [sys.executable, *profiler, "-m", module, *ros_args(parameters or {}, namespace)]
        env = dict(self.env, PYTHONUNBUFFERED="1")
        node = NodeProcess(name, argv, env, self.log_dir / f"{name}.log", self.cwd)
        self.nodes[name] = node
        return node

    def exited(self) -> list[Exit]:
        """Nodes that have exited since they were started."""
        return [Exit(name, node.poll(), node.tail()) for name, node in self.nodes.items()
                if node.poll() is not None]

    def has_exited(self, name: str) -> bool:
        """True while node ``name`` is known and its process has exited."""
        node = self.nodes.get(name)
        return node is not None and node.poll() is not None

    def wait(self, name: str, timeout: float) -> int | None:
        """Wait up to ``timeout`` s for node ``name`` to exit; its code or None."""
        deadline = time.monotonic() + timeout
        node = self.nodes[name]
        while node.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        return node.poll()

    def stop(self, order: Sequence[str] | None = None, grace: float = 10.0) -> dict[str, int]:
        """Stop every node, in ``order`` first (the rest after); returns exit codes."""
        names = list(order or []) + [n for n in self.nodes if n not in (order or [])]
        return self.stop_only(names, grace)

    def stop_only(self, names: Sequence[str], grace: float = 10.0) -> dict[str, int]:
        """Stop the nodes ``names`` (those still known), in that order; returns exit codes."""
        return {name: self.nodes.pop(name).stop(grace) for name in names if name in self.nodes}
