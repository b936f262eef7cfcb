"""Campaign files shared by the tests, as YAML text.

:func:`campaign` writes a campaign over cases made with :func:`case` (or
:func:`radial`, the paper's Case 1 swept in theta); its requirements are
built-in names or a user requirement such as :data:`WIDE_BERTH`. The text
has one key per line (``budget: 5``, ``seed: 1``), so a test can vary a
campaign with ``str.replace``.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

#: A user requirement that close encounters violate: 400 m from every target.
WIDE_BERTH = """\
name: wide_berth
formula: "always (d >= 400)"
normalization: {d: 100}"""


def sweep(low: float, high: float, step: float, length_scale: float, unit: str) -> str:
    """A swept parameter's grid and length scale, in ``unit``."""
    return (f"{{low: {low:g}, high: {high:g}, step: {step:g}, "
            f"length_scale: {length_scale:g}, unit: {unit}}}")


def case(name: str, scenario: str, parameters: Mapping[str, str],
         fixed: Mapping[str, float] | None = None) -> str:
    """A case of ``scenario``: ``parameters`` maps a name to its :func:`sweep`, ``fixed``
    the scenario parameters held at a value."""
    lines = [f"  - name: {name}", f"    scenario: {scenario}", "    parameters:",
             *(f"      {parameter}: {grid}" for parameter, grid in parameters.items())]
    if fixed:
        lines.append("    fixed: {" + ", ".join(f"{k}: {v:g}" for k, v in fixed.items()) + "}")
    return "\n".join(lines) + "\n"


def radial(low: float, high: float, step: float, length_scale: float, *,
           fixed: Mapping[str, float] | None = None, name: str = "radial") -> str:
    """A case of the paper's Case 1 (``case1_radial``) sweeping theta [deg]."""
    return case(name, "case1_radial", {"theta": sweep(low, high, step, length_scale, "deg")},
                fixed)


def campaign(name: str, *, budget: int, cases: Sequence[str],
             requirements: Sequence[str] = ("safety", "mission"), seed: int | None = 1,
             mode: str | None = None, gp: Sequence[str] = ()) -> str:
    """The campaign ``name``; ``gp`` the lines of its gp block (e.g.
    ``"validation_gate: true"``); ``seed`` and ``mode`` None for the defaults."""
    lines = [f"campaign: {name}", *([f"mode: {mode}"] if mode else []),
             *([f"seed: {seed}"] if seed is not None else []), f"budget: {budget}",
             *(["gp:", *(f"  {line}" for line in gp)] if gp else [])]
    if all("\n" not in r for r in requirements):
        lines.append(f"requirements: [{', '.join(requirements)}]")
    else:
        lines.append("requirements:")
        for requirement in requirements:
            first, *rest = requirement.split("\n")
            lines += [f"  - {first}", *(f"    {line}" for line in rest)]
    return "\n".join([*lines, "cases:"]) + "\n" + "".join(cases)
