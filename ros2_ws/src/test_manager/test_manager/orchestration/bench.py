"""The campaign loader and scenario parameters of *this* bench.

``campaign.py`` validates a campaign's structure without knowing the
simulator or the monitor. Here the two are plugged in: a case's scenario
must be registered in ``vessel_sim.core.SCENARIOS`` with every swept and
fixed parameter declared and inside its range; every requirement must be a
built-in of ``stl_monitor`` or a user formula that parses over the
monitor's signals; the ``sim`` block must make the engine's own
``SimConfig``; and no case may test a requirement whose temporal horizon
(``stl_monitor.core.formula.temporal_horizon``) is longer than the case's
runs, whose windows would then be empty. Errors name the key path of the
campaign file.

The scenario is built at every corner of the swept box (2^k corners for k
swept parameters, at most ``MAX_CORNER_PARAMETERS`` of them), so its own
checks (start geometry, consistency rules) run before any simulation.
"""
from __future__ import annotations

import itertools
from collections.abc import Mapping
from pathlib import Path

from stl_monitor.core.formula import temporal_horizon
from stl_monitor.core.requirements import Requirement, requirement_from_spec
from vessel_sim.core import SCENARIOS, ParamsError, Scenario, ScenarioError, SimConfig

from ..search.campaign import CampaignConfig, RequirementSpec, SimSettings, load_campaign
from ..search.case import CampaignError, CaseDefinition

#: Most swept parameters whose 2^k box corners are all built before a campaign.
MAX_CORNER_PARAMETERS = 10


def _corner_scenarios(case: CaseDefinition) -> list[Scenario]:
    """The case's scenarios at every corner of its swept box; raises
    ScenarioError unless the scenario and parameters exist and fit."""
    spec = SCENARIOS.get(case.scenario)
    if spec is None:
        raise ScenarioError(f"unknown scenario {case.scenario!r}; known scenarios: "
                            f"{', '.join(sorted(SCENARIOS))}")
    for parameter in case.parameters:
        if parameter.name in case.fixed:
            raise ScenarioError(f"parameter {parameter.name!r} is both swept and fixed")
    declared = {p.name: p for p in spec.parameters}
    lowest = spec.with_defaults({**case.fixed, **{p.name: p.low for p in case.parameters}})
    for parameter in case.parameters:
        allowed = declared[parameter.name]
        if not allowed.minimum <= parameter.low <= parameter.high <= allowed.maximum:
            raise ScenarioError(
                f"parameter {parameter.name!r} sweeps [{parameter.low:g}, "
                f"{parameter.high:g}] but scenario {case.scenario!r} allows "
                f"{allowed.allowed()}")
    if len(case.parameters) > MAX_CORNER_PARAMETERS:
        raise ScenarioError(
            f"the case sweeps {len(case.parameters)} parameters; the scenario is checked at "
            f"every corner of the swept box, 2^{len(case.parameters)} = "
            f"{2 ** len(case.parameters):,} of them, and at most {MAX_CORNER_PARAMETERS} "
            f"parameters ({2 ** MAX_CORNER_PARAMETERS:,} corners) are allowed; fix the others")
    spec.validate(lowest)  # the fixed values' ranges
    names = [p.name for p in case.parameters]
    scenarios = []
    for corner in itertools.product(*((p.low, p.high) for p in case.parameters)):
        swept = dict(zip(names, corner))
        try:
            scenarios.append(spec.make(spec.with_defaults({**case.fixed, **swept})))
        except ScenarioError as error:  # the scenario's own rules
            at = ", ".join(f"{name} = {value:g}" for name, value in swept.items())
            raise ScenarioError(f"at the corner {at} of the swept box: {error}") from None
    return scenarios


def check_scenario(case: CaseDefinition) -> None:
    """Raise ScenarioError unless the case's scenario and parameters exist and fit."""
    _corner_scenarios(case)


def _requirement(spec: RequirementSpec) -> Requirement:
    return requirement_from_spec(spec.name, spec.formula, dict(spec.normalization),
                                 spec.per_obstacle)


def check_requirement(spec: RequirementSpec) -> None:
    """Raise unless the requirement is a built-in or a valid user formula."""
    _requirement(spec)


def check_sim(settings: SimSettings) -> None:
    """Raise CampaignError (path: the offending key) unless the engine accepts the timing."""
    try:
        SimConfig(sample_period=settings.sample_period, ca_period=settings.ca_period)
    except ParamsError as error:
        raise CampaignError(error.field or "", str(error)) from None


def check_horizons(config: CampaignConfig) -> None:
    """Raise CampaignError for a case whose runs are shorter than the temporal
    horizon of a requirement it tests (the shortest corner of the box counts)."""
    for index, case in enumerate(config.cases):
        shortest = min(_corner_scenarios(case), key=lambda scenario: scenario.duration)
        for name in case.requirements:
            horizon = temporal_horizon(_requirement(config.requirement(name)).formula)
            if horizon > shortest.duration:
                raise CampaignError(
                    f"cases[{index}]",
                    f"requirement {name!r} looks {horizon:g} s ahead (its temporal horizon), "
                    f"but case {case.name!r} runs only {shortest.duration:g} s, so a window "
                    "would be empty in every run; shorten the requirement's windows or give "
                    "the case a longer duration")


def load_bench_campaign(path: str | Path) -> CampaignConfig:
    """Load and fully validate a campaign file for this bench."""
    try:
        config = load_campaign(path, scenario_validator=check_scenario,
                               requirement_validator=check_requirement, sim_validator=check_sim)
    except RecursionError:
        # PyYAML's parser and constructor recurse once per nesting level.
        raise CampaignError(str(path), "is nested too deeply to be a campaign (YAML "
                                       "nesting beyond Python's recursion limit)") from None
    check_horizons(config)
    return config


def complete_parameters(scenario: str, parameters: Mapping[str, float]) -> dict[str, float]:
    """Every parameter of ``scenario``: ``parameters`` over the declared defaults."""
    return SCENARIOS[scenario].with_defaults(parameters)


def requirement_specs(config: CampaignConfig) -> list[object]:
    """The campaign's requirements as the monitor's JSON parameter: names for
    built-ins, objects for user formulas."""
    return [spec.name if spec.formula is None else
            {"name": spec.name, "formula": spec.formula,
             "normalization": dict(spec.normalization), "per_obstacle": spec.per_obstacle}
            for spec in config.requirements]
