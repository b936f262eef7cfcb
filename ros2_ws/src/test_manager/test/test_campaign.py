"""Campaign YAML: the example files load; bad input names its key path."""
import copy
import os
from pathlib import Path

import pytest
import yaml

from test_manager.search.campaign import RequirementSpec, load_campaign, parse_campaign
from test_manager.search.case import CampaignError, CaseDefinition
from test_manager.search.campaign_search import CampaignSearch
from test_manager.search.claims import (CalibratedScale, CoverResolution, FixedMultiplier,
                                        StatedDelta)
from test_manager.search.verifier import GPSettings

CAMPAIGNS = Path(__file__).resolve().parents[4] / "campaigns"
SCENARIO_PARAMETERS = {"case1_radial": {"theta": "deg"},
                       "case2_headon_maneuver": {"theta": "deg", "obstacle_speed": "m/s"}}
BUILT_IN = ("safety", "mission", "colreg")


def scenario_validator(case: CaseDefinition) -> None:
    """Stands in for the simulator's check of scenario names, parameters and units."""
    declared = SCENARIO_PARAMETERS[case.scenario]  # KeyError for an unknown scenario
    given = {p.name: p.unit for p in case.parameters}
    if given.keys() | case.fixed.keys() != declared.keys():
        raise ValueError(f"parameters {sorted(given | case.fixed)} != {sorted(declared)}")
    for name, unit in given.items():
        if unit != declared[name]:
            raise ValueError(f"{name} is in {declared[name]}, not {unit}")


def requirement_validator(spec: RequirementSpec) -> None:
    if spec.formula is None and spec.name not in BUILT_IN:
        raise LookupError(f"no built-in requirement {spec.name!r}")


def load(name):
    return load_campaign(CAMPAIGNS / name, scenario_validator=scenario_validator,
                         requirement_validator=requirement_validator)


def test_default_campaign_loads():
    config = load("default.yaml")
    assert config.name == "default" and config.mode == "shared" and config.budget == 300
    assert config.gp == GPSettings(n_seed=1, kappa=2, sigma=0.5, sigma_n=0.02,
                                   confidence=StatedDelta(0.01), scale=CalibratedScale(),
                                   checks=(CoverResolution(),))
    assert [r.name for r in config.requirements] == list(BUILT_IN)
    (case,) = config.cases
    assert (case.name, case.scenario, case.names, case.n_points) == ("case1", "case1_radial", ("theta",), 321)
    assert case.grid[0, 0] == -160.0 and case.grid[-1, 0] == 160.0
    assert case.requirements == BUILT_IN
    search = config.build_search()
    assert isinstance(search, CampaignSearch) and search.ask().run_key == "case1"


def test_paper_case_study_loads_with_table_4_hyperparameters():
    config = load("paper_case_study.yaml")
    assert config.mode == "separate" and config.budget == 3000
    case1, case2 = config.cases
    assert case1.n_points == 321 and list(case1.length_scales) == [10.0]
    assert case2.scenario == "case2_headon_maneuver" and case2.names == ("theta", "obstacle_speed")
    assert case2.shape == (61, 41) and case2.n_points == 2501
    assert list(case2.length_scales) == [6.0, 2.0]
    assert [p.unit for p in case2.parameters] == ["deg", "m/s"]
    assert (config.gp.confidence, config.gp.kappa, config.gp.sigma, config.gp.sigma_n) == \
        (FixedMultiplier(3), 2, 0.5, 0.02)
    assert config.build_search().ask().run_key == "case1/safety"


