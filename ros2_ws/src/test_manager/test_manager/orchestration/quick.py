"""A quick single-case campaign on one scenario file, without a campaign file.

``run_campaign.py --scenario FILE [--sweep NAME[=LOW:STEP:HIGH] ...] [--budget N]``
writes the campaign below (``quick_campaign``) into the run folder, so the
run folder is an ordinary one (resume, report):

- one case, named like the scenario, over the file (by its absolute path);
- the three built-in requirements (safety, mission, colreg), shared mode,
  seed 0;
- the default campaign's claim: its ``gp`` block, copied as it is (for
  ``campaigns/default.yaml``: δ = 0.01, the scale calibrated, the resolution
  covered), so that a quick campaign's Verified claims what the default
  campaign's does, and the run folder keeps the settings it ran with;
- every ``--sweep`` parameter over its grid; ``--sweep NAME`` alone sweeps
  the declared range in ``DEFAULT_INTERVALS`` steps; without any
  ``--sweep``, the scenario's first declared parameter that way;
- GP length scales by the rule ``(high - low) / LENGTH_SCALE_DIVISOR``
  (the paper's Case 2 uses exactly range/20 for both parameters), in the
  parameter's declared unit; every other parameter at its default;
- the default campaign's budget unless ``--budget`` says otherwise (covering
  the resolution needs at least
  :func:`~test_manager.search.certificate.simulation_floor` simulations: 13 on
  one parameter at the default 40 steps, 169 on two).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from vessel_sim.core import ScenarioError, load_scenario_file
from vessel_sim.core.strict_yaml import as_typed, load_strict_yaml, shown

from ..search.campaign import load_campaign
from ..search.case import CampaignError, CaseDefinition, ParameterRange

REQUIREMENTS = ("safety", "mission", "colreg")
DEFAULT_INTERVALS = 40
LENGTH_SCALE_DIVISOR = 20.0


def _number(text: str, part: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise CampaignError(where, f"{part} {shown(text)} is not a number") from None
    if not math.isfinite(value):
        raise CampaignError(where, f"{part} must be a finite number, got {as_typed(text)}")
    return value


def _sweep(option: str, declared: dict) -> tuple[str, ParameterRange]:
    """One ``--sweep`` value as (name, its grid); a bad one raises CampaignError naming
    the option as typed (the campaign it makes would name keys the user never wrote)."""
    name, sep, grid = option.partition("=")
    where = f"--sweep {as_typed(option)}"
    if name not in declared:
        raise CampaignError(where, f"{shown(name)} is not a parameter of the scenario; its "
                                   f"parameters: {', '.join(declared) or 'none'}")
    parameter = declared[name]
    if sep:
        parts = grid.split(":")
        if len(parts) != 3:
            raise CampaignError(where, "expected NAME=LOW:STEP:HIGH, e.g. --sweep theta=-160:2:160")
        low, step, high = (_number(text, part, where)
                           for text, part in zip(parts, ("low", "step", "high")))
    else:
        low, high = parameter.minimum, parameter.maximum
        step = (high - low) / DEFAULT_INTERVALS if high > low else 1.0
    length_scale = (high - low) / LENGTH_SCALE_DIVISOR if high > low else 1.0
    try:
        axis = ParameterRange(name=name, low=low, high=high, step=step,
                              length_scale=length_scale, unit=parameter.unit)
    except CampaignError as error:  # error.path is NAME.FIELD
        field = error.path.rpartition(".")[2]
        raise CampaignError(where, f"{field} {error.problem}" if error.problem.startswith(
            "must") else error.problem) from None
    if not parameter.minimum <= low <= high <= parameter.maximum:
        raise CampaignError(where, f"sweeps [{low:g}, {high:g}] but the scenario allows "
                                   f"{parameter.allowed()}")
    return name, axis


def quick_campaign(scenario_file: Path, sweeps: list[str], budget: int | None,
                   default_campaign: Path) -> str:
    """The YAML text of the quick campaign (module docstring), with the claim and the
    budget of ``default_campaign`` (a campaign file); raises CampaignError naming the
    option, or the scenario file's or the default campaign's own error."""
    try:  # its cases are not used, so their scenarios are not read
        default = load_campaign(default_campaign,
                                scenario_resolver=lambda _case, reference: (reference, None))
    except CampaignError as error:  # named by the file: the user did not write it here
        if error.path.startswith(str(default_campaign)):
            raise
        raise CampaignError(str(default_campaign), str(error)) from None
    gp = load_strict_yaml(Path(default_campaign).read_text(encoding="utf-8")).get("gp", {})
    try:
        spec = load_scenario_file(scenario_file)
    except ScenarioError as error:
        raise CampaignError("--scenario", str(error)) from None
    declared = {p.name: p for p in spec.parameters}
    if not declared:
        raise CampaignError("--scenario", f"{scenario_file} declares no parameters; a campaign "
                                          "needs at least one to sweep")
    if budget is not None and budget < 1:
        raise CampaignError("--budget", f"must be >= 1, got {budget}")
    axes: dict[str, ParameterRange] = {}
    for option in sweeps or [next(iter(declared))]:
        name, axis = _sweep(option, declared)
        if name in axes:
            raise CampaignError(f"--sweep {as_typed(option)}", f"{name} is swept twice")
        axes[name] = axis
    budget = budget if budget is not None else default.budget
    try:
        grid = CaseDefinition(name=spec.name, scenario=spec.name, parameters=tuple(axes.values()),
                              fixed={}, requirements=REQUIREMENTS)
        grid.check_memory(min(budget, grid.n_points))
    except CampaignError as error:  # the grid of every --sweep together is too large
        sweep = " ".join(f"--sweep {as_typed(option)}" for option in sweeps) or "the sweep"
        raise CampaignError(sweep, error.problem) from None
    # JSON is YAML: every value is written exactly (floats by repr) and quoted safely.
    parameters = {name: {"low": axis.low, "high": axis.high, "step": axis.step,
                         "length_scale": axis.length_scale, "unit": axis.unit}
                  for name, axis in axes.items()}
    case = {"name": spec.name, "scenario": str(Path(scenario_file).resolve()),
            "parameters": parameters}
    return "\n".join([
        f"# A quick campaign written by run_campaign.py --scenario {scenario_file};",
        f"# its gp settings (the claim a Verified makes) are those of {default_campaign}",
        f"campaign: {json.dumps('quick-' + spec.name)}",
        "mode: shared",
        "seed: 0",
        f"budget: {budget}",
        f"gp: {json.dumps(gp, ensure_ascii=False)}",
        f"requirements: {json.dumps(list(REQUIREMENTS))}",
        f"cases: [{json.dumps(case)}]", ""])
