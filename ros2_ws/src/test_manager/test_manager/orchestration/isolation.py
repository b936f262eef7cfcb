"""ROS domain allocation, so that parallel campaigns and tests never hear each other.

Every campaign (and every DDS test) runs its nodes in a ROS domain of its
own, with discovery and transports restricted to this machine. A domain id
is held by an exclusive ``flock`` on a lock file for as long as the
allocation lives, so two processes on one machine can never pick the same
id; the lock dies with the process, so a crash leaks nothing.

Localhost only, with Fast DDS (the RMW of these wheels): Jazzy's
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` only sends discovery to
127.0.0.1; it keeps Fast DDS's default UDP transport, which listens on
0.0.0.0 and opens a socket on every interface. So the environment names a
Fast DDS XML profile (:func:`fastdds_profile`) whose only transports are
UDPv4 allowed on 127.0.0.1 and shared memory, with unicast discovery to
127.0.0.1, and sets the range to ``SYSTEM_DEFAULT`` so that rmw_fastrtps
adds nothing to it (``LOCALHOST`` makes it add an any-address discovery
locator, which brings the default transport back). Nodes left with the
plain ``LOCALHOST`` range (e.g. a user's CA node) still meet ours: both
listen on 127.0.0.1. Other RMWs get ``LOCALHOST``. Since the profile names
its UDP locator as the default unicast locator, Fast DDS announces no
shared-memory locator for user data: the bench's own participants send
their samples over loopback UDP (UDP datagram counts, and what removing
either transport did to a run's time: docs/RESULTS.md, "The per-sample
work, candidate by candidate").

Across hosts (opt in, :func:`network_mode`): the same profile on one
network interface's IPv4 address instead of 127.0.0.1, with unicast
discovery to that address and to static peers, the other hosts' addresses
(no multicast, which many networks and clusters do not carry). Discovery
goes both ways once one side knows the other: worker hosts name the
manager's host in their peers, the manager's host needs none. Shared memory
stays on for the participants of one host. The domain lock is per machine:
use the same ``--domain-id`` on every host.
"""
from __future__ import annotations

import fcntl
import hashlib
import ipaddress
import os
import socket
import struct
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from ..runs.atomic import write_atomic

# Fast DDS derives UDP ports from the domain id; ids above 232 overflow the
# port range for participant ids > 0, so 0..232 is the usable range. 0 is
# the ROS default that other graphs on the machine most likely use.
DOMAIN_IDS = range(1, 233)
LOCK_DIR = Path(tempfile.gettempdir()) / "autosim-domains"
FASTDDS_RMW = "rmw_fastrtps_cpp"
PROFILE_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"  # Fast DDS 2.x (Jazzy)
# maxInitialPeersRange: unicast discovery reaches participant ids 0..R-1 on
# every peer host (Fast DDS's default, 4, loses a graph's fifth and later
# participants). At least 32; more for many worker graphs (participant_range).
MIN_PEERS_RANGE = 32
# The profile: UDPv4 on one address only, shared memory, and unicast
# discovery to that address and the static peers (no multicast).
PROFILE_TEMPLATE = """\
<?xml version="1.0" encoding="UTF-8" ?>
<!-- Written by AutoSim (test_manager/orchestration/isolation.py): {scope}. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>autosim_udp</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>{peers_range}</maxInitialPeersRange>
        <interfaceWhiteList><address>{address}</address></interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>autosim_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="autosim" is_default_profile="true">
      <rtps>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>{address}</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
{initial_peers}
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>{address}</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <userTransports>
          <transport_id>autosim_udp</transport_id>
          <transport_id>autosim_shm</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
"""


class NetworkError(ValueError):
    """A network option names no interface, address or host this machine can use."""


@dataclass(frozen=True)
class Network:
    """Where a campaign's participants meet: this host's IPv4 ``address`` (the
    only one they bind) and the IPv4 addresses of static ``peers`` (other
    hosts, for unicast discovery). The default is localhost only."""

    address: str = "127.0.0.1"
    peers: tuple[str, ...] = ()
    interface: str = "lo"

    @property
    def localhost(self) -> bool:
        return self.address == "127.0.0.1" and not self.peers

    def describe(self) -> str:
        if self.localhost:
            return "discovery and transports on localhost only"
        return (f"discovery and transports on {self.interface} ({self.address})"
                + (f", static peers {', '.join(self.peers)}" if self.peers else
                   ", no static peers (other hosts must name this one in their --peers)"))


