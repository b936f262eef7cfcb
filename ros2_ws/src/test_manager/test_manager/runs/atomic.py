"""Writing a file so that a crash leaves either the old file or the whole new one.

:func:`write_atomic` writes the data under a temporary name beside the
target (``.<name>.<pid>.tmp``: hidden, and unique per process, so two
processes writing the same file never share one), fsyncs it, renames it
over the target with ``os.replace`` and then fsyncs the directory, so a
file under its real name is always complete: a reader never sees half of a
``summary.json``, a campaign copy or a JUnit file. On failure the temporary
file is removed and the error raised.

:func:`fsync_directory` is the last step on its own, for files that are
written in other ways: the journal's appends (``runs/journal.py``) and the
MCAP recordings streamed to ``<path>.partial`` (``runs/recorder.py``).
"""
from __future__ import annotations

import os
from pathlib import Path


def fsync_directory(directory: Path) -> None:
    """Make a created or renamed file's directory entry durable, where the platform can.

    Best effort on purpose: the file itself is already complete and
    fsync-ed, and some filesystems cannot fsync a directory at all.
    """
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_atomic(path: Path, data: bytes | str) -> None:
    """Write ``data`` (text: UTF-8) to ``path`` whole or not at all (module docstring);
    the folder must exist."""
    path = Path(path)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(temporary, "wb") as f:
            f.write(payload)
            f.flush()
            os.fsync(f.fileno())
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)
    fsync_directory(path.parent)


__all__ = ["fsync_directory", "write_atomic"]
