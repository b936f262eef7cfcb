"""Tests of the MCAP run recorder (writer) and mcap_log (reader).

Files are checked with two independent readers besides our own: rosbags
(``AnyReader`` on the bare .mcap, types built from the embedded schemas only)
and the ``mcap`` reader with mcap-ros2-support's decoder. Messages are real
CDR from ``rclpy.serialization.serialize_message``.
"""
from __future__ import annotations

import array
import errno
import io
import json
import os
import random
import signal
import struct
import subprocess
import sys
import textwrap
from dataclasses import asdict
from pathlib import Path

import pytest
import yaml
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
from mcap.writer import IndexType, Writer
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.highlevel import AnyReader
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from full_disk import can_mount_tmpfs, tmpfs_command

from test_manager.runs import recorder as recorder_module
from test_manager.runs.mcap_log import McapLogError, open_run
from test_manager.runs.msg_schema import (
    MessageTypeNotFoundError,
    SchemaError,
    ament_share_dirs,
    ros2msg_schema,
)
from test_manager.runs.qos_profiles import OfferedQos, QosError, offered_qos_profiles_yaml
from test_manager.runs.recorder import (
    RECORDING_METADATA_NAME,
    McapRunRecorder,
    RecorderError,
    RecordingInputError,
)

# The ros-jazzy wheels install their .msg files under <venv>/share.
SHARE = Path(sys.prefix) / "share"
WS = Path(__file__).resolve().parents[3]
AUTOSIM_MSGS_SRC = WS / "src"  # src/autosim_msgs/msg/*.msg has the share layout
TEST_MANAGER_SRC = Path(__file__).resolve().parents[1]
D = "=" * 80

RELIABLE_KEEP_ALL = OfferedQos("reliable", "volatile", "keep_all", 0)
CLOCK_QOS = OfferedQos("best_effort", "volatile", "keep_last", 1)
LATCHED = OfferedQos("reliable", "transient_local", "keep_last", 1)


def _child_env() -> dict[str, str]:
    """Environment for a child Python that imports test_manager.runs."""
    return dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(TEST_MANAGER_SRC), os.environ.get("PYTHONPATH", "")]))


def test_share_dir_has_standard_messages():
    assert (SHARE / "std_msgs" / "msg" / "Header.msg").is_file(), SHARE


# --------------------------------------------------------------------------
# ros2msg schema text
# --------------------------------------------------------------------------

OUTER = """\
# Outer: the line below is a comment, not a field of type Fake/Type
#   Fake/Type commented_out
uint8 MODE_A = 1   # a constant
uint8 MODE_B=2
string NAME = "a # not a comment start for the type"

Header header            # bare Header means std_msgs/Header
Inner[] inners           # package-relative, unbounded array
pkg_b/Leaf[<=3] leaves   # bounded array of another package
pkg_b/msg/Leaf single    # long form of the same type
string<=10 label
wstring<=4[2] wlabels
int32[4] fixed
"""
INNER = "pkg_b/Leaf leaf\nfloat64 x\n"
LEAF = "# leaf\nfloat64 value 1.5\n"
HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
TIME = "int32 sec\nuint32 nanosec\n"


def _write_msg(share: Path, pkg: str, name: str, text: str) -> None:
    path = share / pkg / "msg" / f"{name}.msg"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")


@pytest.fixture
def fake_shares(tmp_path):
    """Two share dirs: the project's packages and a fake 'system' one."""
    project, system = tmp_path / "project" / "share", tmp_path / "system" / "share"
    _write_msg(project, "pkg_a", "Outer", OUTER)
    _write_msg(project, "pkg_a", "Inner", INNER)
    _write_msg(project, "pkg_b", "Leaf", LEAF)
    _write_msg(system, "std_msgs", "Header", HEADER)
    _write_msg(system, "builtin_interfaces", "Time", TIME)
    return [project, system]


def test_schema_layout_matches_rosbag2(fake_shares):
    # rosbag2: root text; then per dependency (sorted names, depth first,
    # each once) "\n" + 80 '=' + "\nMSG: pkg/Type\n" + text.
    expected = (
        OUTER
        + f"\n{D}\nMSG: pkg_a/Inner\n" + INNER
        + f"\n{D}\nMSG: pkg_b/Leaf\n" + LEAF
        + f"\n{D}\nMSG: std_msgs/Header\n" + HEADER
        + f"\n{D}\nMSG: builtin_interfaces/Time\n" + TIME
    )
    assert ros2msg_schema("pkg_a/msg/Outer", fake_shares) == expected
    assert ros2msg_schema("pkg_a/Outer", fake_shares) == expected


def test_schema_of_real_header_includes_time():
    header = (SHARE / "std_msgs" / "msg" / "Header.msg").read_text()
    time = (SHARE / "builtin_interfaces" / "msg" / "Time.msg").read_text()
    assert ros2msg_schema("std_msgs/msg/Header", [SHARE]) == (
        header + f"\n{D}\nMSG: builtin_interfaces/Time\n" + time)


def test_schema_without_dependencies_is_the_file(fake_shares):
    assert ros2msg_schema("pkg_b/msg/Leaf", fake_shares) == LEAF


