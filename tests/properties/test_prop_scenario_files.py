"""Property: any scenario file loads, or is refused with ScenarioFileError naming a key path.

The documents are the library's own files (``scenarios/``), mutated as
a tree (values of every type and extreme, keys missing, misspelt, unknown,
wrong nesting, lists repeated) and as text (lines repeated, dropped or
re-indented, characters inserted, bytes that are no UTF-8, deep and huge
documents). A document that loads must build at random points of its
declared parameter box and at its corners into a finite initial state, or be
refused there with ScenarioFileError; nothing else may escape.
"""
from __future__ import annotations

import math

from hypothesis import event, given
from hypothesis import strategies as st

from fuzz_util import (SCENARIO_FILES, assert_one_line, dump, fuzz, mutated_text, mutated_tree,
                       names_a_key, source_document)
from vessel_sim.core import ScenarioFileError, load_scenario_file, parse_scenario
from vessel_sim.core.scenario import Scenario
from vessel_sim.core.scenarios import ScenarioSpec
from vessel_sim.core.scenario_file import _TOP_OPTIONAL, _TOP_REQUIRED

SOURCE = "fuzzed.yaml"
TOP_KEYS = set(_TOP_REQUIRED) | set(_TOP_OPTIONAL)
#: The problems of a document as a whole, which no key path can name.
WHOLE_DOCUMENT = ("is not valid YAML", "is not UTF-8 text", "is nested too deeply",
                  "a scenario file may have at most", "the scenario must be a mapping",
                  "alias *", "merge keys", "duplicate key", "cannot be a key",
                  "digits; at most")
FILES = st.sampled_from(SCENARIO_FILES)


def check_refusal(error: ScenarioFileError, text: str, source: str = SOURCE) -> None:
    """The refusal names the file ``source``, a line of ``text`` and a key path (or a
    problem of the whole document)."""
    message = str(error)
    assert_one_line(message)
    assert message.startswith(source), message
    if error.line is not None:
        assert 1 <= error.line <= text.count("\n") + 1, message
    if error.path:
        assert names_a_key(error.path, text, TOP_KEYS), message
    else:
        assert any(piece in error.problem for piece in WHOLE_DOCUMENT), message


def check_built(scenario: Scenario) -> None:
    """Every number of the initial state is finite."""
    for state in (scenario.ownship, *(o.initial for o in scenario.obstacles)):
        for name in ("north", "east", "course", "speed", "yaw_rate", "length", "beam"):
            assert math.isfinite(getattr(state, name)), (state, name)
    assert math.isfinite(scenario.duration) and scenario.duration > 0
    assert all(math.isfinite(v) for v in (*scenario.route.waypoints_north,
                                           *scenario.route.waypoints_east,
                                           scenario.route.cruise_speed))


def load_or_refuse(text: str) -> ScenarioSpec | None:
    """The spec of ``text``, or None after checking its refusal."""
    try:
        spec = parse_scenario(text, SOURCE)
    except ScenarioFileError as error:
        event("refused")
        check_refusal(error, text)
        return None
    event("loaded")
    return spec


@st.composite
def box_points(draw: st.DrawFn, spec: ScenarioSpec) -> list[dict[str, float]]:
    """A few random points of the declared box, and one corner."""
    points = [{p.name: draw(st.floats(p.minimum, p.maximum)) for p in spec.parameters}
              for _ in range(draw(st.integers(1, 3)))]
    points.append({p.name: draw(st.sampled_from([p.minimum, p.maximum]))
                   for p in spec.parameters})
    return points


def build_everywhere(spec: ScenarioSpec, data: st.DataObject) -> None:
    """Build ``spec`` at a few points of its box: a finite scenario, or a refusal
    naming a key or a line."""
    for values in data.draw(box_points(spec)):
        try:
            check_built(spec.make(values))
        except ScenarioFileError as error:
            assert_one_line(str(error))
            assert error.path or error.line is not None, str(error)


@fuzz(examples=150)
@given(st.data())
def test_a_mutated_scenario_tree_loads_or_is_refused_naming_a_key(data):
    path = data.draw(FILES)
    document = data.draw(mutated_tree(source_document(path)))
    spec = load_or_refuse(dump(document))
    if spec is not None:
        build_everywhere(spec, data)


@fuzz(examples=100)
@given(st.data())
def test_a_mutated_scenario_text_loads_or_is_refused_naming_a_line(tmp_path_factory, data):
    path = data.draw(FILES)
    mutant = data.draw(mutated_text(path.read_text(encoding="utf-8")))
    file = tmp_path_factory.mktemp("fuzz") / SOURCE
    if isinstance(mutant, bytes):
        file.write_bytes(mutant)
    else:
        file.write_text(mutant, encoding="utf-8")
    try:
        spec = load_scenario_file(file)
    except ScenarioFileError as error:
        check_refusal(error, mutant if isinstance(mutant, str) else "", str(file))
        return
    build_everywhere(spec, data)


@fuzz(examples=40)
@given(st.data())
def test_every_library_scenario_builds_anywhere_in_its_box(data):
    """The Imazu files build at every point of their box; the files that sweep the
    run's duration (the paper's cases and their coastal twins) sweep it
    independently of the encounter, so part of their box is refused (the
    campaign loader checks a case's corners before it runs)."""
    path = data.draw(FILES)
    spec = load_scenario_file(path)
    if "duration" in {p.name for p in spec.parameters}:
        build_everywhere(spec, data)
        return
    for values in data.draw(box_points(spec)):
        check_built(spec.make(values))
