"""A scenario in geographic coordinates through a campaign over DDS: the datum in every run file.

The manual's example (``docs/scenarios/trondheim_crossing.yaml``: a datum,
positions as latitude/longitude) runs as a campaign over real DDS. Every
run file carries the datum (MCAP metadata ``autosim.datum``, read with the
mcap library), the recorded truth (read with rosbags) starts the ferry
where ``pyproj.Geod``'s geodesic from the datum puts it, and the direct
backend gives the same robustness. The run's Foxglove copy (``replay.py
--foxglove``) shows each vessel on a map: its ``foxglove.LocationFix``
messages, decoded with protobuf from the file's own schema, start where the
scenario file put them.
"""
from __future__ import annotations

import math
import subprocess
import sys

import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader
from pyproj import Geod
from rosbags.highlevel import AnyReader

from campaign_util import ROOT, campaign_args, journal, run_dir_of

pytestmark = [pytest.mark.dds]

SCENARIO = ROOT / "docs" / "scenarios" / "trondheim_crossing.yaml"
DATUM = (63.44, 10.40)


def _campaign(tmp_path, *extra):
    tmp_path.mkdir()
    campaign = tmp_path / "geo.yaml"
    campaign.write_text(
        "campaign: geo\nbudget: 2\ngp: {n_seed: 2}\nrequirements: [safety]\n"
        "sim: {ca_timeout: 10.0}\ncases:\n  - name: crossing\n"
        f"    scenario: {SCENARIO}\n    parameters:\n"
        "      ferry_lon: {low: 10.415, high: 10.425, step: 0.005, length_scale: 0.005, "
        "unit: deg}\n")
    result = subprocess.run([sys.executable, *campaign_args(
        "--campaign", str(campaign), "--out", str(tmp_path / "out"), "--fail-on", "none",
        *extra)], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    return run_dir_of(result.stdout)


def _ferry_start(lon):
    """(north, east) [m] of the ferry's start (lat 63.449, ``lon``), by geodesic."""
    azimuth, _, distance = Geod(ellps="WGS84").inv(DATUM[1], DATUM[0], lon, 63.449)
    return distance * math.cos(math.radians(azimuth)), distance * math.sin(math.radians(azimuth))


def test_every_run_file_carries_the_datum_and_the_truth_is_where_the_geodesic_says(tmp_path):
    run_dir = _campaign(tmp_path / "dds")
    records = journal(run_dir)
    assert len(records) == 2 and all(r["status"] == "valid" for r in records)
    for record in records:
        path = run_dir / record["mcap"]
        with path.open("rb") as stream:
            metadata = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}
        datum = metadata["autosim.datum"]
        assert (float(datum["lat"]), float(datum["lon"])) == DATUM
        assert datum["frame"] == "ned" and datum["projection"].startswith(
            "azimuthal equidistant (PROJ aeqd) on WGS 84")
        with AnyReader([path]) as reader:
            truth = [c for c in reader.connections if c.topic == "/sim/truth"]
            first = reader.deserialize(next(raw for _c, _t, raw in
                                            reader.messages(connections=truth)),
                                       truth[0].msgtype)
        assert list(first.vessel_ids) == ["ownship", "ferry"]
        own, ferry = first.states[0:5], first.states[5:10]
        assert (own[0], own[1]) == (0.0, 0.0)
        north, east = _ferry_start(record["parameters"]["ferry_lon"])
        assert (ferry[0], ferry[1]) == pytest.approx((north, east), abs=1e-6)
    _the_run_is_on_the_map(path, tmp_path / "foxglove.mcap", record["parameters"]["ferry_lon"])
    direct = journal(_campaign(tmp_path / "direct", "--backend", "direct"))
    assert [(r["parameters"], r["robustness"], r["samples"]) for r in direct] == \
        [(r["parameters"], r["robustness"], r["samples"]) for r in records]


def _the_run_is_on_the_map(run_file, out, ferry_lon):
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "replay.py"), str(run_file),
                           "--foxglove", str(out)], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    fixes = {}
    with out.open("rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages():
            if not channel.topic.startswith("/autosim/map/"):
                continue
            assert (schema.name, schema.encoding, channel.message_encoding) == \
                ("foxglove.LocationFix", "protobuf", "protobuf")
            pool = descriptor_pool.DescriptorPool()
            for file in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
                pool.Add(file)
            fix = message_factory.GetMessageClass(
                pool.FindMessageTypeByName(schema.name)).FromString(message.data)
            fixes.setdefault(channel.topic, []).append(fix)
    assert set(fixes) == {"/autosim/map/ownship", "/autosim/map/ferry"}
    assert all(len(track) > 100 for track in fixes.values())  # one per scene, 300 s
    own, ferry = fixes["/autosim/map/ownship"][0], fixes["/autosim/map/ferry"][0]
    assert (own.latitude, own.longitude) == pytest.approx(DATUM, abs=1e-9)
    assert (ferry.latitude, ferry.longitude) == pytest.approx((63.449, ferry_lon), abs=1e-9)
    assert ferry.heading == pytest.approx(-math.pi / 2)  # course 270: due west
    # The own ship sails north along its meridian.
    assert fixes["/autosim/map/ownship"][-1].latitude > own.latitude + 0.005