def test_first_share_dir_wins(fake_shares, tmp_path):
    shadow = tmp_path / "shadow" / "share"
    _write_msg(shadow, "pkg_b", "Leaf", "float32 other\n")
    assert ros2msg_schema("pkg_b/Leaf", [shadow, *fake_shares]) == "float32 other\n"
    assert ros2msg_schema("pkg_b/Leaf", [*fake_shares, shadow]) == LEAF


def test_missing_nested_type_names_type_and_directories(fake_shares):
    (fake_shares[1] / "builtin_interfaces" / "msg" / "Time.msg").unlink()
    with pytest.raises(MessageTypeNotFoundError) as info:
        ros2msg_schema("pkg_a/msg/Outer", fake_shares)
    message = str(info.value)
    assert "'builtin_interfaces/Time'" in message
    assert "std_msgs/Header" in message  # who needed it
    for share in fake_shares:
        assert str(share / "builtin_interfaces" / "msg" / "Time.msg") in message


def test_missing_root_type(fake_shares):
    with pytest.raises(MessageTypeNotFoundError, match="pkg_a/Nope"):
        ros2msg_schema("pkg_a/msg/Nope", fake_shares)


@pytest.mark.parametrize("name", ["Outer", "pkg_a/srv/Outer", "pkg_a/msg/Outer/x", "1pkg/Outer", "", 3])
def test_invalid_root_type_name(fake_shares, name):
    with pytest.raises(SchemaError, match="not allowed"):
        ros2msg_schema(name, fake_shares)


def test_invalid_field_type_names_file_and_line(fake_shares):
    _write_msg(fake_shares[0], "pkg_a", "Bad", "float64 ok\npkg_a/srv/Thing thing\n")
    with pytest.raises(SchemaError, match=r"Bad\.msg:2: field type 'pkg_a/srv/Thing'"):
        ros2msg_schema("pkg_a/Bad", fake_shares)


def test_recursive_type_is_rejected(fake_shares):
    _write_msg(fake_shares[0], "pkg_a", "Loop", "Knot knot\n")
    _write_msg(fake_shares[0], "pkg_a", "Knot", "Loop loop\n")
    with pytest.raises(SchemaError, match="pkg_a/Loop -> pkg_a/Knot -> pkg_a/Loop"):
        ros2msg_schema("pkg_a/Loop", fake_shares)


def test_no_share_dirs():
    with pytest.raises(SchemaError, match="no share directories"):
        ros2msg_schema("std_msgs/String", [])


def test_ament_share_dirs():
    env = {"AMENT_PREFIX_PATH": os.pathsep.join(["/opt/a", "", "/opt/b"])}
    assert ament_share_dirs(env) == [Path("/opt/a/share"), Path("/opt/b/share")]
    with pytest.raises(SchemaError, match="AMENT_PREFIX_PATH"):
        ament_share_dirs({})
    with pytest.raises(SchemaError, match="AMENT_PREFIX_PATH"):
        ament_share_dirs({"AMENT_PREFIX_PATH": ""})


# --------------------------------------------------------------------------
# offered_qos_profiles
# --------------------------------------------------------------------------

def test_qos_yaml_is_rosbag2_jazzy_format():
    qos = OfferedQos("reliable", "transient_local", "keep_last", 7, deadline_ns=1_500_000_000,
                     lifespan_ns=42, liveliness="manual_by_topic",
                     avoid_ros_namespace_conventions=True)
    assert offered_qos_profiles_yaml([qos, RELIABLE_KEEP_ALL]) == textwrap.dedent("""\
        - history: keep_last
          depth: 7
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 1
            nsec: 500000000
          lifespan:
            sec: 0
            nsec: 42
          liveliness: manual_by_topic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: true
        - history: keep_all
          depth: 0
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false""")


def test_qos_yaml_parses_with_rosbags():
    (parsed,) = parse_qos(offered_qos_profiles_yaml([CLOCK_QOS]))
    assert (parsed.history.name, parsed.depth, parsed.reliability.name, parsed.durability.name,
            parsed.liveliness.name) == ("KEEP_LAST", 1, "BEST_EFFORT", "VOLATILE", "AUTOMATIC")
    assert (parsed.deadline.sec, parsed.deadline.nsec) == (9223372036, 854775807)


@pytest.mark.parametrize("kwargs, item", [
    (dict(reliability="sometimes"), "reliability"),
    (dict(durability="transient"), "durability"),
    (dict(history="keep_some"), "history"),
    (dict(liveliness="manual_by_node"), "liveliness"),
    (dict(depth=0), "depth"),
    (dict(depth=-1, history="keep_all"), "depth"),
    (dict(depth=2.0), "depth"),
    (dict(depth=True), "depth"),
    (dict(deadline_ns=0), "deadline_ns"),
    (dict(lifespan_ns=1.5), "lifespan_ns"),
    (dict(liveliness_lease_duration_ns=2**63), "liveliness_lease_duration_ns"),
    (dict(avoid_ros_namespace_conventions=1), "avoid_ros_namespace_conventions"),
])
def test_bad_qos_is_rejected_by_name(kwargs, item):
    base = dict(reliability="reliable", durability="volatile", history="keep_last", depth=10)
    with pytest.raises(QosError, match=item):
        OfferedQos(**{**base, **kwargs})


