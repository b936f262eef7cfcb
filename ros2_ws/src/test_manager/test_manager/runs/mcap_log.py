"""Reading a run's MCAP file back: channels, metadata, decoded and raw messages.

Messages are decoded with mcap-ros2-support from the schema embedded in the
file (pure Python, no ROS installation needed). Every problem with the file
(not MCAP, truncated, unfinished, corrupted, undecodable) raises
:class:`McapLogError` naming the file and what is wrong, never an exception
from deep inside the mcap package.

Opening checks the structure (magic at both ends, footer, summary and its
CRC, statistics); iterating checks each chunk's CRC as it is read;
:meth:`RunLog.verify` reads the whole file once and also checks the data
section CRC.
"""
from __future__ import annotations

import struct
import zlib
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, BinaryIO

from mcap.reader import SeekingReader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory

from .recorder import MESSAGE_ENCODING, PROFILE, RECORDING_METADATA_NAME, SCHEMA_ENCODING

MAGIC = b"\x89MCAP0\r\n"
_FOOTER_OPCODE = 0x02
# opcode (1) + record length (8) + summary_start (8) + summary_offset_start (8) + summary_crc (4)
_FOOTER_SIZE = 29
_FOOTER = struct.Struct("<BQQQI")


class McapLogError(Exception):
    """A run file cannot be read: not MCAP, truncated, unfinished, corrupted or undecodable."""


@dataclass(frozen=True)
class ChannelInfo:
    """One recorded topic.

    ``type_name`` is the schema name (``pkg/msg/Type``), ``schema_text`` the
    embedded ros2msg text, ``offered_qos_profiles`` the rosbag2 QoS YAML
    string ("" if absent) and ``message_count`` the number of messages.
    """

    topic: str
    type_name: str
    message_encoding: str
    schema_encoding: str
    schema_text: str
    offered_qos_profiles: str
    message_count: int
    metadata: Mapping[str, str]


@dataclass(frozen=True)
class RawMessage:
    """One message as stored: CDR bytes with encapsulation header, times in ns."""

    topic: str
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes


@contextmanager
def _reading(path: Path, what: str) -> Iterator[None]:
    """Turn any failure of the mcap package into a McapLogError naming the file."""
    try:
        yield
    except McapLogError:
        raise
    except Exception as exc:  # corrupt input makes mcap fail in many ways (struct, zstd, CRC...)
        raise McapLogError(f"{path}: {what}: {type(exc).__name__}: {exc}") from None


def _check_ends(path: Path, f: BinaryIO) -> int:
    """Magic at both ends and a footer record; returns the footer's summary_start."""
    size = f.seek(0, 2)
    if size < 2 * len(MAGIC) + _FOOTER_SIZE:
        raise McapLogError(f"{path}: {size} bytes is too short to be an MCAP file")
    f.seek(0)
    if f.read(len(MAGIC)) != MAGIC:
        raise McapLogError(f"{path}: not an MCAP file (no MCAP magic at the start)")
    f.seek(size - len(MAGIC))
    if f.read(len(MAGIC)) != MAGIC:
        raise McapLogError(
            f"{path}: no MCAP magic at the end; the file is truncated or its recording was "
            "never finished")
    footer_start = size - len(MAGIC) - _FOOTER_SIZE
    f.seek(footer_start)
    opcode, length, summary_start, _offsets, summary_crc = _FOOTER.unpack(f.read(_FOOTER_SIZE))
    if opcode != _FOOTER_OPCODE or length != _FOOTER_SIZE - 9:
        raise McapLogError(f"{path}: no footer record before the end magic; the file is corrupted")
    if summary_start == 0:
        raise McapLogError(
            f"{path}: the file has no summary section (channels, statistics, indexes); "
            "its writer never finished it")
    if not len(MAGIC) < summary_start < footer_start:
        raise McapLogError(f"{path}: the footer points outside the file; the file is corrupted")
    if summary_crc != 0:
        # The CRC covers the summary section and the footer up to the CRC field.
        f.seek(summary_start)
        covered = f.read(footer_start + _FOOTER_SIZE - 4 - summary_start)
        if zlib.crc32(covered) != summary_crc:
            raise McapLogError(f"{path}: summary section CRC mismatch; the file is corrupted")
    return summary_start


