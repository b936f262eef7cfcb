"""Helpers for tests that run whole campaigns with scripts/run_campaign.py."""
from __future__ import annotations

import json
import re
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import autosim_env
from test_manager.cli.checkout import Checkout

ROOT = Path(__file__).resolve().parent.parent
RUN_CAMPAIGN = str(ROOT / "scripts" / "run_campaign.py")
E2E_CAMPAIGN = ROOT / "tests" / "data" / "e2e.yaml"
# Exit status of a finished campaign whose verdicts fail the default gate
# (--fail-on falsified): e2e.yaml and reliability/data/rel.yaml falsify wide_berth.
GATE_FAILED = 1


def run_dir_of(output: str) -> Path:
    match = re.search(r"\) in (\S+)", output)
    assert match, f"no run folder announced in:\n{output}"
    return Path(match.group(1))


def domain_of(output: str) -> int:
    match = re.search(r"ROS domain (\d+)", output)
    assert match, f"no ROS domain announced in:\n{output}"
    return int(match.group(1))


def journal(run_dir: Path) -> list[dict]:
    lines = (run_dir / "journal.jsonl").read_text().splitlines()
    return [json.loads(line) for line in lines[1:] if line.strip()]


def node_pids(module: str, domain: int, namespace: str | None = None) -> list[int]:
    """PIDs of ``python -m module`` processes running in ROS domain ``domain`` (and,
    if given, started in ``namespace``: ``--ros-args -r __ns:=namespace``)."""
    pids = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cmdline = (proc / "cmdline").read_bytes().split(b"\0")
            environ = (proc / "environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if module.encode() in cmdline and f"ROS_DOMAIN_ID={domain}".encode() in environ \
                and (namespace is None or f"__ns:={namespace}".encode() in cmdline):
            pids.append(int(proc.name))
    return pids


def pid_of(module: str, domain: int, timeout: float, namespace: str | None = None) -> int:
    """The PID of the one ``python -m module`` process in ROS domain ``domain`` (see
    :func:`node_pids`), once there is exactly one: a node being (re)started by the
    bench is waited for."""
    deadline = time.monotonic() + timeout
    while len(pids := node_pids(module, domain, namespace)) != 1:
        if time.monotonic() > deadline:
            raise AssertionError(f"not exactly one {module} process in ROS domain {domain}"
                                 f"{f' under {namespace}' if namespace else ''} within "
                                 f"{timeout} s: {pids}")
        time.sleep(0.02)
    return pids[0]


def wait_for_text(path: Path, pattern: str, timeout: float) -> re.Match[str]:
    """Wait until ``pattern`` (a regex) appears in the text file ``path`` (e.g. a node log)."""
    deadline = time.monotonic() + timeout
    regex = re.compile(pattern)
    while True:
        text = path.read_text(errors="replace") if path.is_file() else ""
        match = regex.search(text)
        if match:
            return match
        if time.monotonic() > deadline:
            raise AssertionError(f"{path} did not show {pattern!r} within {timeout} s; its "
                                 f"end:\n{text[-3000:]}")
        time.sleep(0.05)


def exit_code(popen: subprocess.Popen, timeout: float, output: Callable[[], str]) -> int:
    """The exit code of ``popen`` within ``timeout`` s; else fail, showing the end of
    ``output()`` (its log), not just the command that timed out."""
    try:
        return popen.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        raise AssertionError(f"{popen.args} did not exit within {timeout} s; its output "
                             f"ends:\n{output()[-3000:]}") from None


def campaign_args(*extra: str) -> list[str]:
    return [RUN_CAMPAIGN, *extra]


def checkout() -> Checkout:
    """This checkout, with the environment of now, for a command line of
    ``test_manager.cli`` run in this process (as its script would run it)."""
    return Checkout(ROOT, autosim_env.runtime_env())


def run_cli(module: ModuleType, argv: list[str], capsys) -> tuple[int, str, str]:
    """``module.main(argv)`` (a command line of ``test_manager.cli``) in this process, as
    its script runs it; (exit status, stdout, stderr), argparse's refusals included."""
    try:
        code = module.main(argv, checkout())
    except SystemExit as exit_:  # argparse refusals
        code = exit_.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err