def test_empty_qos_list_is_rejected():
    with pytest.raises(QosError, match="non-empty"):
        offered_qos_profiles_yaml([])


# --------------------------------------------------------------------------
# A recording with several topics, read back three ways
# --------------------------------------------------------------------------

def _pose(i: int) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp = Time(sec=i, nanosec=250_000_000)
    msg.header.frame_id = "ned"
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = 10.0 * i, -3.25, 0.5
    msg.pose.orientation.z, msg.pose.orientation.w = 0.6, 0.8
    return msg


def _messages():
    """(topic, type, message, log_time_ns) in log-time order."""
    out = []
    for i in range(6):
        t = i * 100_000_000
        out.append(("/clock", "rosgraph_msgs/msg/Clock", Clock(clock=Time(sec=0, nanosec=t)), t))
        out.append(("/ownship/pose", "geometry_msgs/msg/PoseStamped", _pose(i), t + 1))
        if i % 2 == 0:
            out.append(("/chatter", "std_msgs/msg/String", String(data=f"step {i} ünïcödé ⚓"), t + 2))
    return out


TOPICS = {
    "/clock": ("rosgraph_msgs/msg/Clock", CLOCK_QOS),
    "/ownship/pose": ("geometry_msgs/msg/PoseStamped", RELIABLE_KEEP_ALL),
    "/chatter": ("std_msgs/msg/String", [LATCHED, RELIABLE_KEEP_ALL]),
}
RUN_METADATA = {"run": {"run_id": "run-0007", "case": "case1", "theta_deg": "45.0"}}
VERDICT = {"requirement": "R1", "robustness": "-0.125", "status": "valid"}


def _record(path: Path) -> Path:
    with McapRunRecorder(path, metadata=RUN_METADATA) as rec:
        for topic, (type_name, qos) in TOPICS.items():
            rec.add_channel(topic, type_name, ros2msg_schema(type_name, [SHARE]), qos)
        for topic, _type, msg, t in _messages():
            rec.write(topic, serialize_message(msg), t, t + 7)
        rec.add_metadata("verdict", VERDICT)
    return path


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    return _record(tmp_path_factory.mktemp("rec") / "run.mcap")


def _assert_same(original, decoded, where="msg"):
    """Field-by-field equality of an rclpy message and a decoded object."""
    for name in original.get_fields_and_field_types():
        a, b = getattr(original, name), getattr(decoded, name)
        if hasattr(a, "get_fields_and_field_types"):
            _assert_same(a, b, f"{where}.{name}")
        elif isinstance(a, (list, tuple)) and a and hasattr(a[0], "get_fields_and_field_types"):
            assert len(a) == len(b), f"{where}.{name}"
            for k, (x, y) in enumerate(zip(a, b)):
                _assert_same(x, y, f"{where}.{name}[{k}]")
        elif isinstance(a, (list, tuple, array.array)):
            assert list(a) == list(b), f"{where}.{name}"
        else:
            assert a == b, f"{where}.{name}: {a!r} != {b!r}"


