"""Property: any campaign file loads, or is refused with CampaignError naming a key path.

The documents are the real campaigns (``campaigns/`` and the test suites'
campaigns with user requirements), mutated as a tree and as text (see
``fuzz_util``), and campaigns whose user requirement carries generated or
mutated STL text (the built-in requirements' formulas with characters
changed, and token soup of the STL language) with any normalisation. Each is
loaded exactly as ``run_campaign.py --campaign`` loads it
(``load_bench_campaign``: the campaign, its scenarios, the requirements
compiled by the monitor's parser, the simulator's timing).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hypothesis import event, example, given
from hypothesis import strategies as st

from fuzz_util import (CAMPAIGN_FILES, NUMBERS, ROOT, TEXT, VALUES, assert_one_line, dump, fuzz,
                       mutated_text, mutated_tree, names_a_key, source_document)
from stl_monitor.core.requirements import (BOOLEAN_SIGNALS, COLREG_TEXT, MISSION_TEXT,
                                           REAL_SIGNALS, SAFETY_TEXT)
from test_manager.orchestration.composition import load_bench_campaign
from test_manager.search.campaign import parse_campaign
from test_manager.search.case import MAX_GRID_POINTS, CampaignError

E2E_FILE = ROOT / "tests" / "data" / "e2e.yaml"  # a built-in and a user requirement
TOP_KEYS = {"campaign", "mode", "seed", "budget", "gp", "requirements", "sim", "cases"}
FILES = st.sampled_from(CAMPAIGN_FILES)


def load_or_refuse(path: Path, text: str | None) -> None:
    """Load the campaign ``text`` (None: the file ``path``), or check its refusal."""
    try:
        load_bench_campaign(path, text=text)
    except CampaignError as error:
        event("refused")
        message = str(error)
        assert_one_line(message)
        if error.path.startswith(str(path)):  # the file as a whole: YAML, encoding, empty
            return
        assert names_a_key(error.path, text or "", TOP_KEYS), message
        return
    event("loaded")


@fuzz(examples=120)
@given(st.data())
def test_a_mutated_campaign_tree_loads_or_is_refused_naming_a_key(data):
    path = data.draw(FILES)
    document = data.draw(mutated_tree(source_document(path)))
    load_or_refuse(path, dump(document))


@fuzz(examples=80)
@given(st.data())
def test_a_mutated_campaign_text_loads_or_is_refused_naming_a_line(tmp_path_factory, data):
    path = data.draw(FILES)
    # A campaign file has no size limit: 100 kB of comment is as hostile as 1 MB, and faster.
    mutant = data.draw(mutated_text(path.read_text(encoding="utf-8"), huge=100_000))
    if isinstance(mutant, bytes):  # read from a file, as run_campaign.py reads it
        path = tmp_path_factory.mktemp("fuzz") / path.name
        path.write_bytes(mutant)
        mutant = None
    load_or_refuse(path, mutant)


STL_WORDS = sorted(REAL_SIGNALS | BOOLEAN_SIGNALS) + [
    "always", "eventually", "G", "F", "X", "next", "until", "U", "release", "R", "not", "!",
    "and", "&", "or", "|", "->", "implies", "true", "false", "in", "abs", "inf", "(", ")", "[",
    "]", ",", "<=", "<", ">=", ">", "=", "+", "-", "*", "0", "1", "2.5", "-3", "1e400", "nan",
    "#", "\n", "é", "\x00", "9" * 400, "d_cpa_", "theta"]


@st.composite
def mutated_formula(draw: st.DrawFn) -> str:
    text = draw(st.sampled_from([SAFETY_TEXT, MISSION_TEXT, COLREG_TEXT, "always (d >= 1000)"]))
    for _ in range(draw(st.integers(1, 3))):
        at = draw(st.integers(0, len(text)))
        cut = draw(st.integers(0, 3))
        text = text[:at] + draw(st.sampled_from(STL_WORDS) | TEXT) + text[at + cut:]
    return text


FORMULAS = st.one_of(mutated_formula(), st.lists(st.sampled_from(STL_WORDS), max_size=60).map(
    " ".join), st.text(max_size=200), st.sampled_from(
    ["always " * 3000 + "d >= 1", "(" * 5000 + "d >= 1" + ")" * 5000,
     "always (" + " and ".join(f"d >= {i}" for i in range(3000)) + ")"]))
NORMALIZATION = st.one_of(
    st.dictionaries(st.sampled_from(sorted(REAL_SIGNALS | BOOLEAN_SIGNALS) + ["x", ""]),
                    NUMBERS | st.sampled_from([100, 0.5]), max_size=4),
    VALUES)


@fuzz(examples=150)
@given(FORMULAS, NORMALIZATION, st.sampled_from([None, True, False, "yes", 1]))
@example("always (d >= 1000)", {"d": 100}, None)  # loads: the case's own requirement
def test_a_user_requirement_loads_or_is_refused_naming_its_key(formula, normalization,
                                                               per_obstacle):
    path = E2E_FILE
    document = source_document(path)
    requirement = {"name": "fuzzed", "formula": formula, "normalization": normalization}
    if per_obstacle is not None:
        requirement["per_obstacle"] = per_obstacle
    document["requirements"].append(requirement)
    load_or_refuse(path, dump(document))


@fuzz(examples=200)
@given(NUMBERS, NUMBERS, NUMBERS, st.sampled_from(["length_scale", "resolution"]), NUMBERS)
def test_any_numbers_of_a_range_make_a_grid_or_are_refused_naming_the_range(
        low, step, high, scale_key, scale):
    """A range or a step count beyond float range raised OverflowError (found here)."""
    grid = {"low": low, "step": step, "high": high, "unit": "deg", scale_key: scale}
    campaign = {"campaign": "t", "budget": 3, "requirements": ["safety"],
                "cases": [{"name": "c", "scenario": "s", "parameters": {"theta": grid}}]}
    try:
        case = parse_campaign(campaign).cases[0]
    except CampaignError as error:
        event("refused")
        assert_one_line(str(error))
        assert error.path.startswith("cases[0].parameters"), str(error)
        return
    event("a grid")
    (axis,) = case.parameters
    assert axis.count == case.n_points >= 1 and (axis.count > 1) == (axis.low != axis.high)
    if axis.count <= MAX_GRID_POINTS:  # a larger grid is searched on candidates, never held
        assert axis.values[-1] == axis.high
        assert [axis.value(i) for i in {0, axis.count // 3, axis.count - 1}] == \
            [axis.values[i] for i in {0, axis.count // 3, axis.count - 1}]
    assert axis.value(axis.count - 1) == axis.high


@fuzz(examples=100)
@given(st.floats(-1e6, 1e6), st.floats(1e-9, 1e3), st.integers(1, 10**6), st.data())
def test_a_grid_value_is_the_grid_array_s_bit_for_bit(low, step, intervals, data):
    """ParameterRange.value(i) replaces values[i], which built the whole grid (24 GB
    for a grid searched on candidates): both must give the same float."""
    high = low + step * intervals
    campaign = {"campaign": "t", "budget": 3, "requirements": ["safety"],
                "cases": [{"name": "c", "scenario": "s", "parameters": {"theta": {
                    "low": low, "step": step, "high": high, "unit": "deg",
                    "length_scale": 1.0}}}]}
    try:
        (axis,) = parse_campaign(campaign).cases[0].parameters
    except CampaignError:  # rounding made high - low no whole number of steps
        return
    if axis.count > MAX_GRID_POINTS:
        return
    index = data.draw(st.integers(0, axis.count - 1))
    assert np.float64(axis.value(index)).tobytes() == axis.values[index].tobytes()


E2E = E2E_FILE.read_text(encoding="utf-8")


# Minimal examples the suite found, each once a defect of test_manager/search.

def test_an_integer_beyond_float_range_is_refused_naming_its_key():
    """It raised OverflowError from check_number."""
    text = E2E.replace("{d: 100}", "{d: 1" + "0" * 400 + "}")
    with pytest.raises(CampaignError) as error:
        load_bench_campaign(E2E_FILE, text=text)
    assert error.value.path == "requirements[1].normalization.d", str(error.value)
    assert error.value.problem.startswith("must be a finite number, got int 1000"), \
        str(error.value)
    assert_one_line(str(error.value))


def test_an_empty_key_is_named_in_the_refusal():
    """The message had no key path at all (": unknown key; ...")."""
    with pytest.raises(CampaignError) as error:
        load_bench_campaign(E2E_FILE, text=E2E + "'': 1\n")
    assert error.value.path == "''", str(error.value)
    assert str(error.value).startswith("'': unknown key; allowed here: campaign, ")


def test_a_long_value_is_cut_in_the_refusal():
    """The 3000-character list was quoted whole."""
    text = E2E.replace("campaign: e2e", "campaign: [" + "a" * 3000 + "]")
    with pytest.raises(CampaignError) as error:
        load_bench_campaign(E2E_FILE, text=text)
    assert error.value.path == "campaign", str(error.value)
    assert len(str(error.value)) < 200, str(error.value)