class RunLog:
    """A finished run file, opened with :func:`open_run`.

    The summary (channels, metadata, statistics) is read once; every
    iteration opens the file anew, so a RunLog holds no open file.
    """

    def __init__(self, path: Path, profile: str, library: str,
                 channels: Mapping[str, ChannelInfo],
                 metadata: Mapping[str, Mapping[str, str]],
                 message_count: int, start_time_ns: int, end_time_ns: int) -> None:
        self.path = path
        self.profile = profile
        self.library = library
        self.channels = MappingProxyType(dict(channels))
        self.metadata = MappingProxyType({k: MappingProxyType(dict(v)) for k, v in metadata.items()})
        self.message_count = message_count
        self.start_time_ns = start_time_ns
        self.end_time_ns = end_time_ns

    @property
    def recording_status(self) -> str | None:
        """``completed``, ``aborted`` or ``failed`` as the recorder stated it;
        None for a file without the recorder's status record."""
        record = self.metadata.get(RECORDING_METADATA_NAME)
        return None if record is None else record.get("status")

    def raw_messages(self, topics: Iterable[str] | None = None) -> Iterator[RawMessage]:
        """Every message (of ``topics``, or all) in log-time order, undecoded."""
        for channel, _schema, message in self._records(topics):
            yield RawMessage(channel.topic, message.log_time, message.publish_time,
                             message.sequence, message.data)

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, int, Any]]:
        """``(topic, log_time_ns, decoded_message)`` in log-time order.

        Decoded messages are mcap-ros2-support objects with the .msg field
        names as attributes.
        """
        factory = DecoderFactory()
        decoders: dict[int, Callable[[bytes], Any]] = {}
        for channel, schema, message in self._records(topics):
            where = f"message on {channel.topic} at log time {message.log_time} ns"
            with _reading(self.path, f"cannot decode {where}"):
                decoder = decoders.get(channel.id)
                if decoder is None:
                    decoder = factory.decoder_for(channel.message_encoding, schema)
                    if decoder is None:
                        raise McapLogError(
                            f"{self.path}: no decoder for {where}: message encoding "
                            f"{channel.message_encoding!r}, schema encoding "
                            f"{schema.encoding if schema else None!r}")
                    decoders[channel.id] = decoder
                decoded = decoder(message.data)
            yield channel.topic, message.log_time, decoded

    def verify(self) -> None:
        """Read every record once, checking chunk and data-section CRCs."""
        with _reading(self.path, "integrity check failed"), open(self.path, "rb") as f:
            for _record in StreamReader(f, validate_crcs=True).records:
                pass

    def _records(self, topics: Iterable[str] | None) -> Iterator[tuple[Channel, Schema | None, Message]]:
        selected = None if topics is None else self._check_topics(topics)
        with _reading(self.path, "cannot read messages"), open(self.path, "rb") as f:
            reader = SeekingReader(f, validate_crcs=True)
            yield from ((c, s, m) for s, c, m in reader.iter_messages(selected, log_time_order=True))

    def _check_topics(self, topics: Iterable[str]) -> list[str]:
        selected = [topics] if isinstance(topics, str) else list(topics)
        unknown = [t for t in selected if t not in self.channels]
        if unknown:
            raise McapLogError(
                f"{self.path}: no channel for topic(s) {unknown}; recorded: {sorted(self.channels)}")
        return selected


def open_run(path: str | Path) -> RunLog:
    """Open a run file and read its summary; see the module doc for the checks made."""
    p = Path(path)
    try:
        f = open(p, "rb")
    except OSError as exc:
        raise McapLogError(f"{p}: cannot open: {exc.strerror or exc}") from None
    with f, _reading(p, "cannot read the summary"):
        _check_ends(p, f)
        f.seek(0)  # the reader checks the start magic where the stream is
        reader = SeekingReader(f, validate_crcs=True)
        header = reader.get_header()
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            raise McapLogError(f"{p}: the summary section has no statistics record")
        if header.profile != PROFILE:
            raise McapLogError(f"{p}: MCAP profile {header.profile!r}; a run file has {PROFILE!r}")
        metadata: dict[str, dict[str, str]] = {}
        for record in reader.iter_metadata():
            if record.name in metadata:
                raise McapLogError(f"{p}: metadata {record.name!r} appears more than once")
            metadata[record.name] = dict(record.metadata)
        stats = summary.statistics
        channels = {}
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            if schema is None:
                raise McapLogError(f"{p}: channel {channel.topic} has no schema record")
            if (channel.message_encoding, schema.encoding) != (MESSAGE_ENCODING, SCHEMA_ENCODING):
                raise McapLogError(
                    f"{p}: channel {channel.topic} has message encoding "
                    f"{channel.message_encoding!r} and schema encoding {schema.encoding!r}; "
                    f"a run file has {MESSAGE_ENCODING!r} and {SCHEMA_ENCODING!r}")
            if channel.topic in channels:
                raise McapLogError(f"{p}: topic {channel.topic} has more than one channel")
            channels[channel.topic] = ChannelInfo(
                topic=channel.topic, type_name=schema.name,
                message_encoding=channel.message_encoding, schema_encoding=schema.encoding,
                schema_text=schema.data.decode("utf-8"),
                offered_qos_profiles=channel.metadata.get("offered_qos_profiles", ""),
                message_count=stats.channel_message_counts.get(channel.id, 0),
                metadata=MappingProxyType(dict(channel.metadata)))
        return RunLog(p, header.profile, header.library, channels, metadata,
                      stats.message_count, stats.message_start_time, stats.message_end_time)