def test_mcap_reader_decodes_every_message(recording):
    expected = _messages()
    with open(recording, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header, summary = reader.get_header(), reader.get_summary()
        assert header.profile == "ros2"
        got = list(reader.iter_decoded_messages(log_time_order=True))
    assert len(got) == len(expected)
    sequences: dict[str, int] = {}
    for (topic, type_name, msg, t), (schema, channel, record, decoded) in zip(expected, got):
        assert (channel.topic, record.log_time, record.publish_time) == (topic, t, t + 7)
        assert channel.message_encoding == "cdr"
        assert (schema.name, schema.encoding) == (type_name, "ros2msg")
        assert schema.data.decode() == ros2msg_schema(type_name, [SHARE])
        assert record.data == serialize_message(msg)  # raw CDR kept byte for byte
        assert record.sequence == sequences.get(topic, 0)
        sequences[topic] = record.sequence + 1
        _assert_same(msg, decoded)
    assert summary.statistics.message_count == len(expected)


def test_rosbags_reads_bare_mcap_from_embedded_schemas(recording):
    expected = _messages()
    with AnyReader([recording]) as reader:  # empty default typestore: schemas must be complete
        connections = {c.topic: c for c in reader.connections}
        assert set(connections) == set(TOPICS)
        for topic, (type_name, qos) in TOPICS.items():
            conn = connections[topic]
            assert conn.msgtype == type_name
            assert conn.msgdef.data == ros2msg_schema(type_name, [SHARE])
            profiles = [qos] if isinstance(qos, OfferedQos) else qos
            assert [(q.reliability.name.lower(), q.durability.name.lower(), q.history.name.lower(),
                     q.depth) for q in conn.ext.offered_qos_profiles] == [
                (p.reliability, p.durability, p.history, p.depth) for p in profiles]
        got = list(reader.messages())
        assert len(got) == len(expected)
        for (topic, type_name, msg, t), (conn, timestamp, raw) in zip(expected, got):
            assert (conn.topic, timestamp) == (topic, t)
            _assert_same(msg, reader.deserialize(raw, conn.msgtype))
            assert deserialize_message(raw, type(msg)) == msg


def test_a_channel_without_messages_is_not_in_the_file(tmp_path):
    """Channels go into the file at their first message, so a registered topic on
    which nothing was published (the simulator's odometry, off by default) leaves
    no empty channel for a reader to trip over."""
    path = tmp_path / "run.mcap"
    with McapRunRecorder(path) as rec:
        for topic, (type_name, qos) in TOPICS.items():
            rec.add_channel(topic, type_name, ros2msg_schema(type_name, [SHARE]), qos)
        rec.add_channel("/unused", "std_msgs/msg/String",
                        ros2msg_schema("std_msgs/msg/String", [SHARE]), RELIABLE_KEEP_ALL)
        for topic, _type, msg, t in _messages():
            rec.write(topic, serialize_message(msg), t, t + 7)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    counts = summary.statistics.channel_message_counts
    assert {c.topic for c in summary.channels.values()} == set(TOPICS)
    assert all(counts[channel_id] > 0 for channel_id in summary.channels)
    with AnyReader([path]) as reader:  # and an independent reader reads the file whole
        assert {c.topic for c in reader.connections} == set(TOPICS)
        assert sum(1 for _ in reader.messages()) == len(_messages())


def test_channel_qos_metadata_is_parseable_yaml(recording):
    log = open_run(recording)
    for topic, (_type, qos) in TOPICS.items():
        profiles = [qos] if isinstance(qos, OfferedQos) else qos
        parsed = yaml.safe_load(log.channels[topic].offered_qos_profiles)
        assert parsed == [
            {"history": p.history, "depth": p.depth, "reliability": p.reliability,
             "durability": p.durability,
             "deadline": {"sec": 9223372036, "nsec": 854775807},
             "lifespan": {"sec": 9223372036, "nsec": 854775807},
             "liveliness": "automatic",
             "liveliness_lease_duration": {"sec": 9223372036, "nsec": 854775807},
             "avoid_ros_namespace_conventions": False}
            for p in profiles]


def test_open_run_summary_and_metadata(recording):
    log = open_run(recording)
    expected = _messages()
    assert log.profile == "ros2"
    assert set(log.channels) == set(TOPICS)
    for topic, (type_name, _qos) in TOPICS.items():
        info = log.channels[topic]
        assert (info.type_name, info.message_encoding, info.schema_encoding) == (
            type_name, "cdr", "ros2msg")
        assert info.schema_text == ros2msg_schema(type_name, [SHARE])
        assert info.message_count == sum(1 for m in expected if m[0] == topic)
    assert log.message_count == len(expected) == 15
    assert (log.start_time_ns, log.end_time_ns) == (0, 500_000_001)  # last: pose of step 5
    assert dict(log.metadata["run"]) == RUN_METADATA["run"]
    assert dict(log.metadata["verdict"]) == VERDICT
    assert dict(log.metadata[RECORDING_METADATA_NAME]) == {"status": "completed", "detail": ""}
    assert log.recording_status == "completed"
    log.verify()


def test_open_run_messages_and_raw(recording):
    log = open_run(recording)
    expected = _messages()
    decoded = list(log.messages())
    raw = list(log.raw_messages())
    assert [(t, ts) for t, ts, _ in decoded] == [(m[0], m[3]) for m in expected]
    for (_topic, _type, msg, t), (_, _, obj), r in zip(expected, decoded, raw):
        _assert_same(msg, obj)
        assert (r.log_time_ns, r.publish_time_ns, r.data) == (t, t + 7, serialize_message(msg))
    chatter = [obj.data for _, _, obj in log.messages(["/chatter"])]
    assert chatter == [f"step {i} ünïcödé ⚓" for i in (0, 2, 4)]
    assert [r.sequence for r in log.raw_messages("/clock")] == list(range(6))
    with pytest.raises(McapLogError, match="/nope"):
        next(log.messages(["/nope"]))


def test_same_inputs_give_identical_files(recording, tmp_path):
    again = _record(tmp_path / "again.mcap")
    assert again.read_bytes() == recording.read_bytes()


# --------------------------------------------------------------------------
# Nested project message: autosim_msgs/TrafficState (Header + VesselState[])
# --------------------------------------------------------------------------

TRAFFIC = "autosim_msgs/msg/TrafficState"


def _traffic_schema() -> str:
    return ros2msg_schema(TRAFFIC, [AUTOSIM_MSGS_SRC, SHARE])


def test_traffic_state_schema_layout():
    src = AUTOSIM_MSGS_SRC / "autosim_msgs" / "msg"
    expected = (
        (src / "TrafficState.msg").read_text()
        + f"\n{D}\nMSG: autosim_msgs/VesselState\n" + (src / "VesselState.msg").read_text()
        + f"\n{D}\nMSG: std_msgs/Header\n" + (SHARE / "std_msgs/msg/Header.msg").read_text()
        + f"\n{D}\nMSG: builtin_interfaces/Time\n"
        + (SHARE / "builtin_interfaces/msg/Time.msg").read_text())
    assert _traffic_schema() == expected


def test_traffic_state_round_trip_via_embedded_schema(tmp_path):
    """Encode with rosbags from our schema only, decode with both readers."""
    schema = _traffic_schema()
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(schema, TRAFFIC))
    types = store.types
    vessel = types["autosim_msgs/msg/VesselState"]
    ships = [vessel(id=f"obstacle_{k}", north=100.0 * k, east=-50.0, course=0.5 * k, speed=5.0,
                    yaw_rate=0.01, length=80.0, beam=12.0) for k in range(3)]
    state = types[TRAFFIC](
        header=types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](sec=12, nanosec=500), frame_id="ned"),
        run_id="run-1", sample_index=7,
        ownship=vessel(id="ownship", north=1.0, east=2.0, course=-3.0, speed=7.5, yaw_rate=0.0,
                       length=50.0, beam=10.0),
        obstacles=ships, setpoint_requested=True)
    raw = bytes(store.serialize_cdr(state, TRAFFIC))
    path = tmp_path / "traffic.mcap"
    with McapRunRecorder(path, metadata={}) as rec:
        rec.add_channel("/sim/traffic", TRAFFIC, schema, RELIABLE_KEEP_ALL)
        rec.write("/sim/traffic", raw, 12_000_000_500, 12_000_000_500)
    ((topic, t, decoded),) = list(open_run(path).messages())
    assert (topic, t) == ("/sim/traffic", 12_000_000_500)
    assert (decoded.header.stamp.sec, decoded.header.stamp.nanosec, decoded.header.frame_id) == (
        12, 500, "ned")
    assert (decoded.run_id, decoded.sample_index, decoded.setpoint_requested) == ("run-1", 7, True)
    assert decoded.ownship.course == -3.0 and decoded.ownship.id == "ownship"
    assert [(o.id, o.north, o.course) for o in decoded.obstacles] == [
        (f"obstacle_{k}", 100.0 * k, 0.5 * k) for k in range(3)]
    with AnyReader([path]) as reader:
        ((conn, _, data),) = list(reader.messages())
        # the reader has its own typestore, so compare field values
        assert asdict(reader.deserialize(data, conn.msgtype)) == asdict(state)


