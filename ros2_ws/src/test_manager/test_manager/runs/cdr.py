"""A message's run id, and a truth batch's sample count, read from raw CDR bytes without decoding the message.

The recorder keeps a message that names its run (``run_id``) out of any
other run's file, so it must know the run id of every such message it
records: several per decision (``sim/traffic``, ``sim/truth``,
``monitor/robustness``). Decoding the whole message into Python objects for
that one string cost the test manager ≈ 0.2 ms of CPU per lock-step
decision (docs/RESULTS.md, "Speed of a run over DDS"); reading the string
where CDR puts it costs microseconds. For the same reason the number of
samples in a ``TruthBatch`` or ``RobustnessBatch`` (the length of its
``stamps``, which follows ``uint32 first_sample_index``) is read in place
(:func:`batch_samples_of`): the recorder counts every sample of a run.

The per-sample messages of the bench (and its routes, setpoints and
verdicts) start with ``std_msgs/Header header`` followed by ``string
run_id`` (:func:`leads_with_run_id`; not ``RunEvent``). In plain CDR
(XCDR1, what rmw_fastrtps writes) such a message is: the 4-byte
encapsulation header (``00 01`` little endian, ``00 00`` big endian, then
two option bytes), then, aligned relative to the end of the encapsulation
header, ``int32 sec``, ``uint32 nanosec``, ``uint32`` length and bytes of
``frame_id`` (its terminating NUL included), padding to 4, and the length
and bytes of ``run_id`` (NUL included).

:func:`run_id_of` only answers where it is certain to give the string a full
decode would give; for anything else (another encapsulation, a length that
runs past the data, no NUL terminator, an embedded NUL, bytes that are not
UTF-8) it returns None and the caller decodes the message, exactly as
before this shortcut existed. No rclpy here: the node passes field lists and
bytes.
"""
from __future__ import annotations

import struct
from collections.abc import Mapping

# The fields a message must begin with for :func:`run_id_of` to apply, in order.
RUN_ID_LEAD = (("header", "std_msgs/Header"), ("run_id", "string"))
# Encapsulation identifiers of plain CDR (XCDR1), by their second byte.
_PLAIN_CDR = {0x00: ">I", 0x01: "<I"}  # CDR_BE, CDR_LE
_ENCAPSULATION = 4
_STAMP = 8  # int32 sec + uint32 nanosec


def leads_with_run_id(fields: Mapping[str, str]) -> bool:
    """True if a message type's fields (``get_fields_and_field_types()``, in
    declaration order) begin with ``header`` and ``run_id`` (:data:`RUN_ID_LEAD`)."""
    return tuple(fields.items())[:len(RUN_ID_LEAD)] == RUN_ID_LEAD


def run_id_of(data: bytes | memoryview) -> str | None:
    """The ``run_id`` of a serialized message whose fields lead with
    :data:`RUN_ID_LEAD`, or None where only a full decode can tell."""
    found = _run_id_and_end(data)
    return None if found is None else found[0]


def batch_samples_of(data: bytes | memoryview) -> int | None:
    """The number of samples of a serialized ``autosim_msgs/TruthBatch`` or
    ``RobustnessBatch`` (both lead with ``header``, ``run_id``, ``uint32
    first_sample_index`` and ``builtin_interfaces/Time[] stamps``: the length of
    the stamps), or None where only a full decode can tell."""
    found = _run_id_and_end(data)
    if found is None:
        return None
    offset = found[1]
    offset += -(offset - _ENCAPSULATION) % 4
    if offset + 8 > len(data):
        return None
    (count,) = struct.unpack_from(_PLAIN_CDR[data[1]], data, offset + 4)
    if offset + 8 + 8 * count > len(data):  # each stamp is 8 bytes: not a TruthBatch
        return None
    return count


def _run_id_and_end(data: bytes | memoryview) -> tuple[str, int] | None:
    """The run id of a message that leads with :data:`RUN_ID_LEAD` and the offset
    after it, or None where only a full decode can tell."""
    if len(data) < _ENCAPSULATION + _STAMP + 4 or data[0] != 0x00:
        return None
    length_format = _PLAIN_CDR.get(data[1])
    if length_format is None:
        return None
    offset = _ENCAPSULATION + _STAMP
    frame_id, offset = _string_bytes(data, offset, length_format)
    if frame_id is None:
        return None
    offset += -(offset - _ENCAPSULATION) % 4  # the next uint32 is 4-aligned
    run_id, end = _string_bytes(data, offset, length_format)
    if run_id is None:
        return None
    try:
        return run_id.decode("utf-8"), end
    except UnicodeDecodeError:
        return None


def _string_bytes(data: bytes | memoryview, offset: int, length_format: str
                  ) -> tuple[bytes | None, int]:
    """A CDR string at ``offset``: its bytes without the NUL and the offset after
    it; None if it does not fit in ``data`` or is not one NUL-terminated string."""
    if offset + 4 > len(data):
        return None, offset
    (length,) = struct.unpack_from(length_format, data, offset)
    start, end = offset + 4, offset + 4 + length
    if length == 0 or end > len(data):
        return None, offset
    text = bytes(data[start:end - 1])
    if data[end - 1] != 0 or b"\0" in text:
        return None, offset
    return text, end