LOCALHOST = Network()


def network_mode(interface: str | None, peers: Sequence[str] = ()) -> Network:
    """The opt-in network mode: ``interface`` a name (``eth0``) or an IPv4 address
    of this host; without it, the address this host reaches the first of
    ``peers`` (host names or IPv4 addresses) from. Raises NetworkError."""
    resolved = tuple(_resolve_peer(peer) for peer in peers)
    if interface is None:
        if not resolved:
            raise NetworkError("the network mode needs --interface or --peers")
        address = _route_source(resolved[0], peers[0])
        name = _interface_of(address)
    elif _is_ipv4(interface):
        address, name = interface, _interface_of(interface)
        if name is None:
            raise NetworkError(f"--interface {interface}: not an IPv4 address of this host "
                               f"(its addresses: {', '.join(_host_addresses()) or 'none'})")
    else:
        address, name = _interface_address(interface), interface
    return Network(address, tuple(p for p in resolved if p != address), name or address)


def participant_range(workers: int) -> int:
    """maxInitialPeersRange for a campaign of ``workers`` worker graphs: their
    three participants each, the manager, the orchestrator and room for tools."""
    return max(MIN_PEERS_RANGE, 3 * workers + 16)


def fastdds_profile(where: Network = LOCALHOST, peers_range: int = MIN_PEERS_RANGE) -> str:
    """The Fast DDS XML profile of this module (module docstring) for ``where``."""
    locators = "\n".join(f"            <locator><udpv4><address>{a}</address></udpv4></locator>"
                          for a in (where.address, *where.peers))
    scope = "localhost only" if where.localhost else where.describe()
    return PROFILE_TEMPLATE.format(scope=scope, address=where.address, peers_range=peers_range,
                                   initial_peers=locators)


class DomainAllocationError(RuntimeError):
    """No free ROS domain id could be locked."""


def domain_env(domain_id: int, where: Network = LOCALHOST, peers_range: int = MIN_PEERS_RANGE,
               base: Mapping[str, str] | None = None) -> dict[str, str]:
    """``base`` (default: ``os.environ``) with ROS domain ``domain_id`` on ``where``
    (without a lock: for a worker host joining another host's campaign)."""
    env = dict(os.environ if base is None else base)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; conflicts with the range
    if env.get("RMW_IMPLEMENTATION", FASTDDS_RMW) == FASTDDS_RMW:
        env[PROFILE_VARIABLE] = str(profile_file(where, peers_range))
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"  # see module docstring
    elif where.localhost:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    else:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SUBNET"
        env["ROS_STATIC_PEERS"] = ";".join(where.peers)
    return env


def isolate_process(env: Mapping[str, str]) -> None:
    """Put ``env``'s isolation into ``os.environ``, for rclpy contexts created in
    this process (read when a process creates its first one)."""
    os.environ.pop("ROS_LOCALHOST_ONLY", None)
    os.environ.update(env)


def user_exports(env: Mapping[str, str], where: Network) -> str:
    """The ``export ...`` line a user's own node needs to meet a graph run in ``env``."""
    if where.localhost:
        return f"export ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST"
    return " ".join(["export"] + [f"{name}={env[name]}" for name in (
        "ROS_DOMAIN_ID", PROFILE_VARIABLE, "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS")
        if name in env])


def check_domain_id(domain_id: int) -> int:
    """``domain_id`` if it is an allowed ROS domain id, else DomainAllocationError."""
    if domain_id not in DOMAIN_IDS:
        raise DomainAllocationError(f"ROS domain id {domain_id} is not allowed: it must be "
                                    f"in {DOMAIN_IDS.start}..{DOMAIN_IDS.stop - 1}")
    return domain_id