def _built_autosim_msgs():
    """The generated TrafficState/VesselState classes, or None if not built/importable."""
    try:
        from autosim_msgs.msg import TrafficState, VesselState
    except ImportError:
        return None
    return TrafficState, VesselState


@pytest.mark.skipif(_built_autosim_msgs() is None,
                    reason="autosim_msgs is not importable (run through scripts/run_tests.py)")
def test_traffic_state_round_trip_with_built_autosim_msgs(tmp_path):
    traffic_state, vessel_state = _built_autosim_msgs()
    msg = traffic_state(run_id="run-9", sample_index=3, setpoint_requested=True)
    msg.header.frame_id = "ned"
    msg.header.stamp = Time(sec=4, nanosec=5)
    msg.ownship = vessel_state(id="ownship", north=1.0, east=2.0, course=0.25, speed=3.0,
                               yaw_rate=-0.01, length=50.0, beam=10.0)
    msg.obstacles = [vessel_state(id=f"obstacle_{k}", north=-5.0 * k, course=-1.5, length=80.0,
                                  beam=12.0) for k in range(2)]
    # The installed autosim_msgs and the ROS wheels, from the environment.
    schema = ros2msg_schema(TRAFFIC, ament_share_dirs())
    assert schema == _traffic_schema()
    path = tmp_path / "built.mcap"
    with McapRunRecorder(path) as rec:
        rec.add_channel("/sim/traffic", TRAFFIC, schema, RELIABLE_KEEP_ALL)
        rec.write("/sim/traffic", serialize_message(msg), 4_000_000_005, 4_000_000_005)
    ((_, _, decoded),) = list(open_run(path).messages())
    _assert_same(msg, decoded)
    with AnyReader([path]) as reader:
        ((conn, _, raw),) = list(reader.messages())
        _assert_same(msg, reader.deserialize(raw, conn.msgtype))
        assert deserialize_message(raw, traffic_state) == msg


# --------------------------------------------------------------------------
# Recorder life cycle and input checks
# --------------------------------------------------------------------------

STRING_CDR = serialize_message(String(data="x"))


def _recorder(path: Path, **kwargs) -> McapRunRecorder:
    rec = McapRunRecorder(path, **kwargs)
    rec.add_channel("/chatter", "std_msgs/msg/String", ros2msg_schema("std_msgs/String", [SHARE]),
                    RELIABLE_KEEP_ALL)
    return rec


def test_file_appears_only_when_finished(tmp_path):
    path = tmp_path / "run.mcap"
    rec = _recorder(path)
    rec.write("/chatter", STRING_CDR, 1, 1)
    assert rec.partial_path == tmp_path / "run.mcap.partial"
    assert rec.partial_path.exists() and not path.exists() and not rec.finished
    assert rec.finish() == path
    assert path.exists() and not rec.partial_path.exists() and rec.finished
    size = path.stat().st_size
    assert rec.finish("aborted") == path  # idempotent: the first status stays
    assert path.stat().st_size == size
    assert open_run(path).recording_status == "completed"
    with pytest.raises(RecorderError, match="finished"):
        rec.write("/chatter", STRING_CDR, 2, 2)
    with pytest.raises(RecorderError, match="finished"):
        rec.add_metadata("late", {"a": "b"})


