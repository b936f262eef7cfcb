"""The CA system under test: the built-in BC-MPC, one of its flawed variants, or the user's.

A CA choice is a string: ``bcmpc`` (the built-in BC-MPC), ``bcmpc:<variant>``
(it with one known flaw, ``bcmpc_ca.core.variants``, e.g.
``bcmpc:late_reaction``) or ``external`` (a CA node the user starts
themselves; DDS backend only). A verdict is about the CA system that was
tested, so the choice is recorded with every run: in its MCAP metadata,
in the run folder (``ca.json``, so that a resumed campaign cannot mix CA
systems; ``summary.json`` and ``report.md``) and in ground-truth files.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from bcmpc_ca.core.variants import UNFLAWED, VARIANTS

BCMPC = "bcmpc"
EXTERNAL = "external"
CA_RECORD = "ca.json"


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


def record_ca(run_dir: Path, ca: str) -> None:
    """Write ``<run_dir>/ca.json`` (atomically): the CA system a run folder's runs are of."""
    path = Path(run_dir) / CA_RECORD
    partial = path.with_name(CA_RECORD + ".partial")
    partial.write_text(json.dumps({"ca": check_ca(ca)}) + "\n", encoding="utf-8")
    os.replace(partial, path)


def recorded_ca(run_dir: Path) -> str | None:
    """The CA system recorded in ``run_dir`` by :func:`record_ca`, None if there is no record."""
    path = Path(run_dir) / CA_RECORD
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise CAChoiceError(f"{path}: cannot be read as a CA record ({error})") from None
    if not isinstance(data, dict) or set(data) != {"ca"}:
        raise CAChoiceError(f'{path}: a CA record is {{"ca": <choice>}}, got {data!r}')
    try:
        return check_ca(data["ca"])
    except CAChoiceError as error:
        raise CAChoiceError(f"{path}: {error}") from None
