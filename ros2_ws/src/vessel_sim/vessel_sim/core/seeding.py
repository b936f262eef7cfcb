"""Seeds of a run: one run seed, and from it one named random stream per noise source.

    seed = run_seed(campaign_seed=0, run_key="case1", point={"theta": 30.0}, repetition=0)
    streams = RandomStreams(seed)
    rng = streams.generator("radar/obstacle_0")      # a numpy.random.Generator

**The run seed** is a stable function of (campaign seed, run key, point,
repetition index): the first 8 bytes (big-endian) of the SHA-256 digest of

    b"autosim-run-seed-v1\\0" + campaign seed (decimal) + b"\\0" + run key (UTF-8)
    + for each parameter, sorted by name: b"\\0" + name + b"=" + float.hex(value)
    + b"\\0" + repetition (decimal)

so it is an unsigned 64-bit integer (what a ``uint64`` message field
carries), the same on every machine and Python version (no ``hash()``,
whose value changes per process), and exact in the point's floats
(``float.hex``). The "v1" names the encoding; a change of it is a new
version string.

**Streams.** Every noise source draws from its own
:class:`numpy.random.Generator`, a PCG64 seeded with
``SeedSequence(run_seed, spawn_key=(word(name),))``, where ``word`` is the
first 4 bytes of the SHA-256 of the stream's name. A stream depends on the
run seed and its own name only: adding a sensor, a target or a disturbance
leaves every other stream's numbers unchanged, which keeps runs comparable
when a scenario grows (common random numbers). Names in use: ``gnss``,
``gyro``, ``log`` (own-ship navigation), ``ais/<target id>``,
``radar/<target id>`` (detection and noise of that target),
``radar/clutter``, ``radar/scan`` (the scan phase), ``current``, ``wind``.

NumPy keeps ``SeedSequence`` and PCG64 stable across versions; its
distribution methods (``normal``, ``poisson``) may change between major
versions, so bit-identity holds for the pinned numpy
(``requirements/runtime.txt``).
"""
from __future__ import annotations

import hashlib
from collections.abc import Mapping

import numpy as np

from .checks import is_finite_real
from .errors import ParamsError

_VERSION = b"autosim-run-seed-v1"

#: Largest run seed: they are unsigned 64-bit integers.
MAX_RUN_SEED = 2**64 - 1


def _whole(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ParamsError(f"{name} = {value!r} is not allowed: it must be a whole number >= 0",
                          field=name)
    return int(value)


def run_seed(campaign_seed: int, run_key: str, point: Mapping[str, float],
             repetition: int) -> int:
    """The run seed of repetition ``repetition`` of ``point`` in run ``run_key`` of a
    campaign seeded ``campaign_seed`` (see the module docstring); 0 <= seed < 2**64."""
    parts = [_VERSION, str(_whole(campaign_seed, "campaign_seed")).encode()]
    if not isinstance(run_key, str):
        raise ParamsError(f"run_key = {run_key!r} is not allowed: it must be text",
                          field="run_key")
    parts.append(run_key.encode("utf-8"))
    for name in sorted(point):
        value = point[name]
        if not is_finite_real(value):
            raise ParamsError(f"point[{name!r}] = {value!r} is not allowed: it must be a "
                              "finite number", field="point")
        parts.append(f"{name}={float(value).hex()}".encode("utf-8"))
    parts.append(str(_whole(repetition, "repetition")).encode())
    digest = hashlib.sha256(b"\0".join(parts)).digest()
    return int.from_bytes(digest[:8], "big")


def check_run_seed(seed: object) -> int:
    """``seed`` as an int if it is a valid run seed (0 <= seed < 2**64), else ParamsError."""
    value = _whole(seed, "seed")
    if value > MAX_RUN_SEED:
        raise ParamsError(f"seed = {seed!r} is not allowed: a run seed is below 2**64",
                          field="seed")
    return value


def _word(name: str) -> int:
    return int.from_bytes(hashlib.sha256(name.encode("utf-8")).digest()[:4], "big")


class RandomStreams:
    """The named random streams of one run (see the module docstring)."""

    def __init__(self, seed: int) -> None:
        self.seed = check_run_seed(seed)

    def generator(self, name: str) -> np.random.Generator:
        """A fresh generator of stream ``name``; the same name gives the same numbers."""
        sequence = np.random.SeedSequence(self.seed, spawn_key=(_word(name),))
        return np.random.Generator(np.random.PCG64(sequence))