def test_unfinished_recording_is_not_a_valid_file(tmp_path):
    rec = _recorder(tmp_path / "run.mcap")
    for i in range(50):
        rec.write("/chatter", STRING_CDR, i, i)
    # depending on how far the writer thread got: empty, or no end magic
    with pytest.raises(McapLogError, match="too short|never finished"):
        open_run(rec.partial_path)
    rec.finish()


def test_context_manager_statuses(tmp_path):
    with pytest.raises(ZeroDivisionError):
        with _recorder(tmp_path / "failed.mcap") as rec:
            rec.write("/chatter", STRING_CDR, 1, 1)
            1 / 0
    failed = open_run(tmp_path / "failed.mcap")
    assert dict(failed.metadata[RECORDING_METADATA_NAME]) == {
        "status": "failed", "detail": "ZeroDivisionError: division by zero"}
    assert failed.message_count == 1
    with pytest.raises(KeyboardInterrupt):
        with _recorder(tmp_path / "aborted.mcap"):
            raise KeyboardInterrupt
    assert open_run(tmp_path / "aborted.mcap").recording_status == "aborted"


def test_buffer_types_are_copied(tmp_path):
    path = tmp_path / "run.mcap"
    buf = bytearray(STRING_CDR)
    with _recorder(path) as rec:
        rec.write("/chatter", buf, 1, 1)
        rec.write("/chatter", memoryview(STRING_CDR), 2, 2)
        buf[-2:] = b"y\x00"  # the caller reuses its buffer
    assert [m.data for m in open_run(path).raw_messages()] == [STRING_CDR, STRING_CDR]


@pytest.mark.parametrize("args, match", [
    (("/other", STRING_CDR, 1, 1), "'/other' is not registered"),
    (("/chatter", "text", 1, 1), "must be bytes"),
    (("/chatter", b"\x00\x01\x00", 1, 1), "encapsulation header"),
    (("/chatter", b"\x01\x00\x00\x00abcd", 1, 1), "01000000"),
    (("/chatter", STRING_CDR, -1, 1), "log_time_ns -1"),
    (("/chatter", STRING_CDR, 1.5, 1), "log_time_ns 1.5"),
    (("/chatter", STRING_CDR, 1, 2**64), "publish_time_ns"),
])
def test_bad_write_arguments(tmp_path, args, match):
    with _recorder(tmp_path / "run.mcap") as rec:
        with pytest.raises(RecordingInputError, match=match):
            rec.write(*args)


def test_bad_channel_and_metadata_arguments(tmp_path):
    schema = ros2msg_schema("std_msgs/String", [SHARE])
    with _recorder(tmp_path / "run.mcap") as rec:
        with pytest.raises(RecordingInputError, match="already registered"):
            rec.add_channel("/chatter", "std_msgs/msg/String", schema, RELIABLE_KEEP_ALL)
        with pytest.raises(RecordingInputError, match="fully qualified"):
            rec.add_channel("chatter2", "std_msgs/msg/String", schema, RELIABLE_KEEP_ALL)
        with pytest.raises(RecordingInputError, match="pkg/msg/Type"):
            rec.add_channel("/c2", "std_msgs/String", schema, RELIABLE_KEEP_ALL)
        with pytest.raises(RecordingInputError, match="differs"):
            rec.add_channel("/c2", "std_msgs/msg/String", "string other\n", RELIABLE_KEEP_ALL)
        with pytest.raises(RecordingInputError, match="non-empty"):
            rec.add_channel("/c3", "std_msgs/msg/Bool", "", RELIABLE_KEEP_ALL)
        with pytest.raises(QosError):
            rec.add_channel("/c4", "std_msgs/msg/String", schema, [])
        with pytest.raises(RecordingInputError, match="reserved"):
            rec.add_metadata(RECORDING_METADATA_NAME, {"status": "completed"})
        with pytest.raises(RecordingInputError, match="'theta': 0.5"):
            rec.add_metadata("params", {"theta": 0.5})
        rec.add_metadata("params", {"theta": "0.5"})
        with pytest.raises(RecordingInputError, match="already"):
            rec.add_metadata("params", {"theta": "0.6"})
        with pytest.raises(RecordingInputError, match="status 'done'"):
            rec.finish("done")
    assert dict(open_run(tmp_path / "run.mcap").metadata["params"]) == {"theta": "0.5"}


