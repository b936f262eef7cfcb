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
from pathlib import Path

from vessel_sim.core import ScenarioError, load_scenario_file
from vessel_sim.core.strict_yaml import load_strict_yaml

from ..search.campaign import load_campaign
from ..search.case import CampaignError

REQUIREMENTS = ("safety", "mission", "colreg")
DEFAULT_INTERVALS = 40
LENGTH_SCALE_DIVISOR = 20.0


def _number(text: str, option: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise CampaignError(option, f"{text!r} is not a number") from None


def _sweep(option: str, declared: dict) -> tuple[str, dict[str, object]]:
    """One ``--sweep`` value as (name, range mapping of the campaign schema)."""
    name, sep, grid = option.partition("=")
    where = f"--sweep {option!r}"
    if name not in declared:
        raise CampaignError(where, f"{name!r} is not a parameter of the scenario; its "
                                   f"parameters: {', '.join(declared) or 'none'}")
    parameter = declared[name]
    if sep:
        parts = grid.split(":")
        if len(parts) != 3:
            raise CampaignError(where, "expected NAME=LOW:STEP:HIGH, e.g. --sweep theta=-160:2:160")
        low, step, high = (_number(part, where) for part in parts)
    else:
        low, high = parameter.minimum, parameter.maximum
        step = (high - low) / DEFAULT_INTERVALS if high > low else 1.0
    length_scale = (high - low) / LENGTH_SCALE_DIVISOR if high > low else 1.0
    return name, {"low": low, "high": high, "step": step, "length_scale": length_scale,
                  "unit": parameter.unit}


def quick_campaign(scenario_file: Path, sweeps: list[str], budget: int | None,
                   default_campaign: Path) -> str:
    """The YAML text of the quick campaign (module docstring), with the claim and the
    budget of ``default_campaign`` (a campaign file); raises CampaignError naming the
    option, or the scenario file's or the default campaign's own error."""
    default = load_campaign(default_campaign)  # refused here, with its key path, if bad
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
    parameters: dict[str, dict[str, object]] = {}
    for option in sweeps or [next(iter(declared))]:
        name, grid = _sweep(option, declared)
        if name in parameters:
            raise CampaignError(f"--sweep {option!r}", f"{name} is swept twice")
        parameters[name] = grid
    # JSON is YAML: every value is written exactly (floats by repr) and quoted safely.
    case = {"name": spec.name, "scenario": str(Path(scenario_file).resolve()),
            "parameters": parameters}
    return "\n".join([
        f"# A quick campaign written by run_campaign.py --scenario {scenario_file};",
        f"# its gp settings (the claim a Verified makes) are those of {default_campaign}",
        f"campaign: {json.dumps('quick-' + spec.name)}",
        "mode: shared",
        "seed: 0",
        f"budget: {budget if budget is not None else default.budget}",
        f"gp: {json.dumps(gp, ensure_ascii=False)}",
        f"requirements: {json.dumps(list(REQUIREMENTS))}",
        f"cases: [{json.dumps(case)}]", ""])
