"""The CI gate: which verdicts fail a campaign, and the exit codes of ``run_campaign.py``.

A CI job needs to tell four outcomes apart, so each has its own exit code:

=====  ================================================================
code   meaning
=====  ================================================================
0      the campaign finished and no verdict is in the ``--fail-on`` set
1      the campaign finished and a verdict fails the gate: the CA system
       under test failed (e.g. a FALSIFIED requirement)
2      bad input: a campaign file, option or run folder was refused
       before anything ran (nothing written, or nothing changed)
3      the bench broke: a node kept crashing, the run folder cannot be
       written, the report cannot be made; no verdict about the CA system
130    interrupted (SIGINT / SIGTERM); a partial report was written
=====  ================================================================

The gate is a set of verdict names (``--fail-on falsified,inconclusive``);
the default fails on FALSIFIED only, as a test runner fails on a failed
test. ``--fail-on none`` accepts every verdict (exploration, not CI).
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

EXIT_OK = 0
EXIT_GATE_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_BENCH_ERROR = 3
EXIT_INTERRUPTED = 130

#: Verdicts a gate may fail on (VERIFIED always passes, RUNNING is no verdict).
GATEABLE = ("FALSIFIED", "INCONCLUSIVE")
DEFAULT_FAIL_ON = frozenset({"FALSIFIED"})


class GateError(ValueError):
    """A ``--fail-on`` value names no gateable verdict."""


def parse_fail_on(text: str) -> frozenset[str]:
    """``"falsified,inconclusive"`` -> ``{"FALSIFIED", "INCONCLUSIVE"}``; ``"none"`` -> empty."""
    names = [part.strip().upper() for part in text.split(",")]
    if names == ["NONE"]:
        return frozenset()
    unknown = [name for name in names if name not in GATEABLE]
    if unknown or not names:
        raise GateError(f"--fail-on {text!r}: {', '.join(unknown) or 'empty'} is not a verdict "
                        f"to fail on; use a comma-separated subset of "
                        f"{', '.join(v.lower() for v in GATEABLE)}, or none")
    return frozenset(names)


def format_fail_on(fail_on: Iterable[str]) -> str:
    """The ``--fail-on`` spelling of a gate (``none`` when empty)."""
    names = [v.lower() for v in GATEABLE if v in set(fail_on)]
    return ",".join(names) or "none"


def gate_failures(entries: Sequence[Mapping[str, Any]], fail_on: Iterable[str]
                  ) -> list[Mapping[str, Any]]:
    """The summary entries (``summary.json`` ``entries``) whose verdict fails the gate."""
    gate = set(fail_on)
    return [entry for entry in entries if entry["verdict"] in gate]


def exit_code(summary: Mapping[str, Any], fail_on: Iterable[str]) -> int:
    """The exit code of a finished campaign: 0, or 1 when a verdict fails the gate."""
    return EXIT_GATE_FAILED if gate_failures(summary["entries"], fail_on) else EXIT_OK


__all__ = ["DEFAULT_FAIL_ON", "EXIT_BAD_INPUT", "EXIT_BENCH_ERROR", "EXIT_GATE_FAILED",
           "EXIT_INTERRUPTED", "EXIT_OK", "GATEABLE", "GateError", "exit_code",
           "format_fail_on", "gate_failures", "parse_fail_on"]