class DomainLease:
    """An exclusively held ROS domain id; release it with ``close()``.

    ``network``: where its participants meet (localhost by default);
    ``peers_range``: the profile's maxInitialPeersRange (:func:`participant_range`).
    """

    def __init__(self, domain_id: int, lock_file: IO[bytes], network: Network = LOCALHOST,
                 peers_range: int = MIN_PEERS_RANGE) -> None:
        self.domain_id = domain_id
        self.network = network
        self.peers_range = peers_range
        self._lock_file = lock_file

    def env(self, base: dict[str, str] | None = None) -> dict[str, str]:
        """``base`` (default: ``os.environ``) with this domain and its network."""
        return domain_env(self.domain_id, self.network, self.peers_range, base)

    def isolate_this_process(self) -> None:
        """Put this domain's isolation into ``os.environ``, for rclpy contexts
        created in this process (read when a process creates its first one)."""
        isolate_process(self.env())

    def close(self) -> None:
        if not self._lock_file.closed:
            fcntl.flock(self._lock_file, fcntl.LOCK_UN)
            self._lock_file.close()

    def __enter__(self) -> "DomainLease":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def allocate_domain(domain_id: int | None = None, *, network: Network = LOCALHOST,
                    peers_range: int = MIN_PEERS_RANGE) -> DomainLease:
    """Lock ``domain_id``, or (None) the first free id from one derived from the pid;
    its participants meet on ``network`` (:class:`DomainLease`)."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    ids = list(DOMAIN_IDS)
    if domain_id is not None:
        candidates = [check_domain_id(domain_id)]
    else:
        offset = os.getpid() % len(ids)
        candidates = ids[offset:] + ids[:offset]
    for candidate in candidates:
        lock_file = _try_lock(candidate)
        if lock_file is not None:
            return DomainLease(candidate, lock_file, network, peers_range)
    if domain_id is not None:
        raise DomainAllocationError(f"ROS domain {domain_id} is in use by another AutoSim "
                                    f"process (lock file {LOCK_DIR}/domain-{domain_id}.lock)")
    raise DomainAllocationError(
        f"all ROS domain ids {DOMAIN_IDS.start}..{DOMAIN_IDS.stop - 1} are locked "
        f"by other AutoSim processes (lock files in {LOCK_DIR})")


def profile_file(where: Network = LOCALHOST, peers_range: int = MIN_PEERS_RANGE) -> Path:
    """The file holding :func:`fastdds_profile`, (re)written atomically if needed;
    named by its contents, so campaigns with other networks never share one."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    text = fastdds_profile(where, peers_range)
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    path = LOCK_DIR / f"fastdds-{digest}.xml"
    try:
        if path.read_text() == text:
            return path
    except OSError:
        pass
    write_atomic(path, text)  # readers never see a half-written profile
    return path


def _try_lock(domain_id: int) -> IO[bytes] | None:
    lock_file = open(LOCK_DIR / f"domain-{domain_id}.lock", "wb")
    try:
        fcntl.flock(lock_file, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock_file.close()
        return None
    return lock_file


def _is_ipv4(text: str) -> bool:
    try:
        return isinstance(ipaddress.ip_address(text), ipaddress.IPv4Address)
    except ValueError:
        return False


def _resolve_peer(peer: str) -> str:
    if _is_ipv4(peer):
        return peer
    try:
        return socket.getaddrinfo(peer, None, socket.AF_INET)[0][4][0]
    except (socket.gaierror, UnicodeError) as error:
        raise NetworkError(f"--peers {peer}: not an IPv4 address, and the host name does not "
                           f"resolve ({error})") from None


def _route_source(peer: str, named: str) -> str:
    """The address this host sends to ``peer`` from (a UDP connect sends nothing)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect((peer, 7400))
        except OSError as error:
            raise NetworkError(f"--peers {named}: no route to it from this host "
                               f"({error.strerror or error})") from None
        return probe.getsockname()[0]


def _interface_address(name: str) -> str:
    names = [n for _, n in socket.if_nameindex()]
    if name not in names:
        raise NetworkError(f"--interface {name}: no such network interface (this host has: "
                           f"{', '.join(names)})")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:  # SIOCGIFADDR: the interface's IPv4 address
            packed = fcntl.ioctl(probe.fileno(), 0x8915, struct.pack("256s", name.encode()[:15]))
        except OSError:
            raise NetworkError(f"--interface {name}: it has no IPv4 address") from None
    return socket.inet_ntoa(packed[20:24])


def _host_addresses() -> dict[str, str]:
    """IPv4 address -> interface name, for every interface of this host that has one."""
    found = {}
    for _, name in socket.if_nameindex():
        try:
            found[_interface_address(name)] = name
        except NetworkError:
            continue
    return found


def _interface_of(address: str) -> str | None:
    return _host_addresses().get(address)
