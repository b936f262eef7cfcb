"""A scenario file's perception: and environment: blocks: presets, overrides, sweeps, and
hostile blocks refused in one line naming the key path (``scenario_blocks.py``)."""
import math

import pytest

from scenario_texts import base_scenario
from vessel_sim.core import (Current, Environment, ScenarioFileError, Variation,
                             load_scenario_file, parse_scenario)
from vessel_sim.core.perception import (AISConfig, NavigationConfig, PERFECT_NAVIGATION,
                                        RadarConfig, TrackerConfig)

BASE = base_scenario("blocks")
COASTAL = "perception: {preset: typical_coastal}\nenvironment: {preset: typical_coastal}\n"


def built(extra: str, **values):
    spec = parse_scenario(BASE + extra, "x.yaml")
    return spec.make(spec.with_defaults(values))


def test_the_typical_coastal_presets_turn_on_every_sensor_and_a_half_metre_current():
    scenario = built(COASTAL)
    perception = scenario.perception
    assert perception.navigation == NavigationConfig()
    assert perception.ais == (AISConfig(mmsi=257_000_001), AISConfig(mmsi=257_000_002))
    assert perception.radar == RadarConfig()
    assert perception.tracker == TrackerConfig(kind="kalman")
    assert scenario.environment == Environment(current=Current(
        0.5, math.radians(90.0), Variation(0.05, math.radians(5.0), 300.0)))
    assert scenario.is_stochastic


def test_a_scenario_without_the_blocks_is_deterministic():
    scenario = built("")
    assert scenario.perception is None and scenario.environment is None
    assert not scenario.is_stochastic


def test_file_values_override_the_preset_key_by_key_and_false_removes_a_sensor():
    scenario = built("perception:\n"
                     "  preset: typical_coastal\n"
                     "  radar: false\n"
                     "  ais: {class: B, latency: 5, targets: {b: false, a: {mmsi: 123456789}}}\n"
                     "  navigation: {gyro: {heading_std: 0.5}}\n"
                     "  tracker: {confirm: {hits: 2, scans: 3}}\n")
    perception = scenario.perception
    assert perception.radar is None
    assert perception.ais == (AISConfig(transponder_class="B", latency=5.0, mmsi=123456789),
                              None)
    assert perception.navigation == NavigationConfig(heading_std=math.radians(0.5))
    assert perception.tracker == TrackerConfig(confirm_hits=2, confirm_scans=3)


def test_without_a_preset_only_the_given_sensors_are_on():
    scenario = built("perception: {radar: {range: 1500}}\n")
    perception = scenario.perception
    assert perception.radar == RadarConfig(range=1500.0)
    assert perception.ais == (None, None)
    assert perception.navigation == PERFECT_NAVIGATION  # no navigation block: exact own state
    assert perception.tracker.kind == "kalman"


def test_a_perfect_tracker_with_exact_navigation_draws_no_random_number():
    scenario = built("perception: {tracker: {type: perfect}}\n")
    assert scenario.perception.tracker.kind == "perfect"
    assert not scenario.is_stochastic
    assert built("perception: {navigation: {}}\n").is_stochastic


def test_a_constant_current_is_deterministic_and_a_varying_one_stochastic():
    assert not built("environment: {current: {speed: 0.3, direction: 45}}\n").is_stochastic
    assert built("environment:\n  current: {speed: 0.3, direction: 45, variation: "
                 "{speed_std: 0.01, direction_std: 0, time_constant: 60}}\n").is_stochastic


def test_wind_takes_one_leeway_for_all_or_one_per_vessel():
    wind = built("environment: {wind: {speed: 10, direction: 270, leeway: 0.03}}\n"
                 ).environment.wind
    assert wind.leeway == (0.03, 0.03, 0.03) and wind.direction == math.radians(270.0)
    wind = built("environment: {wind: {speed: 10, direction: 270, leeway: "
                 "{ownship: 0.01, a: 0.02, b: 0.04}}}\n").environment.wind
    assert wind.leeway == (0.01, 0.02, 0.04)


