"""One MCAP file per simulation run, in the layout rosbag2 writes.

:class:`McapRunRecorder` writes raw CDR messages (as a raw rclpy
subscription hands them over, 4-byte encapsulation header included) with
profile ``ros2``, message encoding ``cdr`` and schema encoding ``ros2msg``.
Each channel carries the ``ros2msg`` schema text of its type
(``runs/msg_schema.py``) and the QoS its publishers offer as
``offered_qos_profiles`` metadata (``runs/qos_profiles.py``).

A recording is written to ``<path>.partial`` and renamed to ``<path>`` only
when :meth:`McapRunRecorder.finish` has completed the file, so a file at
``<path>`` is always a finished, valid MCAP file. Its status (completed,
aborted, failed) is a metadata record, see :data:`RECORDING_METADATA_NAME`.

This module must not import rclpy: message objects are the node's business.
"""
from __future__ import annotations

import operator
import os
import queue
import re
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import BinaryIO

from mcap.writer import CompressionType, Writer

from .atomic import fsync_directory
from .msg_schema import TYPE_NAME
from .qos_profiles import OfferedQos, offered_qos_profiles_yaml


class RecordingInputError(ValueError):
    """A recorder call got an argument that is not allowed (a caller bug)."""


class RecorderError(RuntimeError):
    """The recording failed (I/O error such as a full disk) or is closed.

    After an I/O error the partial file is deleted, so no file that looks
    like a valid run is left behind.
    """


#: Metadata record that states how the recording ended.
RECORDING_METADATA_NAME = "autosim.recording"
#: Allowed values of its ``status`` key.
RECORDING_STATUSES = ("completed", "aborted", "failed")
PROFILE = "ros2"
MESSAGE_ENCODING = "cdr"
SCHEMA_ENCODING = "ros2msg"
LIBRARY = "autosim test_manager recorder"
PARTIAL_SUFFIX = ".partial"

# A fully qualified ROS topic name, as rosbag2 stores it.
_TOPIC = re.compile(r"(?:/[A-Za-z_][A-Za-z0-9_]*)+")
# Encapsulation ids a DDS writer may put in front of CDR data
# (CDR/PL_CDR big/little endian, XCDR2 variants).
_ENCAPSULATION_IDS = frozenset({0x00, 0x01, 0x02, 0x03, 0x06, 0x07, 0x08, 0x09, 0x0A, 0x0B})
_UINT64_LIMIT = 2**64

# Commands for the writer thread (tuples: the message one is on the hot path).
_MESSAGE = 0
_CHANNEL = 1
_METADATA = 2
_FINISH = 3


def _check_metadata(name: object, mapping: object) -> dict[str, str]:
    if not isinstance(name, str) or not name:
        raise RecordingInputError(f"metadata name {name!r} is not allowed; use a non-empty string")
    if not isinstance(mapping, Mapping):
        raise RecordingInputError(
            f"metadata {name!r} must be a mapping of str to str, got {type(mapping).__name__}")
    for key, value in mapping.items():
        if not isinstance(key, str) or not isinstance(value, str):
            raise RecordingInputError(
                f"metadata {name!r} entry {key!r}: {value!r} is not allowed; "
                "keys and values must be str (format numbers yourself)")
    return dict(mapping)


def _check_time(name: str, value: object, topic: str) -> int:
    try:
        ns = operator.index(value)
    except TypeError:
        raise RecordingInputError(
            f"{name} {value!r} on {topic} is not allowed; use integer nanoseconds") from None
    if not 0 <= ns < _UINT64_LIMIT:
        raise RecordingInputError(
            f"{name} {ns} on {topic} is not allowed; use integer nanoseconds in [0, 2**64)")
    return ns


