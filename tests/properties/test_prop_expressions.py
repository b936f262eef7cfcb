"""Property: the expression language of scenario files computes what it documents, or says no.

Expressions are generated from the documented grammar (numbers of every
size, names, ``+ - * /``, unary signs, every function with every number of
arguments) and from outside it (the refused operators and constructs, any
text). An independent reference evaluates the grammar's trees by the
documented rules (float arithmetic, degrees, every part finite); the
compiled expression must agree with it exactly, and refuse with
ExpressionError where the reference finds no value. In a scenario file the
same expressions, as derived values and numeric fields, load or are
refused with ScenarioFileError naming the key, and build or are refused.
"""
from __future__ import annotations

import math

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from fuzz_util import ROOT, assert_one_line, dump, fuzz, source_document
from test_prop_scenario_files import build_everywhere, load_or_refuse
from vessel_sim.core.expressions import MAX_EXPRESSION_LENGTH, ExpressionError, compile_expression

NAMES = ("a", "b")
#: name -> (the documented function, fewest, most arguments)
DOCUMENTED = {
    "abs": (abs, 1, 1), "min": (min, 2, None), "max": (max, 2, None),
    "sqrt": (math.sqrt, 1, 1), "hypot": (math.hypot, 2, 2),
    "sind": (lambda x: math.sin(math.radians(x)), 1, 1),
    "cosd": (lambda x: math.cos(math.radians(x)), 1, 1),
    "tand": (lambda x: math.tan(math.radians(x)), 1, 1),
    "asind": (lambda x: math.degrees(math.asin(x)), 1, 1),
    "acosd": (lambda x: math.degrees(math.acos(x)), 1, 1),
    "atan2d": (lambda y, x: math.degrees(math.atan2(y, x)), 2, 2),
}
REFUSED_OPERATORS = ("**", "//", "%", "@", "<<", ">>", "&", "|", "^", "<", "==", "and", "or")
LITERALS = st.sampled_from(["0", "1", "2", "7", "0.5", "1.5e3", "1e308", "1e-308", "5e-324",
                            "1e300", "123456789012345678901234567890", "3.14159", "1_000",
                            "1e999", "0.0"])


class Refused(Exception):
    """The reference finds no value: ``stage`` is where the bench must refuse."""

    def __init__(self, stage: str) -> None:
        super().__init__(stage)
        self.stage = stage


def _trees(children):
    return st.one_of(
        st.tuples(st.sampled_from(["-", "+"]), children),
        st.tuples(st.sampled_from(["+", "-", "*", "/", *REFUSED_OPERATORS]),
                  children, children),
        st.tuples(st.just("call"), st.sampled_from(sorted(DOCUMENTED) + ["pow", "exp"]),
                  st.lists(children, max_size=3)))


TREES = st.recursive(st.one_of(LITERALS.map(lambda t: ("number", t)),
                               st.sampled_from(NAMES).map(lambda n: ("name", n))),
                     _trees, max_leaves=10)


def render(tree) -> str:
    """The text of ``tree``, every operation in parentheses."""
    kind = tree[0]
    if kind in ("number", "name"):
        return tree[1]
    if kind == "call":
        return f"{tree[1]}({', '.join(render(child) for child in tree[2])})"
    if len(tree) == 2:
        return f"({kind}{render(tree[1])})"
    return f"({render(tree[1])} {kind} {render(tree[2])})"


def _finite(value: float) -> float:
    if not math.isfinite(value):
        raise Refused("evaluate")
    return value


_ARITHMETIC = {"+": lambda x, y: x + y, "-": lambda x, y: x - y, "*": lambda x, y: x * y,
               "/": lambda x, y: x / y}


def _check_compiles(tree) -> None:
    """Raise Refused('compile') for anything the checker must refuse, anywhere in the tree."""
    kind = tree[0]
    if kind in ("number", "name"):
        if kind == "number" and not math.isfinite(float(tree[1])):
            raise Refused("compile")
        return
    if kind in REFUSED_OPERATORS:
        raise Refused("compile")
    children = tree[2] if kind == "call" else tree[1:]
    if kind == "call":
        if tree[1] not in DOCUMENTED:
            raise Refused("compile")
        _, fewest, most = DOCUMENTED[tree[1]]
        if len(children) < fewest or (most is not None and len(children) > most):
            raise Refused("compile")
    for child in children:
        _check_compiles(child)