def test_numbers_in_the_blocks_are_expressions_a_campaign_sweeps():
    text = BASE.replace("parameters:\n", "parameters:\n  p_d: {unit: '-', range: [0, 1], "
                                         "default: 0.9, description: radar P_D}\n"
                                         "  drift: {unit: m/s, range: [0, 2], default: 0.5, "
                                         "description: current}\n", 1)
    text += ("perception: {preset: typical_coastal, radar: {detection_probability: p_d}}\n"
             "environment: {current: {speed: drift, direction: 180 + theta}}\n")
    spec = parse_scenario(text, "x.yaml")
    scenario = spec.make(spec.with_defaults({"p_d": 0.6, "drift": 1.25, "theta": 10.0}))
    assert scenario.perception.radar.detection_probability == 0.6
    assert scenario.environment.current.speed == 1.25
    assert scenario.environment.current.direction == math.radians(190.0)


def edited(extra: str) -> str:
    return BASE + extra


# name -> (file content, a piece of the offending line, fragments of the one-line message)
HOSTILE = {
    "negative noise": (edited("perception: {radar: {range_std: -1}}\n"), "range_std: -1",
                       ["perception.radar.range_std: -1 m is not allowed: it must be in "
                        "[0, 1000] m"]),
    "a detection probability of 1.5": (
        edited("perception:\n  preset: typical_coastal\n  radar:\n"
               "    detection_probability: 1.5\n"), "detection_probability: 1.5",
        ["perception.radar.detection_probability: 1.5 is not allowed: it must be in [0, 1]"]),
    "an unknown sensor": (edited("perception: {sonar: {range: 100}}\n"), "sonar",
                          ["perception.sonar: unknown key; allowed here: preset, navigation, "
                           "ais, radar, tracker"]),
    "an unknown radar key": (edited("perception: {radar: {colour: red}}\n"), "colour",
                             ["perception.radar.colour: unknown key; allowed here: range"]),
    "an unknown preset": (edited("perception: {preset: open_ocean}\n"), "open_ocean",
                          ["perception.preset: 'open_ocean' is not allowed; it must be one of: "
                           "typical_coastal"]),
    "a tracker gate of 0": (edited("perception: {radar: {}, tracker: {gate: 0}}\n"), "gate: 0",
                            ["perception.tracker.gate: 0 is not allowed: it must be in (0, 1)"]),
    "a gate of 1": (edited("perception: {radar: {}, tracker: {gate: 1}}\n"), "gate: 1",
                    ["perception.tracker.gate: 1 is not allowed: it must be in (0, 1)"]),
    "an unknown tracker": (edited("perception: {radar: {}, tracker: {type: jpda}}\n"), "jpda",
                           ["perception.tracker.type: 'jpda' is not allowed; it must be one "
                            "of: kalman, perfect"]),
    "more hits than scans": (edited("perception:\n  radar: {}\n  tracker:\n"
                                    "    confirm: {hits: 5, scans: 4}\n"), "confirm:",
                             ["perception.tracker.confirm: 5 hits of 4 scans can never happen; hits must be <= scans"]),
    "a fractional count": (edited("perception: {radar: {}, tracker: {delete: {misses: 2.5}}}\n"),
                           "misses: 2.5",
                           ["perception.tracker.delete.misses: 2.5 is not allowed: it must be "
                            "a whole number"]),
    "a minimum range beyond the range": (
        edited("perception: {radar: {range: 500, min_range: 800}}\n"), "min_range: 800",
        ["perception.radar: min_range 800 m is not allowed: it must be below the range 500 m"]),
    "a Kalman tracker without a sensor": (
        edited("perception:\n  tracker: {type: kalman}\n"), "perception:",
        ["perception: tracker.type kalman needs a sensor"]),
    "a perfect tracker given sensors": (
        edited("perception:\n  radar: {}\n  tracker: {type: perfect}\n"), "perception:",
        ["perception: tracker.type perfect reports the truth and uses no sensor"]),
    "AIS for an unknown target": (edited("perception: {ais: {targets: {zz: {class: B}}}}\n"),
                                  "zz",
                                  ["perception.ais.targets.zz: unknown key; allowed here: a, b"]),
    "a transponder class C": (edited("perception: {ais: {class: C}}\n"), "class: C",
                              ["perception.ais.class: 'C' is not allowed; it must be one of: "
                               "A, B"]),
    "at_anchor as a number": (edited("perception: {ais: {at_anchor: 1}}\n"), "at_anchor: 1",
                              ["perception.ais.at_anchor: must be true or false, got int 1"]),
    "a dropout of 1": (edited("perception: {ais: {dropout: 1}}\n"), "dropout: 1",
                       ["perception.ais.dropout: 1 is not allowed: it must be in [0, 1)"]),
    "two targets with one MMSI": (
        edited("perception:\n  ais:\n    targets: {a: {mmsi: 5}, b: {mmsi: 5}}\n"),
        "perception:", ["perception: ais MMSIs [5, 5] are not allowed: they must be unique"]),
    "a tracker that is false": (edited("perception: {radar: {}, tracker: false}\n"),
                                "tracker: false", ["perception.tracker: cannot be false"]),
    "a current faster than the own ship": (
        edited("environment:\n  current: {speed: 10, direction: 90}\n"), "current:",
        ["environment.current: a current of up to 10 m/s is not allowed: it must be slower "
         "than the own ship's cruise speed 10 m/s"]),
    "a varying current that may outrun the own ship": (
        edited("environment:\n  current:\n    speed: 9\n    direction: 90\n"
               "    variation: {speed_std: 0.5, direction_std: 0, time_constant: 60}\n"),
        "speed: 9", ["a current of up to 10.5 m/s (speed 9 + 3 x speed_std 0.5)"]),
    "a negative current": (edited("environment: {current: {speed: -0.5, direction: 0}}\n"),
                           "speed: -0.5",
                           ["environment.current.speed: -0.5 m/s is not allowed: it must be "
                            "in [0, 10] m/s"]),
    "a current without a direction": (edited("environment: {current: {speed: 0.5}}\n"),
                                      "current:",
                                      ["environment.current.direction: is required but "
                                       "missing"]),
    "an incomplete variation": (
        edited("environment:\n  current:\n    speed: 0.5\n    direction: 0\n"
               "    variation: {speed_std: 0.1}\n"), "variation:",
        ["environment.current.variation.direction_std: is required but missing"]),
    "a time constant of 0": (
        edited("environment:\n  current:\n    speed: 0.5\n    direction: 0\n"
               "    variation: {speed_std: 0.1, direction_std: 1, time_constant: 0}\n"),
        "variation:", ["environment.current.variation.time_constant: 0 s is not allowed: it "
                       "must be in (0, 86400] s"]),
    "wind without leeway": (edited("environment: {wind: {speed: 5, direction: 0}}\n"), "wind:",
                            ["environment.wind.leeway: is required"]),
    "leeway for some vessels only": (
        edited("environment:\n  wind: {speed: 5, direction: 0, leeway: {ownship: 0.02}}\n"),
        "wind:", ["environment.wind.leeway.a: is required but missing"]),
    "an empty environment": (edited("environment: {current: false}\n"), "environment:",
                             ["environment: needs a current, a wind or both"]),
    "an unknown disturbance": (edited("environment: {waves: {height: 2}}\n"), "waves",
                               ["environment.waves: unknown key; allowed here: preset, "
                                "current, wind"]),
    "a block that is a list": (edited("perception: [radar]\n"), "perception:",
                               ["perception: must be a mapping, got list ['radar']"]),
}


