"""A real full disk for tests: a tiny tmpfs mounted in a user and mount namespace of
its own (no root needed where unprivileged user namespaces are allowed; the mount
goes with the namespace)."""
from __future__ import annotations

import shutil
import subprocess
from functools import cache
from pathlib import Path

_UNSHARE = ("unshare", "--user", "--map-root-user", "--mount", "sh", "-c")


def _mount(mount: Path | str, size: str) -> str:
    return f"mount -t tmpfs -o size={size} tmpfs {mount}"


def tmpfs_command(mount: Path, size: str, command: str) -> list[str]:
    """The argv that runs the shell ``command`` with a tmpfs of ``size`` (e.g. ``256k``,
    ``2m``) mounted on the existing folder ``mount``."""
    return [*_UNSHARE, f"{_mount(mount, size)} && {command}"]


@cache
def can_mount_tmpfs() -> bool:
    """Whether :func:`tmpfs_command` works on this machine (else its tests skip)."""
    if shutil.which("unshare") is None:
        return False
    probe = subprocess.run(
        [*_UNSHARE, f"d=$(mktemp -d) && {_mount('$d', '64k')} && umount $d && rmdir $d"],
        capture_output=True)
    return probe.returncode == 0
