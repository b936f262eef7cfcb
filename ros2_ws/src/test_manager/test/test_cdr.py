"""The run id read from raw CDR (runs/cdr.py) equals the one rclpy decodes, for every
message type of the bench that leads with header and run_id, and every padding of ``frame_id``; where the bytes
are not plain CDR of such a message, it declines (None) instead of guessing. So does a
truth batch's sample count."""
import struct

import autosim_msgs.msg as msgs
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from builtin_interfaces.msg import Time

from test_manager.runs.cdr import batch_samples_of, leads_with_run_id, run_id_of

TAGGED = [getattr(msgs, name) for name in dir(msgs)
          if isinstance(getattr(msgs, name), type)
          and "run_id" in getattr(msgs, name).get_fields_and_field_types()]


LEADING = [t for t in TAGGED if leads_with_run_id(t.get_fields_and_field_types())]


def test_the_per_sample_messages_lead_with_header_and_run_id():
    names = {t.__name__ for t in LEADING}
    assert {"TrafficState", "PerceivedTraffic", "TruthBatch", "RobustnessBatch", "Route",
            "CourseSpeedSetpoint", "RunVerdict"} <= names
    assert "RunEvent" not in names  # header, event, run_id: decoded (the manager handles it)
    assert not leads_with_run_id(msgs.VesselState.get_fields_and_field_types())


@pytest.mark.parametrize("msg_type", LEADING, ids=lambda t: t.__name__)
@pytest.mark.parametrize("frame_id", ["", "n", "ne", "ned", "map_", "world"])
@pytest.mark.parametrize("run_id", ["", "case1-000012-3f2a", "ünïcode-run"])
def test_run_id_equals_rclpys_decode(msg_type, frame_id, run_id):
    msg = msg_type(run_id=run_id)
    msg.header.frame_id = frame_id
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 500_000_000
    data = serialize_message(msg)
    assert run_id_of(data) == deserialize_message(data, msg_type).run_id == run_id


def plain_cdr(run_id: bytes, frame_id: bytes = b"ned\0", big_endian: bool = False,
              run_length: int | None = None) -> bytes:
    """A Header + run_id prefix built by hand (lengths include the NUL)."""
    order = ">" if big_endian else "<"
    body = struct.pack(order + "iII", 1, 2, len(frame_id)) + frame_id
    body += b"\0" * (-len(body) % 4)
    body += struct.pack(order + "I", len(run_id) if run_length is None else run_length) + run_id
    return (b"\x00\x00" if big_endian else b"\x00\x01") + b"\x00\x00" + body


def test_big_endian_plain_cdr_is_read():
    assert run_id_of(plain_cdr(b"run-7\0", big_endian=True)) == "run-7"
    assert run_id_of(plain_cdr(b"run-7\0")) == "run-7"


@pytest.mark.parametrize("data", [
    b"",
    plain_cdr(b"run-7\0")[:10],                      # cut inside the header
    plain_cdr(b"run-7\0", run_length=60),            # run_id runs past the data
    plain_cdr(b"run-7\0", run_length=0),             # no terminating NUL at all
    plain_cdr(b"run-7x"),                            # last byte is not NUL
    plain_cdr(b"run\0-7\0"),                         # embedded NUL
    plain_cdr(b"run-\xff\0"),                        # not UTF-8
    plain_cdr(b"run-7\0", frame_id=b"ned"),          # frame_id without NUL
    b"\x00\x07\x00\x00" + plain_cdr(b"run-7\0")[4:],  # XCDR2: not this reader's
    b"\x00\x03\x00\x00" + plain_cdr(b"run-7\0")[4:],  # parameter list CDR
], ids=["empty", "cut", "overrun", "zero-length", "no-nul", "embedded-nul", "not-utf8",
        "frame-no-nul", "xcdr2", "pl-cdr"])
def test_anything_else_is_left_to_a_full_decode(data):
    assert run_id_of(data) is None


@pytest.mark.parametrize("run_id", ["", "r", "case1-0001", "ünïcode-run"])
@pytest.mark.parametrize("samples", [0, 1, 2, 20])
def test_a_batchs_sample_count_equals_rclpys_decode(run_id, samples):
    stamps = [Time(sec=k) for k in range(samples)]
    for msg in (msgs.TruthBatch(run_id=run_id, first_sample_index=7, stamps=stamps,
                                vessel_ids=["ownship"], states=[0.5] * (5 * samples)),
                msgs.RobustnessBatch(run_id=run_id, first_sample_index=7, stamps=stamps,
                                     requirement_names=["safety"], robustness=[0.1] * samples)):
        msg.header.frame_id = "ned"
        data = serialize_message(msg)
        assert batch_samples_of(data) == len(deserialize_message(data, type(msg)).stamps)


def test_a_batch_whose_stamps_run_past_the_data_is_left_to_a_full_decode():
    prefix = plain_cdr(b"run-7\0")
    prefix += b"\0" * (-(len(prefix) - 4) % 4)
    assert batch_samples_of(prefix + struct.pack("<II", 3, 2) + b"\0" * 16) == 2
    assert batch_samples_of(prefix + struct.pack("<II", 3, 2) + b"\0" * 15) is None
    assert batch_samples_of(prefix + struct.pack("<I", 3)) is None
