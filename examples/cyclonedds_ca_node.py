#!/usr/bin/env python3
"""A CA node without ROS 2: Eclipse Cyclone DDS (Python binding) meeting the bench over DDS.

It shows what a participant of another DDS stack needs to meet the bench's
loopback-only Fast DDS profile (docs/interface.md, "Without ROS 2"):

- the ROS 2 names on the wire: topics ``rt/sim/traffic``,
  ``rt/mission/route``, ``rt/ca/setpoint`` and the types
  ``autosim_msgs::msg::dds_::TrafficState_`` (…``Route_``,
  …``CourseSpeedSetpoint_``, with ``std_msgs::msg::dds_::Header_`` and
  ``builtin_interfaces::msg::dds_::Time_`` nested), field for field in the
  order of the ``.msg`` files;
- XCDR1 data representation (what Fast DDS 2.x and ROS 2 send);
- the QoS of docs/interface.md (reliable; KEEP_ALL streams, a transient-local
  route);
- discovery by unicast to 127.0.0.1 only, on the loopback interface, with a
  participant index so that its ports are among those the bench's
  participants probe (indices 0..31, see :data:`CYCLONE_CONFIG`).

The types are those of ``autosim_msgs`` 2.0, which kept these three as
1.x had them. The policy is the one of ``simple_ca_node.py``
(``simple_ca_policy.py``).
Run it in the domain the bench prints for ``--ca external``::

    ROS_DOMAIN_ID=<id> python3 examples/cyclonedds_ca_node.py

It needs only ``pip install cyclonedds==11.0.1`` (no ROS 2, no autosim_msgs).
"""
import os
import signal
from dataclasses import dataclass

from cyclonedds.core import InstanceState, Policy, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from simple_ca_policy import setpoint_course

# Loopback only, no multicast (lo has none): SPDP goes to 127.0.0.1 on the
# ports of participant indices 0..31, the range the bench's Fast DDS
# participants probe (maxInitialPeersRange 32), and this participant takes
# the first free index, so the bench's probes find it too.
CYCLONE_CONFIG = """<CycloneDDS><Domain Id="any">
  <General>
    <Interfaces><NetworkInterface name="lo"/></Interfaces>
    <AllowMulticast>false</AllowMulticast>
  </General>
  <Discovery>
    <ParticipantIndex>auto</ParticipantIndex>
    <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
    <Peers><Peer address="127.0.0.1"/></Peers>
  </Discovery>
</Domain></CycloneDDS>"""


@dataclass
class Time_(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: types.int32
    nanosec: types.uint32


@dataclass
class Header_(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time_
    frame_id: str


@dataclass
class VesselState_(IdlStruct, typename="autosim_msgs::msg::dds_::VesselState_"):
    id: str
    north: types.float64
    east: types.float64
    course: types.float64
    speed: types.float64
    yaw_rate: types.float64
    length: types.float64
    beam: types.float64


@dataclass
class TrafficState_(IdlStruct, typename="autosim_msgs::msg::dds_::TrafficState_"):
    header: Header_
    run_id: str
    sample_index: types.uint32
    ownship: VesselState_
    obstacles: types.sequence[VesselState_]
    setpoint_requested: bool


@dataclass
class Route_(IdlStruct, typename="autosim_msgs::msg::dds_::Route_"):
    header: Header_
    run_id: str
    waypoints_north: types.sequence[types.float64]
    waypoints_east: types.sequence[types.float64]
    cruise_speed: types.float64


@dataclass
class CourseSpeedSetpoint_(IdlStruct, typename="autosim_msgs::msg::dds_::CourseSpeedSetpoint_"):
    header: Header_
    run_id: str
    course: types.float64
    speed: types.float64
    fallback: bool
    detail: str


XCDR1 = Policy.DataRepresentation(use_cdrv0_representation=True)
RELIABLE = Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1))
STREAM = Qos(RELIABLE, Policy.History.KeepAll, Policy.Durability.Volatile, XCDR1)
LATCHED = Qos(RELIABLE, Policy.History.KeepLast(1), Policy.Durability.TransientLocal, XCDR1)


def main() -> None:
    domain_id = int(os.environ.get("ROS_DOMAIN_ID", "0"))
    domain = Domain(domain_id, CYCLONE_CONFIG)  # the configuration of this domain id
    participant = DomainParticipant(domain_id)
    traffic = DataReader(participant, Topic(participant, "rt/sim/traffic", TrafficState_),
                         qos=STREAM)
    routes = DataReader(participant, Topic(participant, "rt/mission/route", Route_), qos=LATCHED)
    setpoints = DataWriter(participant, Topic(participant, "rt/ca/setpoint",
                                              CourseSpeedSetpoint_), qos=STREAM)
    waitset = WaitSet(participant)
    any_sample = SampleState.Any | ViewState.Any | InstanceState.Any
    for reader in (traffic, routes):
        waitset.attach(ReadCondition(reader, any_sample))
    stopping = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stopping.append(True))
    route, waiting = None, None

    def answer(msg: TrafficState_) -> None:
        course = setpoint_course(msg.ownship, msg.obstacles, route.waypoints_north,
                                 route.waypoints_east)
        # The lock-step key: the request's exact stamp.
        setpoints.write(CourseSpeedSetpoint_(header=msg.header, run_id=msg.run_id,
                                             course=course, speed=route.cruise_speed,
                                             fallback=False, detail=""))

    while not stopping:
        waitset.wait(duration(milliseconds=200))
        # take() also returns invalid samples (a writer that went away): skip them.
        for new_route in routes.take(N=16):
            if not isinstance(new_route, Route_):
                continue
            route = new_route
            if waiting is not None and waiting.run_id == route.run_id:
                answer(waiting)
            waiting = None
        for msg in traffic.take(N=256):
            if not isinstance(msg, TrafficState_) or not msg.setpoint_requested:
                continue
            if route is None or route.run_id != msg.run_id:
                waiting = msg  # the route of a new run is on its way
                continue
            answer(msg)


if __name__ == "__main__":
    main()