def test_bad_constructor_arguments(tmp_path):
    with pytest.raises(RecordingInputError, match="'.mcap'"):
        McapRunRecorder(tmp_path / "run.bag")
    with pytest.raises(RecordingInputError, match="reserved"):
        McapRunRecorder(tmp_path / "a.mcap", metadata={RECORDING_METADATA_NAME: {}})
    with pytest.raises(RecordingInputError, match="'n': 3"):
        McapRunRecorder(tmp_path / "a.mcap", metadata={"run": {"n": 3}})
    with pytest.raises(RecordingInputError, match="chunk_size"):
        McapRunRecorder(tmp_path / "a.mcap", chunk_size=0)
    (tmp_path / "exists.mcap").write_bytes(b"old run")
    with pytest.raises(RecorderError, match="never overwritten"):
        McapRunRecorder(tmp_path / "exists.mcap")
    with pytest.raises(RecorderError, match="cannot create"):
        McapRunRecorder(tmp_path / "no_such_dir" / "a.mcap")
    assert not list(tmp_path.glob("*.partial"))


# --------------------------------------------------------------------------
# I/O errors: RecorderError and no file that looks valid
# --------------------------------------------------------------------------

class _FullDisk(io.FileIO):
    """A file that fails like a full disk once ``limit`` bytes were written."""

    def __init__(self, path, limit):
        super().__init__(path, "wb")
        self.limit, self.written = limit, 0

    def write(self, data):
        if self.written + len(data) > self.limit:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.written += len(data)
        return super().write(data)


def _random_cdr(rng: random.Random, size: int) -> bytes:
    payload = rng.randbytes(size)  # incompressible, so chunks fill the "disk"
    return b"\x00\x01\x00\x00" + struct.pack("<I", size + 1) + payload + b"\x00"


@pytest.mark.parametrize("limit", [2_000, 300_000])
def test_disk_full_raises_recorder_error_and_leaves_no_file(tmp_path, monkeypatch, limit):
    real_open = open
    monkeypatch.setattr(recorder_module, "open",
                        lambda p, mode: io.BufferedWriter(_FullDisk(p, limit)) if mode == "wb"
                        else real_open(p, mode), raising=False)
    path = tmp_path / "run.mcap"
    rec = _recorder(path, chunk_size=64 * 1024)
    rng = random.Random(7)
    with pytest.raises(RecorderError, match=r"run\.mcap failed: No space left on device"):
        for i in range(200):
            rec.write("/chatter", _random_cdr(rng, 4096), i, i)
        rec.finish()
    with pytest.raises(RecorderError, match="No space left"):
        rec.finish()  # the failure stays; finish never pretends success
    with pytest.raises(RecorderError, match="No space left"):
        rec.write("/chatter", STRING_CDR, 10_000, 10_000)
    assert not path.exists() and not rec.partial_path.exists()


@pytest.mark.skipif(not can_mount_tmpfs(), reason="cannot mount a tmpfs in a user namespace here")
def test_real_full_tmpfs(tmp_path):
    mount = tmp_path / "tiny"
    mount.mkdir()
    code = textwrap.dedent(f"""
        import json, random, struct, sys
        from pathlib import Path
        from test_manager.runs.qos_profiles import OfferedQos
        from test_manager.runs.recorder import McapRunRecorder, RecorderError
        path = Path({str(mount / "run.mcap")!r})
        rec = McapRunRecorder(path, chunk_size=16 * 1024)
        rec.add_channel("/blob", "std_msgs/msg/String", "string data\\n",
                        OfferedQos("reliable", "volatile", "keep_all", 0))
        rng = random.Random(3)
        error = None
        try:
            for i in range(2000):
                payload = rng.randbytes(1024)
                rec.write("/blob", b"\\x00\\x01\\x00\\x00" + struct.pack("<I", 1025) + payload + b"\\x00", i, i)
            rec.finish()
        except RecorderError as exc:
            error = str(exc)
        print(json.dumps({{"error": error, "left": sorted(p.name for p in path.parent.iterdir())}}))
    """)
    script = tmp_path / "fill.py"
    script.write_text(code)
    result = subprocess.run(tmpfs_command(mount, "256k", f"exec {sys.executable} {script}"),
                            capture_output=True, text=True, env=_child_env(), timeout=60)
    assert result.returncode == 0, result.stderr
    outcome = json.loads(result.stdout)
    assert "run.mcap failed: No space left on device" in outcome["error"]
    assert outcome["left"] == []


# --------------------------------------------------------------------------
# Interrupted and crashed recordings (separate processes)
# --------------------------------------------------------------------------

CHILD = textwrap.dedent("""
    import signal, struct, sys
    from pathlib import Path
    from test_manager.runs.qos_profiles import OfferedQos
    from test_manager.runs.recorder import McapRunRecorder
    path = Path(sys.argv[1])
    rec = McapRunRecorder(path, metadata={"run": {"run_id": "interrupted"}})
    rec.add_channel("/chatter", "std_msgs/msg/String", "string data\\n",
                    OfferedQos("reliable", "volatile", "keep_all", 0))

    def on_sigterm(signum, frame):
        rec.finish(status="aborted", detail="SIGTERM")
        sys.exit(0)

    signal.signal(signal.SIGTERM, on_sigterm)
    i = 0
    while True:  # no pause: the signal most likely lands inside write()
        text = b"m%d" % i
        rec.write("/chatter", b"\\x00\\x01\\x00\\x00" + struct.pack("<I", len(text) + 1) + text + b"\\x00", i, i)
        i += 1
        if i == 2000:
            print("ready", flush=True)
""")