@pytest.mark.parametrize("case", HOSTILE)
def test_a_hostile_block_is_refused_in_one_line_naming_its_key_path(case, tmp_path):
    content, marker, fragments = HOSTILE[case]
    path = tmp_path / "hostile.yaml"
    path.write_text(content, encoding="utf-8")
    with pytest.raises(ScenarioFileError) as error:
        load_scenario_file(path)
    message = str(error.value)
    assert "\n" not in message and len(message) < 600, message
    line = content[:content.index(marker)].count("\n") + 1
    assert message.startswith(f"{path}:{line}: "), message
    for fragment in fragments:
        assert fragment in message, message


def test_a_problem_at_other_parameter_values_names_them():
    text = BASE.replace("parameters:\n", "parameters:\n  drift: {unit: m/s, range: [0, 20], "
                                         "default: 0.5, description: current}\n", 1)
    text += "environment: {current: {speed: drift, direction: 0}}\n"
    spec = parse_scenario(text, "x.yaml")
    with pytest.raises(ScenarioFileError) as error:
        spec.make(spec.with_defaults({"drift": 10.0}))
    line = text.count("\n")
    assert str(error.value) == (f"x.yaml:{line}: environment.current: a current of up to 10 m/s "
                                "is not allowed: it must be slower than the own ship's cruise "
                                "speed 10 m/s")