class McapRunRecorder:
    """Writes one run to one MCAP file (ros2 profile, CDR, ros2msg schemas).

    ``metadata`` (name -> {key: value}, all str) is written as MCAP
    Metadata records at the start, e.g. run parameters; more can be added
    with :meth:`add_metadata` (verdicts). Records go to ``<path>.partial``
    (an existing stale partial from a crashed run is overwritten); ``path``
    itself must not exist. :meth:`finish` completes the file, adds the
    :data:`RECORDING_METADATA_NAME` record and renames it to ``path``.

    Encoding and disk I/O happen on a writer thread, fed through a
    ``queue.SimpleQueue`` (reentrant ``put``). So :meth:`write` never blocks
    the caller's executor on the disk, and :meth:`finish` is safe to call
    from a SIGINT/SIGTERM handler that interrupted :meth:`write`: the file
    is never finished from a half-updated writer state. The cost: an I/O
    error surfaces as :class:`RecorderError` on the next call after it
    happened, at the latest from :meth:`finish`. The queue is unbounded:
    the writer thread must keep up with the recorded topics' total rate
    (it handles tens of thousands of small messages per second).

    As a context manager, a clean exit finishes with status ``completed``,
    ``KeyboardInterrupt`` with ``aborted`` and any other exception with
    ``failed`` (the exception is named in the detail and re-raised).
    """

    def __init__(self, path: str | os.PathLike[str], *,
                 metadata: Mapping[str, Mapping[str, str]] | None = None,
                 chunk_size: int = 1 << 20) -> None:
        """``path`` must end in ``.mcap``; ``chunk_size`` is the uncompressed
        chunk size in bytes at which a zstd-compressed chunk is written."""
        self._path = Path(path)
        self._partial = self._path.with_name(self._path.name + PARTIAL_SUFFIX)
        if self._path.suffix != ".mcap":
            raise RecordingInputError(
                f"recording path {self._path} is not allowed; its name must end in '.mcap'")
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
            raise RecordingInputError(
                f"chunk_size {chunk_size!r} is not allowed; use a positive number of bytes")
        initial = {name: _check_metadata(name, m) for name, m in (metadata or {}).items()}
        if RECORDING_METADATA_NAME in initial:
            raise RecordingInputError(
                f"metadata name {RECORDING_METADATA_NAME!r} is reserved for the recording status")
        if self._path.exists():
            raise RecorderError(f"{self._path} already exists; a run file is never overwritten")
        self._topics: dict[str, str] = {}  # topic -> schema name
        self._schema_texts: dict[str, str] = {}  # schema name -> text
        self._metadata_names = set(initial)
        self._failure: RecorderError | None = None
        self._finish_requested = False
        self._committed = False
        self._queue: queue.SimpleQueue[tuple] = queue.SimpleQueue()
        try:
            stream = open(self._partial, "wb")
        except OSError as exc:
            raise RecorderError(f"cannot create {self._partial}: {exc.strerror or exc}") from exc
        self._stream: BinaryIO = stream
        try:
            self._writer = Writer(stream, chunk_size=chunk_size,
                                  compression=CompressionType.ZSTD, enable_data_crcs=True)
            self._writer.start(profile=PROFILE, library=LIBRARY)
            for name, mapping in initial.items():
                self._writer.add_metadata(name, mapping)
        except Exception as exc:  # e.g. a full disk, or zstd support missing from mcap
            self._discard_partial()
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else repr(exc)
            raise RecorderError(f"cannot start {self._partial}: {reason}") from exc
        self._thread = threading.Thread(
            target=self._run_writer, name=f"mcap-recorder:{self._path.name}", daemon=True)
        self._thread.start()

    # -- public API ---------------------------------------------------------

    @property
    def path(self) -> Path:
        """The final run file (exists only once :meth:`finish` has succeeded)."""
        return self._path

    @property
    def partial_path(self) -> Path:
        """Where the unfinished recording is written (``<path>.partial``)."""
        return self._partial

    @property
    def finished(self) -> bool:
        """True once the file is complete and renamed to :attr:`path`."""
        return self._committed

    def add_channel(self, topic: str, type_name: str, schema_text: str,
                    qos: OfferedQos | Sequence[OfferedQos]) -> None:
        """Register ``topic`` (fully qualified, e.g. ``/sim/traffic``) of
        ``type_name`` (``pkg/msg/Type``) with its ros2msg ``schema_text``
        (see :func:`ros2msg_schema`) and the QoS its publishers offer. The
        channel (and its schema) goes into the file with its first message,
        so a topic on which nothing was published is not in the file."""
        self._check_open()
        if not isinstance(topic, str) or _TOPIC.fullmatch(topic) is None:
            raise RecordingInputError(
                f"topic {topic!r} is not allowed; use a fully qualified ROS name like '/sim/traffic'")
        if topic in self._topics:
            raise RecordingInputError(f"topic {topic} is already registered")
        if not isinstance(type_name, str) or TYPE_NAME.fullmatch(type_name) is None:
            raise RecordingInputError(
                f"type name {type_name!r} of {topic} is not allowed; use 'pkg/msg/Type'")
        if not isinstance(schema_text, str) or not schema_text.strip():
            raise RecordingInputError(
                f"schema text of {topic} ({type_name}) must be the non-empty ros2msg text")
        known = self._schema_texts.get(type_name)
        if known is not None and known != schema_text:
            raise RecordingInputError(
                f"schema text of {topic} differs from the one already registered for {type_name}")
        profiles = [qos] if isinstance(qos, OfferedQos) else list(qos)
        qos_yaml = offered_qos_profiles_yaml(profiles)
        self._schema_texts[type_name] = schema_text
        self._topics[topic] = type_name
        self._queue.put((_CHANNEL, topic, type_name, schema_text, qos_yaml))

    def write(self, topic: str, cdr_bytes: bytes, log_time_ns: int, publish_time_ns: int) -> None:
        """Queue one message: raw CDR with its 4-byte encapsulation header.

        ``log_time_ns`` is when it was recorded and ``publish_time_ns`` when
        it was published, both integer ns since the recording's epoch (pass
        simulation time to keep recordings deterministic). Messages get a
        0-based sequence number per channel.
        """
        if self._failure is not None or self._finish_requested:
            self._check_open()
        if topic not in self._topics:
            raise RecordingInputError(
                f"topic {topic!r} is not registered; registered: {sorted(self._topics)}")
        data = cdr_bytes if type(cdr_bytes) is bytes else self._as_bytes(topic, cdr_bytes)
        if len(data) < 4 or data[0] != 0 or data[1] not in _ENCAPSULATION_IDS:
            raise RecordingInputError(
                f"message on {topic} is not CDR with an encapsulation header "
                f"(got {data[:4].hex() or 'no bytes'}); pass the raw bytes of a raw subscription")
        log = _check_time("log_time_ns", log_time_ns, topic)
        pub = _check_time("publish_time_ns", publish_time_ns, topic)
        self._queue.put((_MESSAGE, topic, data, log, pub))

    def add_metadata(self, name: str, mapping: Mapping[str, str]) -> None:
        """Add one MCAP Metadata record (e.g. ``verdict``); names are unique per file."""
        self._check_open()
        checked = _check_metadata(name, mapping)
        if name == RECORDING_METADATA_NAME:
            raise RecordingInputError(
                f"metadata name {name!r} is reserved for the recording status; finish() writes it")
        if name in self._metadata_names:
            raise RecordingInputError(f"metadata {name!r} was already added to {self._path}")
        self._metadata_names.add(name)
        self._queue.put((_METADATA, name, checked))

    def finish(self, status: str = "completed", detail: str = "") -> Path:
        """Complete the file, rename it to :attr:`path` and return that path.

        ``status`` is one of :data:`RECORDING_STATUSES`; ``detail`` is free
        text (e.g. "SIGTERM"). Idempotent: later calls return the path and
        keep the first call's status. Raises :class:`RecorderError` if the
        recording failed; then no file is left at :attr:`path` or the
        partial path.
        """
        if status not in RECORDING_STATUSES:
            raise RecordingInputError(
                f"recording status {status!r} is not allowed; use one of {', '.join(RECORDING_STATUSES)}")
        if not isinstance(detail, str):
            raise RecordingInputError(f"recording detail {detail!r} must be a str")
        if self._committed:
            return self._path
        if self._failure is not None:
            raise self._failure
        if not self._finish_requested:
            # put before setting the flag: a signal handler that interrupts
            # us in between then queues a second (ignored) finish instead of
            # waiting for one that was never queued.
            self._queue.put((_FINISH, status, detail))
            self._finish_requested = True
        self._thread.join()
        if self._failure is not None:
            raise self._failure
        return self._path

    def __enter__(self) -> McapRunRecorder:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc is None:
            self.finish("completed")
        elif self._failure is not None:
            return  # the partial file is already gone; let the exception speak
        elif isinstance(exc, KeyboardInterrupt):
            self.finish("aborted", "KeyboardInterrupt")
        else:
            self.finish("failed", f"{type(exc).__name__}: {exc}")

    # -- internals ----------------------------------------------------------

    def _check_open(self) -> None:
        if self._failure is not None:
            raise self._failure
        if self._finish_requested:
            raise RecorderError(f"recording {self._path} is finished; nothing more can be added")

    @staticmethod
    def _as_bytes(topic: str, data: object) -> bytes:
        if isinstance(data, (bytearray, memoryview)):
            return bytes(data)  # a copy: the caller may reuse its buffer
        raise RecordingInputError(
            f"message on {topic} must be bytes, bytearray or memoryview, got {type(data).__name__}")

    def _run_writer(self) -> None:
        """Writer thread: the only code that touches the MCAP writer after start."""
        writer = self._writer
        channels: dict[str, tuple] = {}  # topic -> (type name, schema text, QoS YAML)
        channel_ids: dict[str, int] = {}
        sequences: dict[int, int] = {}
        schema_ids: dict[str, int] = {}
        try:
            while True:
                command = self._queue.get()
                kind = command[0]
                if kind == _MESSAGE:
                    _, topic, data, log, pub = command
                    if topic not in channel_ids:
                        # Written at its first message: a file holds no channel without
                        # messages (e.g. odometry, which the simulator publishes on request).
                        type_name, text, qos_yaml = channels[topic]
                        if type_name not in schema_ids:
                            schema_ids[type_name] = writer.register_schema(
                                type_name, SCHEMA_ENCODING, text.encode("utf-8"))
                        channel_ids[topic] = writer.register_channel(
                            topic, MESSAGE_ENCODING, schema_ids[type_name],
                            {"offered_qos_profiles": qos_yaml})
                    cid = channel_ids[topic]
                    seq = sequences.get(cid, 0)
                    sequences[cid] = seq + 1
                    writer.add_message(cid, log, data, pub, seq)
                elif kind == _CHANNEL:
                    _, topic, *registration = command
                    channels[topic] = tuple(registration)
                elif kind == _METADATA:
                    writer.add_metadata(command[1], command[2])
                else:
                    _, status, detail = command
                    writer.add_metadata(RECORDING_METADATA_NAME, {"status": status, "detail": detail})
                    writer.finish()
                    self._stream.flush()
                    os.fsync(self._stream.fileno())
                    self._stream.close()
                    # Renaming here, not in finish(), so that the file is
                    # published even if the caller is interrupted while waiting.
                    os.replace(self._partial, self._path)
                    self._committed = True
                    fsync_directory(self._path.parent)
                    return
        except Exception as exc:  # any failure must end as RecorderError, never a valid-looking file
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else repr(exc)
            failure = RecorderError(f"recording {self._path} failed: {reason}")
            failure.__cause__ = exc
            # delete first: once the failure is visible, no partial file may remain
            self._discard_partial()
            self._failure = failure

    def _discard_partial(self) -> None:
        try:
            self._stream.close()
        except OSError:
            pass  # closing flushes; on a full disk that fails again, and the file goes anyway
        try:
            self._partial.unlink()
        except FileNotFoundError:
            pass