def test_fingerprint_ignores_formatting_but_not_settings(tmp_path):
    original = load("default.yaml")
    data = yaml.safe_load((CAMPAIGNS / "default.yaml").read_text())
    reordered = dict(reversed(list(data.items())))
    reordered["gp"] = {**data["gp"], "sigma": 0.5, "kappa": 2.0}  # 2 and 2.0 are one value
    path = tmp_path / "same.yaml"
    path.write_text(yaml.safe_dump(reordered, default_flow_style=True))
    assert load_campaign(path).fingerprint() == original.fingerprint()
    assert original.fingerprint() == load("default.yaml").fingerprint()
    assert original.fingerprint().startswith("sha256:")
    changed = copy.deepcopy(data)
    changed["cases"][0]["parameters"]["theta"]["length_scale"] = 9
    assert parse_campaign(changed).fingerprint() != original.fingerprint()
    defaulted = {k: v for k, v in data.items() if k not in ("gp", "sim")}
    # gp and sim spelled out with the defaults == gp and sim left out
    assert parse_campaign({**defaulted, "seed": 1, "gp": {
        "confidence": {"delta": 0.01}, "calibrate_sigma": True,
        "cover_resolution": True}}).fingerprint() == original.fingerprint()


def base():
    return {
        "campaign": "t", "mode": "shared", "seed": 0, "budget": 300,
        "gp": {"n_seed": 1, "variance": "latent"},
        "requirements": ["safety", "mission"],
        "sim": {"sample_period": 0.5, "ca_period": 1.0, "ca_timeout": 10.0},
        "cases": [
            {"name": "case1", "scenario": "case1_radial",
             "parameters": {"theta": {"low": -160, "high": 160, "step": 1, "length_scale": 10, "unit": "deg"}}},
            {"name": "case2", "scenario": "case2_headon_maneuver",
             "parameters": {"theta": {"low": -60, "high": 60, "step": 2, "length_scale": 6, "unit": "deg"},
                            "obstacle_speed": {"low": 0, "high": 20, "step": 0.5, "length_scale": 2, "unit": "m/s"}},
             "fixed": {}},
        ],
    }


def theta(config, index=1):
    return config["cases"][index]["parameters"]["theta"]


