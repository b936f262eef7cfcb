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
Fast DDS XML profile (:data:`LOCALHOST_PROFILE`) whose only transports are
UDPv4 allowed on 127.0.0.1 and shared memory, with unicast discovery to
127.0.0.1, and sets the range to ``SYSTEM_DEFAULT`` so that rmw_fastrtps
adds nothing to it (``LOCALHOST`` makes it add an any-address discovery
locator, which brings the default transport back). Nodes left with the
plain ``LOCALHOST`` range (e.g. a user's CA node) still meet ours: both
listen on 127.0.0.1. Other RMWs get ``LOCALHOST``.
"""
from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path
from typing import IO

# Fast DDS derives UDP ports from the domain id; ids above 232 overflow the
# port range for participant ids > 0, so 0..232 is the usable range. 0 is
# the ROS default that other graphs on the machine most likely use.
DOMAIN_IDS = range(1, 233)
LOCK_DIR = Path(tempfile.gettempdir()) / "autosim-domains"
FASTDDS_RMW = "rmw_fastrtps_cpp"
PROFILE_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"  # Fast DDS 2.x (Jazzy)
# maxInitialPeersRange: unicast discovery reaches participant ids 0..31 on this
# host (Fast DDS's default, 4, loses a graph's fifth and later participants).
LOCALHOST_PROFILE = """\
<?xml version="1.0" encoding="UTF-8" ?>
<!-- Written by AutoSim (test_manager/orchestration/isolation.py): localhost only. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>autosim_udp_loopback</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>autosim_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="autosim_localhost" is_default_profile="true">
      <rtps>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <userTransports>
          <transport_id>autosim_udp_loopback</transport_id>
          <transport_id>autosim_shm</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
"""


class DomainAllocationError(RuntimeError):
    """No free ROS domain id could be locked."""


class DomainLease:
    """An exclusively held ROS domain id; release it with ``close()``."""

    def __init__(self, domain_id: int, lock_file: IO[bytes]) -> None:
        self.domain_id = domain_id
        self._lock_file = lock_file

    def env(self, base: dict[str, str] | None = None) -> dict[str, str]:
        """``base`` (default: ``os.environ``) with this domain, localhost-only."""
        env = dict(os.environ if base is None else base)
        env["ROS_DOMAIN_ID"] = str(self.domain_id)
        env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; conflicts with the range
        if env.get("RMW_IMPLEMENTATION", FASTDDS_RMW) == FASTDDS_RMW:
            env[PROFILE_VARIABLE] = str(localhost_profile())
            env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"  # see module docstring
        else:
            env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        return env

    def isolate_this_process(self) -> None:
        """Put this domain's isolation into ``os.environ``, for rclpy contexts
        created in this process (read when a process creates its first one)."""
        isolated = self.env()
        os.environ.pop("ROS_LOCALHOST_ONLY", None)
        os.environ.update(isolated)

    def close(self) -> None:
        if not self._lock_file.closed:
            fcntl.flock(self._lock_file, fcntl.LOCK_UN)
            self._lock_file.close()

    def __enter__(self) -> "DomainLease":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def allocate_domain(domain_id: int | None = None) -> DomainLease:
    """Lock ``domain_id``, or (None) the first free id from one derived from the pid."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    ids = list(DOMAIN_IDS)
    if domain_id is not None:
        if domain_id not in DOMAIN_IDS:
            raise DomainAllocationError(f"ROS domain id {domain_id} is not allowed: it must be "
                                        f"in {DOMAIN_IDS.start}..{DOMAIN_IDS.stop - 1}")
        candidates = [domain_id]
    else:
        offset = os.getpid() % len(ids)
        candidates = ids[offset:] + ids[:offset]
    for candidate in candidates:
        lease = _try_lock(candidate)
        if lease is not None:
            return lease
    if domain_id is not None:
        raise DomainAllocationError(f"ROS domain {domain_id} is in use by another AutoSim "
                                    f"process (lock file {LOCK_DIR}/domain-{domain_id}.lock)")
    raise DomainAllocationError(
        f"all ROS domain ids {DOMAIN_IDS.start}..{DOMAIN_IDS.stop - 1} are locked "
        f"by other AutoSim processes (lock files in {LOCK_DIR})")


def localhost_profile() -> Path:
    """The file holding :data:`LOCALHOST_PROFILE`, (re)written atomically if needed."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    path = LOCK_DIR / "fastdds-localhost.xml"
    try:
        if path.read_text() == LOCALHOST_PROFILE:
            return path
    except OSError:
        pass
    temporary = path.with_name(f"{path.name}.{os.getpid()}")
    temporary.write_text(LOCALHOST_PROFILE)
    os.replace(temporary, path)  # readers never see a half-written profile
    return path


def _try_lock(domain_id: int) -> DomainLease | None:
    lock_file = open(LOCK_DIR / f"domain-{domain_id}.lock", "wb")
    try:
        fcntl.flock(lock_file, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock_file.close()
        return None
    return DomainLease(domain_id, lock_file)
