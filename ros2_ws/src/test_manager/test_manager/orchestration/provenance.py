"""What produced a run folder's observations: the CA system and the bench, identified.

Every new run folder gets ``provenance.json``::

    {"provenance": 1, "ca": "bcmpc@sha256:…" | "external:<your version>" | null,
     "bench": "sha256:…", "scenarios": {name: "sha256:…"},
     "warm_start": {"source", "runs", "ca"} | null}

- ``ca`` identifies the CA system under test. The built-in node (``--ca
  bcmpc``, or a variant ``bcmpc:NAME``) is ``<ca>@<digest>``, the digest a
  SHA-256 over the Python sources of the ``bcmpc_ca`` package, so any code
  change is a new version. An external node is identified by what the user
  states with ``--ca-version`` (``external:<text>``); without it, it is
  unknown (null).
- ``bench`` is the same digest over the simulator's and the monitor's
  sources (``vessel_sim``, ``stl_monitor``): the code that turns a
  scenario and a requirement into robustness;
- ``scenarios`` the SHA-256 of each scenario file the campaign's cases use
  (a file the campaign names, or the scenario library's
  ``scenarios/…/<name>.yaml``).

A warm start (``run_campaign.py --warm-start RUN_DIR``) reuses an earlier
campaign's observations. That is valid only when they are the observations
the new campaign would make itself, so :func:`check_warm_start` refuses it
unless the CA identity is known and equal, the bench digest is equal, the
simulator settings (``sim``) are equal, and it gives the scenarios whose
files are identical in both; what else must hold for an observation to be
taken over (same complete scenario parameters, same requirement
definition) is ``runs/warm_start.py``'s. A resume is refused under another
CA, bench or scenario file than the folder's.
"""
from __future__ import annotations

import hashlib
import importlib.util
import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from ..search.campaign import CampaignConfig

PROVENANCE_FILE = "provenance.json"
PROVENANCE_VERSION = 1


class WarmStartError(ValueError):
    """A warm start would mix observations of different systems; the message says which."""


@dataclass(frozen=True)
class Provenance:
    ca: str | None
    bench: str
    scenarios: dict[str, str]
    warm_start: dict[str, Any] | None = None


def source_digest(*packages: str) -> str:
    """``sha256:<hex>`` over the ``.py`` files of ``packages`` (paths and contents)."""
    digest = hashlib.sha256()
    for package in packages:
        spec = importlib.util.find_spec(package)
        if spec is None or not spec.submodule_search_locations:
            raise WarmStartError(f"package {package!r} is not installed")
        root = Path(next(iter(spec.submodule_search_locations)))
        for path in sorted(root.rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            digest.update(f"{package}/{path.relative_to(root).as_posix()}\0".encode())
            digest.update(path.read_bytes())
    return f"sha256:{digest.hexdigest()}"


def ca_identity(ca: str, version: str | None) -> str | None:
    """The identity of the CA system ``--ca ca`` (module docstring)."""
    if ca == "external":
        return f"external:{version}" if version else None
    return f"{ca}@{source_digest('bcmpc_ca')}"


def current(ca: str, version: str | None, config: CampaignConfig) -> Provenance:
    """The provenance of ``config`` run now with ``--ca ca`` (``--ca-version version``)."""
    from vessel_sim.core import SCENARIOS

    scenarios = {case.scenario: "sha256:" + hashlib.sha256(
        SCENARIOS.path(case.scenario).read_bytes() if case.scenario_text is None
        else case.scenario_text.encode("utf-8")).hexdigest() for case in config.cases}
    return Provenance(ca=ca_identity(ca, version),
                      bench=source_digest("vessel_sim", "stl_monitor"), scenarios=scenarios)


def write_provenance(run_dir: Path, provenance: Provenance) -> None:
    """Write ``run_dir/provenance.json`` whole (temporary name, then rename)."""
    path = Path(run_dir) / PROVENANCE_FILE
    partial = path.with_name(PROVENANCE_FILE + ".partial")
    partial.write_text(json.dumps({"provenance": PROVENANCE_VERSION, **asdict(provenance)},
                                  indent=2) + "\n", encoding="utf-8")
    os.replace(partial, path)


def read_provenance(run_dir: Path) -> Provenance | None:
    """The run folder's provenance, or None for a folder made before it was recorded."""
    path = Path(run_dir) / PROVENANCE_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        return Provenance(ca=data["ca"], bench=data["bench"], scenarios=data["scenarios"],
                          warm_start=data["warm_start"])
    except (ValueError, KeyError, TypeError) as error:
        raise WarmStartError(f"{path}: is not a provenance record ({error})") from None


def check_warm_start(source: Path, source_config: CampaignConfig, config: CampaignConfig,
                     provenance: Provenance) -> set[str]:
    """Raise :class:`WarmStartError` unless ``source``'s observations may seed ``config``;
    the scenarios whose files are the same in both."""
    theirs = read_provenance(source)
    if theirs is None:
        raise WarmStartError(f"--warm-start {source}: the folder records no CA version "
                             f"({PROVENANCE_FILE} is missing), so its observations cannot be "
                             "shown to come from the CA system under test")
    if provenance.ca is None or theirs.ca is None:
        raise WarmStartError(f"--warm-start {source}: the CA version is unknown (an external "
                             "CA node needs --ca-version, in both campaigns)")
    if theirs.ca != provenance.ca:
        raise WarmStartError(f"--warm-start {source}: its observations are of CA {theirs.ca}, "
                             f"this campaign tests {provenance.ca}; a warm start needs the very "
                             "same CA system and version")
    if theirs.bench != provenance.bench:
        raise WarmStartError(f"--warm-start {source}: it was simulated and scored by other "
                             f"simulator/monitor code ({theirs.bench}, now {provenance.bench})")
    if source_config.sim != config.sim:
        raise WarmStartError(f"--warm-start {source}: its simulator settings {source_config.sim}"
                             f" differ from this campaign's {config.sim}")
    return {name for name, digest in provenance.scenarios.items()
            if theirs.scenarios.get(name) == digest}


__all__ = ["PROVENANCE_FILE", "Provenance", "WarmStartError", "ca_identity",
           "check_warm_start", "current", "read_provenance", "source_digest",
           "write_provenance"]
