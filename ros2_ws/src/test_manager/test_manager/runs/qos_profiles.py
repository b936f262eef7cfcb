"""The ``offered_qos_profiles`` metadata of a recorded channel, in rosbag2 Jazzy's format.

:class:`OfferedQos` is the QoS a publisher offers on a topic and
:func:`offered_qos_profiles_yaml` the channel metadata text (bag metadata
version 9: policies as lower-case strings, durations as ``sec``/``nsec``),
which ``ros2 bag play`` uses to re-offer the topic. The recorder
(``runs/recorder.py``) attaches it to each channel.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


class QosError(ValueError):
    """An offered QoS description has a value that is not allowed."""


_RELIABILITIES = ("reliable", "best_effort")
_DURABILITIES = ("volatile", "transient_local")
_HISTORIES = ("keep_last", "keep_all")
_LIVELINESSES = ("automatic", "manual_by_topic")
# RMW_DURATION_INFINITE (INT64_MAX ns) as the ROS graph reports an unset
# deadline/lifespan/lease of a publisher; rosbag2 stores exactly this.
_INFINITE_NS = 2**63 - 1


def _check_choice(name: str, value: object, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise QosError(f"QoS {name} {value!r} is not allowed; use one of {', '.join(allowed)}")


def _check_duration(name: str, value: object) -> None:
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, int) or not 0 < value <= _INFINITE_NS:
        raise QosError(
            f"QoS {name} {value!r} is not allowed; use a positive integer number of "
            f"nanoseconds up to {_INFINITE_NS}, or None for infinite")


@dataclass(frozen=True)
class OfferedQos:
    """The QoS a publisher offers on a recorded topic (rosbag2's terms).

    Durations are integer nanoseconds; ``None`` is infinite (a publisher
    that sets no deadline, lifespan or lease offers infinite ones).
    ``depth`` is the history depth (messages) and must be >= 1 for
    ``keep_last``.
    """

    reliability: str
    durability: str
    history: str
    depth: int
    deadline_ns: int | None = None
    lifespan_ns: int | None = None
    liveliness: str = "automatic"
    liveliness_lease_duration_ns: int | None = None
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        _check_choice("reliability", self.reliability, _RELIABILITIES)
        _check_choice("durability", self.durability, _DURABILITIES)
        _check_choice("history", self.history, _HISTORIES)
        _check_choice("liveliness", self.liveliness, _LIVELINESSES)
        minimum_depth = 1 if self.history == "keep_last" else 0
        if (isinstance(self.depth, bool) or not isinstance(self.depth, int)
                or not minimum_depth <= self.depth < 2**32):
            raise QosError(
                f"QoS depth {self.depth!r} is not allowed with history {self.history}; "
                f"use an integer in [{minimum_depth}, {2**32 - 1}]")
        _check_duration("deadline_ns", self.deadline_ns)
        _check_duration("lifespan_ns", self.lifespan_ns)
        _check_duration("liveliness_lease_duration_ns", self.liveliness_lease_duration_ns)
        if not isinstance(self.avoid_ros_namespace_conventions, bool):
            raise QosError(
                "QoS avoid_ros_namespace_conventions "
                f"{self.avoid_ros_namespace_conventions!r} is not allowed; use True or False")


def _duration_lines(key: str, value_ns: int | None) -> list[str]:
    sec, nsec = divmod(_INFINITE_NS if value_ns is None else value_ns, 1_000_000_000)
    return [f"  {key}:", f"    sec: {sec}", f"    nsec: {nsec}"]


def offered_qos_profiles_yaml(profiles: Sequence[OfferedQos]) -> str:
    """The ``offered_qos_profiles`` YAML string, one list item per publisher.

    Byte for byte what rosbag2 Jazzy's ``serialize_rclcpp_qos_vector``
    (yaml-cpp block style, no trailing newline) produces.
    """
    if not profiles or not all(isinstance(p, OfferedQos) for p in profiles):
        raise QosError(
            f"offered QoS profiles {profiles!r} are not allowed; "
            "give a non-empty sequence of OfferedQos, one per publisher")
    lines: list[str] = []
    for p in profiles:
        lines += [
            f"- history: {p.history}",
            f"  depth: {p.depth}",
            f"  reliability: {p.reliability}",
            f"  durability: {p.durability}",
            *_duration_lines("deadline", p.deadline_ns),
            *_duration_lines("lifespan", p.lifespan_ns),
            f"  liveliness: {p.liveliness}",
            *_duration_lines("liveliness_lease_duration", p.liveliness_lease_duration_ns),
            f"  avoid_ros_namespace_conventions: {'true' if p.avoid_ros_namespace_conventions else 'false'}",
        ]
    return "\n".join(lines)


__all__ = ["OfferedQos", "QosError", "offered_qos_profiles_yaml"]