BAD = {
    "unknown top-level key": (lambda c: c.update(budgett=3), "budgett: unknown key"),
    "unknown range key": (lambda c: theta(c).update(stepp=1), "cases[1].parameters.theta.stepp: unknown key"),
    "unknown gp key": (lambda c: c["gp"].update(noise_std=0.1), "gp.noise_std: unknown key"),
    "missing key": (lambda c: c["cases"][0].pop("scenario"), "cases[0].scenario: is required"),
    "missing range key": (lambda c: theta(c).pop("unit"), "cases[1].parameters.theta.unit: is required"),
    "string budget": (lambda c: c.update(budget="300"), "budget: must be an integer, got str"),
    "float budget": (lambda c: c.update(budget=300.0), "budget: must be an integer, got float"),
    "bool is not a number": (lambda c: c["gp"].update(sigma=True), "gp.sigma: must be a number, got bool"),
    "bool is not an integer": (lambda c: c.update(seed=True), "seed: must be an integer, got bool"),
    "number is not a bool": (lambda c: c["gp"].update(fit_hyperparameters=1),
                             "gp.fit_hyperparameters: must be true or false"),
    "string step": (lambda c: theta(c).update(step="two"), "cases[1].parameters.theta.step: must be a number"),
    "yaml 1.1 exponent": (lambda c: theta(c).update(length_scale="1e1"), "write e.g. 1.0e3"),
    "empty requirements": (lambda c: c.update(requirements=[]), "requirements: must not be empty"),
    "empty cases": (lambda c: c.update(cases=[]), "cases: must not be empty"),
    "empty parameters": (lambda c: c["cases"][0].update(parameters={}), "cases[0].parameters: must be a non-empty mapping"),
    "empty range": (lambda c: theta(c).update(low=70, high=60), "cases[1].parameters.theta.high: must be >= low (70)"),
    "negative step": (lambda c: theta(c).update(step=-1), "cases[1].parameters.theta.step: must be > 0, got -1"),
    "zero step": (lambda c: theta(c).update(step=0), "cases[1].parameters.theta.step: must be > 0, got 0"),
    "step not dividing": (lambda c: theta(c).update(step=7), "cases[1].parameters.theta.step: high - low = 120"),
    "nan step": (lambda c: theta(c).update(step=float("nan")), "cases[1].parameters.theta.step: must be finite"),
    "inf bound": (lambda c: theta(c).update(high=float("inf")), "cases[1].parameters.theta.high: must be finite"),
    "zero length scale": (lambda c: theta(c).update(length_scale=0), "cases[1].parameters.theta.length_scale: must be > 0"),
    "nan fixed": (lambda c: c["cases"][1].update(fixed={"range": float("nan")}), "cases[1].fixed.range: must be finite"),
    "fixed and swept": (lambda c: c["cases"][1].update(fixed={"obstacle_speed": 3.0}), "cases[1].fixed.obstacle_speed: is also a swept"),
    # With search.method auto (the default) these two are searched on candidates.
    "huge grid": (lambda c: (theta(c, 0).update(step=0.0001), c.update(search={"method": "grid"})),
                  "cases[0].parameters: the grid has 3,200,001 points"),
    "grid too big for the budget": (
        lambda c: (theta(c).update(step=0.25), c["cases"][1]["parameters"]["obstacle_speed"].update(step=0.1),
                   c.update(budget=3000), c.update(search={"method": "grid"})),
        "cases[1].parameters: a search of 3000 observations on 96,681 grid points"),
    "bad mode": (lambda c: c.update(mode="both"), "mode: must be one of shared, separate, got 'both'"),
    "bad variance": (lambda c: c["gp"].update(variance="predictive"), "gp.variance: must be one of latent, observation"),
    "negative kappa": (lambda c: c["gp"].update(kappa=-1), "gp.kappa: must be >= 0, got -1"),
    "n_seed over budget": (lambda c: c.update(budget=3) or c["gp"].update(n_seed=5), "gp.n_seed: must be <= budget (3)"),
    "string period": (lambda c: c["sim"].update(ca_period="1 s"), "sim.ca_period: must be a number"),
    "zero timeout": (lambda c: c["sim"].update(ca_timeout=0), "sim.ca_timeout: must be > 0"),
    "negative batch period": (lambda c: c["sim"].update(truth_batch_period=-1),
                              "sim.truth_batch_period: must be >= 0, got -1"),
    "number for every sample": (lambda c: c["sim"].update(traffic_every_sample=1),
                                "sim.traffic_every_sample: must be true or false"),
    "case block without a file": (lambda c: c["cases"][0].update(perception={}),
                                  "cases[0].perception: needs the case's scenario file text"),
    "duplicate case": (lambda c: c["cases"][1].update(name="case1"), "cases: case 'case1' is defined twice"),
    "duplicate requirement": (lambda c: c.update(requirements=["safety", "safety"]),
                              "requirements: requirement 'safety' is defined twice"),
    "bad campaign name": (lambda c: c.update(campaign="my campaign"), "campaign: must match"),
    "unknown case requirement": (lambda c: c["cases"][0].update(requirements=["comfort"]),
                                 "cases[0].requirements[0]: 'comfort' is not a campaign requirement"),
    "options without formula": (lambda c: c["requirements"].append({"name": "x", "per_obstacle": True}),
                                "requirements[2].per_obstacle: is only allowed with a formula"),
    "empty formula": (lambda c: c["requirements"].append({"name": "x", "formula": " "}),
                      "requirements[2].formula: must be non-empty"),
    "bad normalization": (lambda c: c["requirements"].append({"name": "x", "formula": "always (d > 1)",
                                                              "normalization": {"d": -5}}),
                          "requirements[2].normalization.d: must be > 0"),
    "not a mapping": (lambda c: c["cases"].__setitem__(0, ["case1"]), "cases[0]: must be a mapping, got list"),
    "confidence and n_conf": (lambda c: c["gp"].update(n_conf=3, confidence={"delta": 0.01}),
                              "gp.confidence: give either gp.n_conf or gp.confidence, not both"),
    "confidence without delta": (lambda c: c["gp"].update(confidence={}),
                                 "gp.confidence.delta: is required but missing"),
    "unknown confidence key": (lambda c: c["gp"].update(confidence={"delta": 0.01, "beta": 2}),
                               "gp.confidence.beta: unknown key; allowed here: delta"),
    "confidence not a mapping": (lambda c: c["gp"].update(confidence=0.01),
                                 "gp.confidence: must be a mapping, got float"),
    "delta of 1": (lambda c: c["gp"].update(confidence={"delta": 1}), "gp.confidence.delta: must be < 1"),
    "zero delta": (lambda c: c["gp"].update(confidence={"delta": 0}), "gp.confidence.delta: must be > 0"),
    "string delta": (lambda c: c["gp"].update(confidence={"delta": "1%"}),
                     "gp.confidence.delta: must be a number, got str"),
    "bad gate": (lambda c: c["gp"].update(validation_gate="yes"), "gp.validation_gate: must be true or false"),
    "length scale and resolution": (lambda c: theta(c).update(resolution=4),
                                    "cases[1].parameters.theta: give exactly one of length_scale and resolution"),
    "neither length scale nor resolution": (lambda c: theta(c).pop("length_scale"),
                                            "cases[1].parameters.theta: give exactly one of length_scale and resolution"),
    "zero resolution": (lambda c: theta(c).pop("length_scale") and theta(c).update(resolution=0),
                        "cases[1].parameters.theta.resolution: must be > 0"),
    # Integers beyond float range gave an OverflowError (found by tests/properties).
    "huge integer sigma": (lambda c: c["gp"].update(sigma=10 ** 400),
                           "gp.sigma: must be a finite number, got int 1000000000"),
    "huge integer low": (lambda c: theta(c).update(low=-10 ** 400),
                         "cases[1].parameters.theta.low: must be a finite number"),
    "huge integer fixed": (lambda c: c["cases"][1].update(fixed={"range": 10 ** 309}),
                           "cases[1].fixed.range: must be a finite number"),
    "huge integer normalization": (
        lambda c: c["requirements"].append({"name": "x", "formula": "always (d > 1)",
                                            "normalization": {"d": 10 ** 400}}),
        "requirements[2].normalization.d: must be a finite number"),
    "huge integer period": (lambda c: c["sim"].update(sample_period=10 ** 400),
                            "sim.sample_period: must be a finite number"),
    # Odd keys are quoted in the key path (an empty one gave a message with no path).
    "empty key": (lambda c: c.update({"": 1}), "'': unknown key; allowed here: campaign"),
    "control character key": (lambda c: c["gp"].update({"\x07": 1}), "gp.'\\x07': unknown key"),
    "empty range key": (lambda c: theta(c).update({"": 1}),
                        "cases[1].parameters.theta.'': unknown key"),
    # A range or step count beyond float range raised OverflowError (round(inf)).
    "range beyond float range": (lambda c: theta(c).update(low=-1.7e308, high=1.7e308),
                                 "cases[1].parameters.theta.step: high - low = inf in steps of 2"),
    "subnormal step": (lambda c: theta(c).update(step=5e-324),
                       "cases[1].parameters.theta.step: high - low = 120 in steps of 4.94066e-324 "
                       "is more values than any grid holds"),
    # A step far beyond the range passed the whole-steps check and dropped high from the
    # grid (found by tests/properties).
    "step beyond the range": (lambda c: theta(c).update(low=0, high=1, step=1e9),
                              "cases[1].parameters.theta.step: high - low = 1 is less than one "
                              "step 1e+09: the grid would end at low"),
    "name with a newline": (lambda c: c.update(campaign="t\n"), "campaign: must match"),
    "name too long": (lambda c: c["cases"][0].update(name="c" * 129),
                      "cases[0].name: must match ^[A-Za-z][A-Za-z0-9_-]{0,127}$"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_input_names_the_key(name):
    mutate, message = BAD[name]
    config = base()
    mutate(config)
    with pytest.raises(CampaignError) as error:
        parse_campaign(config)
    assert message in str(error.value)


def test_a_stated_confidence_sets_the_grid_wide_multiplier():
    config = base()
    config["gp"]["confidence"] = {"delta": 0.01}
    parsed = parse_campaign(config)
    assert parsed.gp.confidence == StatedDelta(0.01)
    verifiers = [case.verifiers["safety"] for case in parsed.build_search().cases]
    # c = Φ⁻¹(1 − δ/|P|) for each case's own grid: 321 and 2501 points.
    assert [v.n_conf for v in verifiers] == [pytest.approx(4.0039, abs=1e-4),
                                            pytest.approx(4.4653, abs=1e-4)]
    assert "delta" in parsed.to_dict()["gp"] and "n_conf" not in parsed.to_dict()["gp"]
    assert parsed.fingerprint() != parse_campaign(base()).fingerprint()


def test_the_base_of_the_bad_input_table_is_valid():
    config = parse_campaign(base())
    assert [c.n_points for c in config.cases] == [321, 2501]


@pytest.mark.parametrize("text, message", [
    ("campaign: x\nbudget: 3\nbudget: 4\n", "bad.yaml:3: duplicate key 'budget' (first at line 2)"),
    ("campaign: [unclosed\n", "is not valid YAML"),
    ("- just\n- a list\n", "the campaign must be a mapping"),
    ("campaign: t\nbudget: 3\nrequirements: [safety]\ncases:\n  - name: c\n    scenario: s\n"
     "    parameters: {theta: {low: 0, high: 1, step: .nan, length_scale: 1, unit: deg}}\n",
     "cases[0].parameters.theta.step: must be finite, got nan"),
])
def test_bad_yaml_text_is_refused(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(CampaignError) as error:
        load_campaign(path)
    assert message in str(error.value)


def test_validator_exceptions_become_campaign_errors_with_the_path():
    config = base()
    config["cases"][1]["scenario"] = "case3_overtaking"
    with pytest.raises(CampaignError) as error:
        parse_campaign(config, scenario_validator=scenario_validator)
    assert error.value.path == "cases[1].scenario"
    assert "KeyError" in str(error.value) and "case3_overtaking" in str(error.value)
    config = base()
    theta(config)["unit"] = "rad"
    with pytest.raises(CampaignError, match=r"cases\[1\].scenario: ValueError: theta is in deg, not rad"):
        parse_campaign(config, scenario_validator=scenario_validator)
    config = base()
    config["requirements"].append("comfort")
    with pytest.raises(CampaignError, match=r"requirements\[2\]: LookupError: no built-in requirement 'comfort'"):
        parse_campaign(config, requirement_validator=requirement_validator)


def test_the_sim_block_is_judged_by_the_sim_validator_under_its_key():
    seen = []

    def sim_validator(settings):
        seen.append((settings.sample_period, settings.ca_period))
        raise CampaignError("ca_period", "the simulator cannot run this")

    config = base()
    config["sim"].update(sample_period=0.25, ca_period=0.75)
    assert parse_campaign(config).sim.ca_period == 0.75  # no rule of its own
    with pytest.raises(CampaignError, match=r"^sim\.ca_period: the simulator cannot run this$"):
        parse_campaign(config, sim_validator=sim_validator)
    assert seen == [(0.25, 0.75)]


def test_user_requirement_is_parsed():
    config = base()
    config["requirements"].append({"name": "close_pass", "formula": "always (d >= 20)",
                                   "normalization": {"d": 100}, "per_obstacle": True})
    spec = parse_campaign(config, requirement_validator=requirement_validator).requirement("close_pass")
    assert (spec.formula, dict(spec.normalization), spec.per_obstacle) == ("always (d >= 20)", {"d": 100.0}, True)


def test_per_obstacle_is_left_to_the_monitor_unless_stated():
    config = base()
    config["requirements"].append({"name": "close_pass", "formula": "always (d >= 20)",
                                   "normalization": {"d": 100}})
    assert parse_campaign(config).requirement("close_pass").per_obstacle is None
    assert parse_campaign(config).requirement("safety").per_obstacle is None


def test_example_files_fit_the_simulators_scenario_registry():
    scenarios = pytest.importorskip("vessel_sim.core")

    def registry_validator(case: CaseDefinition) -> None:
        spec = scenarios.SCENARIOS[case.scenario]
        declared = {p.name: p for p in spec.parameters}
        for parameter in case.parameters:
            allowed = declared[parameter.name]
            if parameter.unit != allowed.unit:
                raise ValueError(f"{parameter.name} is in {allowed.unit}, not {parameter.unit}")
            if not allowed.minimum <= parameter.low <= parameter.high <= allowed.maximum:
                raise ValueError(f"{parameter.name} sweeps outside {allowed.allowed()}")
        unknown = set(case.fixed) - set(declared)
        if unknown:
            raise ValueError(f"unknown fixed parameters {sorted(unknown)}")

    for name in ("default.yaml", "paper_case_study.yaml"):
        load_campaign(CAMPAIGNS / name, scenario_validator=registry_validator)


def test_missing_file_is_a_campaign_error(tmp_path):
    with pytest.raises(CampaignError, match="absent.yaml: cannot be read: No such file"):
        load_campaign(tmp_path / "absent.yaml")


def test_a_long_value_or_key_is_cut_in_the_message():
    """A 3000-character value was quoted whole (found by tests/properties)."""
    for mutate, where in ((lambda c: c.update(campaign=["a" * 3000]), "campaign: "),
                          (lambda c: c.update({"k" * 3000: 1}), "'kkkk"),
                          (lambda c: c["gp"].update(sigma="s" * 3000), "gp.sigma: "),
                          (lambda c: c["cases"].append("x" * 3000), "cases[2]: ")):
        config = base()
        mutate(config)
        with pytest.raises(CampaignError) as error:
            parse_campaign(config)
        assert str(error.value).startswith(where) and len(str(error.value)) < 200, \
            str(error.value)[:400]


@pytest.mark.parametrize("make, problem", [
    (lambda tmp: Path("/dev/zero"), "is not a regular file (a device, FIFO or socket), so "
                                    "not a campaign file"),
    (lambda tmp: (os.mkfifo(tmp / "fifo.yaml"), tmp / "fifo.yaml")[1],
     "is not a regular file (a device, FIFO or socket), so not a campaign file"),
    (lambda tmp: tmp, "is a directory, not a campaign file"),
    (lambda tmp: (tmp / "big.yaml").write_text("#" * 1_000_001) and tmp / "big.yaml",
     "is 1,000,001 bytes; a campaign file may have at most 1,000,000"),
    (lambda tmp: (tmp / "bin.yaml").write_bytes(b"campaign: \xff") and tmp / "bin.yaml",
     "is not UTF-8 text (byte 10)"),
    (lambda tmp: (tmp / "empty.yaml").write_text("") == 0 and tmp / "empty.yaml",
     "the campaign must be a mapping, got nothing (the file is empty)"),
    (lambda tmp: (tmp / "list.yaml").write_text("[1]") and tmp / "list.yaml",
     "the campaign must be a mapping, got list [1]"),
    (lambda tmp: (tmp / "digits.yaml").write_text("budget: " + "1" * 5000) and
     tmp / "digits.yaml", ":1: the integer '11111"),
])
def test_a_file_that_is_no_campaign_text_is_refused_naming_it(tmp_path, make, problem):
    """/dev/zero was read until memory ran out and a FIFO blocked (found by issue 29's
    fuzzer); an empty file's refusal did not name it; 5000 digits raised ValueError."""
    path = make(tmp_path)
    with pytest.raises(CampaignError) as error:
        load_campaign(path)
    assert str(error.value).startswith(str(path)), str(error.value)
    assert problem in str(error.value)