def _start_child(path: Path) -> subprocess.Popen:
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(path)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=_child_env())
    assert child.stdout.readline().strip() == "ready", child.stderr.read()
    return child


def test_sigterm_ends_with_valid_aborted_file(tmp_path):
    path = tmp_path / "run.mcap"
    child = _start_child(path)
    child.send_signal(signal.SIGTERM)
    _, stderr = child.communicate(timeout=60)
    assert child.returncode == 0, stderr
    assert path.exists() and not (tmp_path / "run.mcap.partial").exists()
    log = open_run(path)
    assert dict(log.metadata[RECORDING_METADATA_NAME]) == {"status": "aborted", "detail": "SIGTERM"}
    assert dict(log.metadata["run"]) == {"run_id": "interrupted"}
    log.verify()
    texts = [m.data for _, _, m in log.messages()]
    assert len(texts) >= 2000 and log.message_count == len(texts)
    assert texts == [f"m{i}" for i in range(len(texts))]  # a gapless prefix, in order
    with AnyReader([path]) as reader:
        assert sum(1 for _ in reader.messages()) == len(texts)


def test_killed_recorder_leaves_only_a_partial_file(tmp_path):
    path = tmp_path / "run.mcap"
    child = _start_child(path)
    child.kill()
    child.communicate(timeout=60)
    assert not path.exists()
    with pytest.raises(McapLogError):
        open_run(tmp_path / "run.mcap.partial")


# --------------------------------------------------------------------------
# McapLogError for files that are not valid run files
# --------------------------------------------------------------------------

def test_missing_file(tmp_path):
    with pytest.raises(McapLogError, match="cannot open"):
        open_run(tmp_path / "none.mcap")


def test_random_bytes(tmp_path):
    path = tmp_path / "random.mcap"
    path.write_bytes(random.Random(1).randbytes(5000))
    with pytest.raises(McapLogError, match=r"random\.mcap: not an MCAP file"):
        open_run(path)


def test_too_short(tmp_path):
    path = tmp_path / "short.mcap"
    path.write_bytes(b"\x89MCAP0\r\n")
    with pytest.raises(McapLogError, match="too short"):
        open_run(path)


@pytest.mark.parametrize("keep", [0.5, 0.99, -1])
def test_truncated(recording, tmp_path, keep):
    data = recording.read_bytes()
    cut = len(data) - 1 if keep == -1 else int(len(data) * keep)
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[:cut])
    with pytest.raises(McapLogError, match="truncated"):
        open_run(path)


def _summary_start(data: bytes) -> int:
    # The footer is the 29 bytes before the 8-byte end magic; summary_start
    # is its first field, after the opcode (1) and the record length (8).
    (start,) = struct.unpack_from("<Q", data, len(data) - 8 - 29 + 9)
    return start


def test_corrupted_summary_fails_its_crc(recording, tmp_path):
    data = bytearray(recording.read_bytes())
    # One letter of a schema comment in the summary: still parseable, so
    # only the summary CRC can tell.
    at = data.index(b"# This contains the position", _summary_start(data)) + 2
    data[at] = ord("t")
    path = tmp_path / "bad_summary.mcap"
    path.write_bytes(bytes(data))
    with pytest.raises(McapLogError, match="bad_summary.mcap: summary section CRC mismatch"):
        open_run(path)


def _first_chunk(path: Path):
    with open(path, "rb") as f:
        return make_reader(f).get_summary().chunk_indexes[0]


@pytest.mark.parametrize("where", ["payload", "crc_field"])
def test_corrupted_chunk(recording, tmp_path, where):
    data = bytearray(recording.read_bytes())
    chunk = _first_chunk(recording)
    if where == "payload":  # compressed records: zstd or the CRC notices
        data[chunk.chunk_start_offset + chunk.chunk_length - 10] ^= 0xFF
    else:  # opcode, length, start, end, uncompressed size (1+8+8+8+8), then the CRC
        data[chunk.chunk_start_offset + 33] ^= 0xFF
    path = tmp_path / "bad_chunk.mcap"
    path.write_bytes(bytes(data))
    log = open_run(path)  # the summary is intact
    with pytest.raises(McapLogError, match="bad_chunk.mcap: cannot read messages"):
        list(log.messages())
    with pytest.raises(McapLogError, match="bad_chunk.mcap: cannot read messages"):
        list(log.raw_messages())
    with pytest.raises(McapLogError, match="bad_chunk.mcap: integrity check failed"):
        log.verify()


def test_finished_file_without_summary(tmp_path):
    path = tmp_path / "nosummary.mcap"
    with open(path, "wb") as f:
        writer = Writer(f, repeat_channels=False, repeat_schemas=False, use_statistics=False,
                        use_summary_offsets=False, index_types=IndexType(0))
        writer.start(profile="ros2")
        writer.finish()
    with pytest.raises(McapLogError, match="no summary section"):
        open_run(path)


def test_wrong_profile(tmp_path):
    path = tmp_path / "ros1.mcap"
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="ros1")
        writer.finish()
    with pytest.raises(McapLogError, match="profile 'ros1'"):
        open_run(path)
