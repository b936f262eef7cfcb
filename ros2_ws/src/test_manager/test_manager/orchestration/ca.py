"""The CA system under test: the built-in BC-MPC, one of its flawed variants, or the user's.

A CA choice is a string: ``bcmpc`` (the built-in BC-MPC), ``bcmpc:<variant>``
(it with one known flaw, ``bcmpc_ca.core.variants``, e.g.
``bcmpc:late_reaction``) or ``external`` (a CA node the user starts
themselves; DDS backend only). A verdict is about the CA system that was
tested, so the choice is recorded with every run: in its MCAP metadata,
in the run folder (the ``ca`` identity of ``provenance.json``, so that a
resumed campaign cannot mix CA systems; ``summary.json`` and ``report.md``)
and in ground-truth files.
"""
from __future__ import annotations

from pathlib import Path

from bcmpc_ca.core.variants import UNFLAWED, VARIANTS

from ..runs.run_folder import RunFolder

BCMPC = "bcmpc"
EXTERNAL = "external"


class CAChoiceError(ValueError):
    """A CA choice that names no known CA system."""


def known_choices() -> tuple[str, ...]:
    """Every valid CA choice, the built-in BC-MPC first."""
    return (BCMPC, *(f"{BCMPC}:{name}" for name in VARIANTS), EXTERNAL)


def check_ca(ca: object) -> str:
    """``ca`` if it is a known CA choice, else :class:`CAChoiceError` listing the known ones."""
    if ca not in known_choices():
        raise CAChoiceError(f"unknown CA system {ca!r}; known: {', '.join(known_choices())}")
    return str(ca)


def bcmpc_variant(ca: str) -> str:
    """The BC-MPC variant of a built-in CA choice (``UNFLAWED`` for ``bcmpc``)."""
    if check_ca(ca) == EXTERNAL:
        raise CAChoiceError("the external CA system runs as the user's own node; it cannot "
                            "be run in-process (use the DDS backend)")
    return UNFLAWED if ca == BCMPC else ca.split(":", 1)[1]


def describe(ca: str) -> str:
    """One line for reports: what CA system ``ca`` is."""
    if check_ca(ca) == EXTERNAL:
        return "external: the user's own CA node"
    variant = bcmpc_variant(ca)
    if variant == UNFLAWED:
        return "bcmpc: the built-in BC-MPC"
    return f"{ca}: the built-in BC-MPC with a known flaw: {VARIANTS[variant].flaw}"


def recorded_ca(run_dir: Path) -> str | None:
    """The CA choice whose runs ``run_dir`` holds, read from its provenance record
    (``runs/run_folder.py``); None for a folder made before provenance was recorded."""
    folder = RunFolder(run_dir)
    provenance = folder.read_provenance()
    if provenance is None:
        return None
    # Only an external node without --ca-version has no identity (ca_identity).
    identity = provenance.ca or EXTERNAL
    choice = EXTERNAL if identity.startswith(f"{EXTERNAL}:") else identity.split("@", 1)[0]
    try:
        return check_ca(choice)
    except CAChoiceError as error:
        raise CAChoiceError(f"{folder.provenance}: {error}") from None