def reference(tree, values: dict[str, float]) -> float:
    """The documented value of a tree that compiles; raises Refused('evaluate')."""
    kind = tree[0]
    if kind == "number":
        return float(tree[1])
    if kind == "name":
        return values[tree[1]]
    if kind == "call":
        function = DOCUMENTED[tree[1]][0]
        arguments = [reference(child, values) for child in tree[2]]
        try:
            return _finite(float(function(*arguments)))
        except (ValueError, OverflowError):
            raise Refused("evaluate") from None
    if len(tree) == 2:
        operand = reference(tree[1], values)
        return -operand if kind == "-" else operand
    left, right = reference(tree[1], values), reference(tree[2], values)
    if kind == "/" and right == 0.0:
        raise Refused("evaluate")
    return _finite(_ARITHMETIC[kind](left, right))


def expected(tree, text: str, values: dict[str, float]) -> float | Refused:
    """The value, or Refused: the whole text is checked before anything is evaluated."""
    try:
        if len(text) > MAX_EXPRESSION_LENGTH:
            raise Refused("compile")
        _check_compiles(tree)
        return reference(tree, values)
    except Refused as refused:
        return refused


VALUES = st.floats(-1e6, 1e6) | st.sampled_from([0.0, -0.0, 1e300, -1e300, 5e-324, 1.0, -1.0])


@fuzz(examples=300)
@given(TREES, VALUES, VALUES)
@example(("call", "min", [("name", "a")]), 1.0, 2.0)  # once a TypeError at build time
@example(("call", "max", [("name", "a")]), 1.0, 2.0)
@example(("/", ("number", "1"), ("*", ("name", "a"), ("*", ("number", "1e300"),
                                                      ("number", "1e300")))), 1.0, 0.0)
def test_an_expression_computes_its_documented_value_or_is_refused(tree, a, b):
    text = render(tree)
    values = {"a": a, "b": b}
    want = expected(tree, text, values)
    if isinstance(want, Refused) and want.stage == "compile":
        with pytest.raises(ExpressionError) as refused:
            compile_expression(text)
        assert_one_line(str(refused.value))
        return
    compiled = compile_expression(text)
    assert compiled.names <= set(NAMES)
    used = {name: values[name] for name in compiled.names}
    if isinstance(want, Refused):
        with pytest.raises(ExpressionError) as refused:
            compiled.evaluate(used)
        assert_one_line(str(refused.value))
    else:
        assert compiled.evaluate(used) == want


@fuzz(examples=300)
@given(st.text(max_size=MAX_EXPRESSION_LENGTH + 20) | st.lists(st.sampled_from(
    ["a", "1", "1e308", "(", ")", ",", "+", "-", "*", "/", "**", "min", "max", "abs", "sqrt",
     "hypot", "sind", "atan2d", " ", ".", "[", "]", "'", "lambda", ":", "=", "\n", "#"]),
    max_size=60).map("".join), VALUES)
def test_any_text_compiles_and_evaluates_or_is_refused(text, value):
    try:
        compiled = compile_expression(text)
    except ExpressionError as refused:
        assert_one_line(str(refused))
        return
    try:
        result = compiled.evaluate({name: value for name in compiled.names})
    except ExpressionError as refused:
        assert_one_line(str(refused))
        return
    assert isinstance(result, float) and math.isfinite(result)


IMAZU = ROOT / "scenarios" / "imazu" / "imazu_01.yaml"
FIELDS = (("targets", 0, "initial", "time"), ("targets", 0, "initial", "speed"),
          ("targets", 0, "initial", "cpa"), ("targets", 0, "initial", "course"),
          ("duration",), ("ownship", "speed"), ("min_start_range",))
SCENARIO_TREES = st.recursive(
    st.one_of(LITERALS.map(lambda t: ("number", t)),
              st.sampled_from(["t_cpa", "cpa_1", "speed_factor_1", "z"]).map(
                  lambda n: ("name", n))), _trees, max_leaves=6)


@fuzz(examples=150)
@given(st.data())
def test_expressions_in_a_scenario_file_load_build_or_are_refused_naming_the_key(data):
    document = source_document(IMAZU)
    document["derived"] = {"z": render(data.draw(SCENARIO_TREES))}
    field = data.draw(st.sampled_from(FIELDS))
    parent = document
    for step in field[:-1]:
        parent = parent[step]
    parent[field[-1]] = data.draw(st.sampled_from(["z", render(data.draw(SCENARIO_TREES))]))
    spec = load_or_refuse(dump(document))
    if spec is not None:
        build_everywhere(spec, data)
