"""A recorded run as the live view shows it: its MCAP file plus ``/autosim/scene``.

A run's MCAP file (``runs/<case>/<run_id>.mcap``) holds the graph's topics
as DDS carried them. :func:`export` writes a copy for Foxglove: every
recorded message unchanged (same topic, schema, CDR bytes and log time)
and the ``/autosim/scene`` channel that the live view sends, built from
the recorded traffic and route by the same code (``live_view.ViewChannels``)
once per ``scene_step`` seconds of simulation time (the recorded log times
are when the samples arrived, a run being faster than real time). Opened with
``docs/foxglove/autosim_layout.json``, the copy shows the same panels as
the live view (``replay.py RUN.mcap --foxglove OUT.mcap``).
"""
from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import foxglove
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from ..orchestration.live_scene import SCENE_TOPIC
from ..orchestration.live_view import ViewChannels
from ..runs.mcap_log import open_run
from .replay import ROUTE_TYPE, TRAFFIC_TYPE


def export(run_file: Path, out: Path, *, scene_step: float = 1.0) -> Counter[str]:
    """Write ``out`` from the run file ``run_file``; the messages written per topic."""
    log = open_run(run_file)
    channels = {c.topic: c for c in log.channels.values()}
    factory = DecoderFactory()
    # The factory caches decoders by schema id: one id per topic.
    decoders = {topic: factory.decoder_for("cdr", Schema(id=k, name=c.type_name,
                                                          encoding="ros2msg",
                                                          data=c.schema_text.encode()))
                for k, (topic, c) in enumerate(channels.items())
                if c.type_name in (TRAFFIC_TYPE, ROUTE_TYPE)}
    now = [0]
    context = foxglove.Context()
    writer = foxglove.open_mcap(out, allow_overwrite=True, context=context)
    counts: Counter[str] = Counter()
    try:
        view = ViewChannels(context, schema_of=lambda name: next(
            c.schema_text for c in channels.values() if c.type_name == name),
            scene_period=math.inf, clock=lambda: now[0])  # the scene is sent below
        shown_at = -math.inf
        for raw in log.raw_messages():
            now[0] = raw.log_time_ns
            view.forward(raw.topic, channels[raw.topic].type_name, raw.data)
            counts[raw.topic] += 1
            if raw.topic not in decoders:
                continue
            msg = decoders[raw.topic](raw.data)
            if channels[raw.topic].type_name == TRAFFIC_TYPE:
                view.traffic("", msg)
                sim_time = msg.header.stamp.sec + msg.header.stamp.nanosec / 1e9
                if sim_time - shown_at >= scene_step:
                    view.publish_scene(force=True)
                    shown_at = sim_time
            else:
                view.route("", msg)
        view.publish_scene(force=True)
        counts[SCENE_TOPIC] = view.scenes_sent
    finally:
        writer.close()
    return counts


__all__ = ["export"]
