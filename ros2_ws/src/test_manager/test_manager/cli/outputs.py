"""Output paths of the command lines, checked before any work is done.

A command that simulates for minutes or hours and only then finds that it
cannot write its result has wasted them (``run_campaign.py --junit
/proc/nonexistent/x.xml`` ran the whole campaign and then exited 3). So
every command line passes each file and folder it will write, as the user
typed it, through :func:`output_file` or :func:`output_folder` first; a
path that cannot be written raises :class:`OutputError`, whose one-line
message names the option and the path, and the command exits 2 with
nothing written.

Writable means: the path names something (not empty, no NUL byte, each
name short enough for the file system), is not a folder (for a file) or
not a file (for a folder), is no device or FIFO (not even ``/dev/null``:
an atomic write renames its file over the target, which would replace the
device itself), and the nearest folder on the way that exists is a folder in
which an entry can be created. That last part is probed by creating and
removing a hidden temporary file there: permissions alone say yes to root
on a read-only or virtual file system such as ``/proc``. Folders on the
way that do not exist yet are created by the command when it writes.
"""
from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from vessel_sim.core.strict_yaml import as_typed

#: The longest name of one file or folder most file systems take [bytes].
NAME_MAX = 255


class OutputError(Exception):
    """An output path given on the command line cannot be written."""


def output_file(option: str, given: str | Path | None) -> Path | None:
    """The file ``given`` for ``option`` (None: the option was not given), once it can
    be written (module docstring); else OutputError."""
    return _checked(option, given, folder=False)


def output_folder(option: str, given: str | Path | None) -> Path | None:
    """The folder ``given`` for ``option`` (None: not given), once files can be
    created in it or it can be created (module docstring); else OutputError."""
    return _checked(option, given, folder=True)


def _checked(option: str, given: str | Path | None, *, folder: bool) -> Path | None:
    if given is None:
        return None
    text = str(given)
    what = "folder" if folder else "file"

    def refuse(problem: str) -> OutputError:
        return OutputError(f"{option} {as_typed(text)}: {problem}")

    if not text:
        raise refuse(f"is empty; name the {what} to write")
    if "\0" in text:
        raise refuse("contains a NUL byte, which no path can hold")
    path = Path(text)
    if any(len(os.fsencode(part)) > NAME_MAX for part in path.parts):
        raise refuse(f"holds a name longer than {NAME_MAX} bytes, which file systems refuse")
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        mode = None
    except OSError as error:  # e.g. a file where a folder should be on the way
        raise refuse(f"cannot be written: {error.strerror}") from None
    if mode is not None:
        if stat.S_ISDIR(mode) != folder:
            raise refuse("is a folder; name the file to write" if not folder else
                         "is a file, not a folder")
        if not folder and not stat.S_ISREG(mode):
            raise refuse("is not a regular file (a device, FIFO or socket); name a file to "
                         "write")
    nearest = path if mode is not None and folder else path.parent
    while not nearest.exists() and nearest != nearest.parent:
        nearest = nearest.parent
    if not nearest.is_dir():
        raise refuse(f"cannot be written: {nearest} is not a folder")
    try:
        handle, probe = tempfile.mkstemp(prefix=".autosim-probe-", dir=nearest)
        os.close(handle)
        os.unlink(probe)
    except OSError as error:
        raise refuse(f"cannot be written: nothing can be created in {nearest}: "
                     f"{error.strerror or error}") from None
    return path


__all__ = ["NAME_MAX", "OutputError", "output_file", "output_folder"]
