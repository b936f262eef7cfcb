"""A CA node on another DDS stack: Cyclone DDS, no ROS 2, driven by the bench over real DDS.

examples/cyclonedds_ca_node.py meets the bench's loopback-only Fast DDS
graph with nothing but the wire contract of docs/interface.md ("Without
ROS 2"). The bench runs a campaign against it (``--ca external``); every
setpoint recorded in the runs' MCAP files is the example's policy applied
to the recorded traffic and route, so it was the Cyclone node that answered.
"""
from __future__ import annotations

import math
import sys

import pytest
from rosbags.highlevel import AnyReader

from campaign_util import ROOT, campaign_args, domain_of, journal, run_dir_of

sys.path.insert(0, str(ROOT / "examples"))
from simple_ca_policy import setpoint_course  # noqa: E402

pytestmark = [pytest.mark.dds]

LIVE_CAMPAIGN = ROOT / "tests" / "data" / "live.yaml"


def test_a_cyclonedds_node_without_ros_passes_a_campaign(spawn, tmp_path):
    bench = spawn("run_campaign", *campaign_args(
        "--campaign", str(LIVE_CAMPAIGN), "--out", str(tmp_path / "out"), "--ca", "external",
        "--ca-wait-timeout", "120", "--fail-on", "none"))
    bench.wait_for("waiting for your CA node", timeout=120)
    node = spawn("cyclonedds_ca", str(ROOT / "examples" / "cyclonedds_ca_node.py"),
                 env={"ROS_DOMAIN_ID": str(domain_of(bench.output()))})
    assert bench.wait(timeout=300) == 0, bench.output() + node.output()
    assert node.poll() is None, node.output()  # it served every run and is still up
    records = journal(run_dir_of(bench.output()))
    assert len(records) == 2 and all(r["status"] == "valid" for r in records)
    for record in records:
        answered = set()
        with AnyReader([run_dir_of(bench.output()) / record["mcap"]]) as reader:
            decoded = [(c.topic, reader.deserialize(raw, c.msgtype))
                       for c, _t, raw in reader.messages()]
        route = next(m for topic, m in decoded if topic == "/mission/route")
        requests = {(m.header.stamp.sec, m.header.stamp.nanosec): m
                    for topic, m in decoded if topic == "/sim/traffic" and m.setpoint_requested}
        for topic, reply in decoded:
            if topic != "/ca/setpoint":
                continue
            stamp = (reply.header.stamp.sec, reply.header.stamp.nanosec)
            request = requests[stamp]
            expected = setpoint_course(request.ownship, request.obstacles,
                                       route.waypoints_north, route.waypoints_east)
            assert math.isclose(reply.course, expected, rel_tol=0, abs_tol=1e-12)
            assert reply.speed == route.cruise_speed and reply.run_id == record["run_id"]
            answered.add(stamp)
        # The run ends at its last sample: the simulator does not wait for that
        # reply, so the recording may close before it arrives.
        assert answered and set(requests) - answered <= {max(requests)}
