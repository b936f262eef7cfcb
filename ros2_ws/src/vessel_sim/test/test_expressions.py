"""The arithmetic of scenario files: what it computes and everything it refuses."""
import math

import pytest

from vessel_sim.core.expressions import ExpressionError, compile_expression, is_valid_name


@pytest.mark.parametrize("text, values, expected", [
    ("180 + theta", {"theta": 20.0}, 200.0),
    ("speed_factor * 10", {"speed_factor": 1.5}, 15.0),
    ("-theta", {"theta": 3.0}, -3.0),
    ("+theta", {"theta": 3.0}, 3.0),
    ("2 * (a - b) / 4", {"a": 7.0, "b": 3.0}, 2.0),
    ("1 - 2 - 3", {}, -4.0),  # left-associative
    ("8 / 4 / 2", {}, 1.0),
    ("2 + 3 * 4", {}, 14.0),  # precedence
    ("sqrt(16) + abs(-2)", {}, 6.0),
    ("min(3, 1, 2) + max(4, 5)", {}, 6.0),
    ("hypot(3, 4)", {}, 5.0),
    ("atan2d(1, 1)", {}, 45.0),
    ("asind(1) + acosd(1)", {}, 90.0),
    ("1.5e3", {}, 1500.0),
])
def test_expressions_evaluate_in_float_arithmetic(text, values, expected):
    expression = compile_expression(text)
    assert expression.evaluate(values) == pytest.approx(expected, abs=1e-12)
    assert expression.names == frozenset(values)


def test_trigonometry_is_in_degrees_and_literals_are_floats():
    assert compile_expression("sind(30)").evaluate({}) == pytest.approx(0.5, abs=1e-15)
    assert compile_expression("cosd(60) + tand(45)").evaluate({}) == pytest.approx(1.5)
    # Integer literals become floats, so 2 * x is bit for bit 2.0 * x.
    x = 0.1 + 0.2
    assert compile_expression("2 * x * 300").evaluate({"x": x}) == 2.0 * x * 300.0
    assert type(compile_expression("7 / 2").evaluate({})) is float


@pytest.mark.parametrize("text, pieces", [
    ("180 +", ["'180 +' is not a valid expression (invalid syntax)"]),
    ("theta ** 2", ["the power operator ** is not allowed"]),
    ("7 // 2", ["floor division"]),
    ("theta > 3", ["comparisons are not allowed"]),
    ("__import__('os')", ["unknown function '__import__'"]),
    ("os.system", ["attribute access is not allowed"]),
    ("a[0]", ["subscripts are not allowed"]),
    ("'text'", ["'text' is not allowed; only numbers are"]),
    ("True + 1", ["True is not allowed"]),
    ("1j", ["1j is not allowed"]),
    ("lambda: 1", ["lambda is not allowed"]),
    ("sqrt", ["sqrt is a function; call it"]),
    ("sqrt(1, 2)", ["sqrt() takes 1 argument, got 2"]),
    ("max()", ["max() takes 2 or more arguments, got 0"]),
    # One argument once passed the check and then failed with Python's TypeError
    # ("'float' object is not iterable") when the scenario was built.
    ("min(t_cpa)", ["'min(t_cpa)': min() takes 2 or more arguments, got 1"]),
    ("max(x)", ["max() takes 2 or more arguments, got 1"]),
    ("abs()", ["abs() takes 1 argument, got 0"]),
    ("abs(1, 2)", ["abs() takes 1 argument, got 2"]),
    ("hypot(3)", ["hypot() takes 2 arguments, got 1"]),
    ("atan2d(1, 2, 3)", ["atan2d() takes 2 arguments, got 3"]),
    ("min(*x)", ["argument unpacking is not allowed"]),
    ("x @ y", ["the operator @ is not allowed"]),
    ("x << 2", ["the operator << is not allowed"]),
    ("x & y", ["the operator & is not allowed"]),
    ("~x", ["the operator ~ is not allowed"]),
    ("not x", ["not is not allowed"]),
    ("hypot(x=1, y=2)", ["positional arguments only"]),
    ("(1, 2)", ["tuples are not allowed"]),
    ("1" * 400, ["too long"]),
    ("1e999", ["1e999", "is not finite"]),
    ("   ", ["empty expression"]),
])
def test_everything_outside_the_language_is_refused_by_name(text, pieces):
    with pytest.raises(ExpressionError) as error:
        compile_expression(text)
    for piece in pieces:
        assert piece in str(error.value)


@pytest.mark.parametrize("text, values, piece", [
    ("1 / (a - a)", {"a": 2.0}, "'1 / (a - a)' divides by zero with a = 2"),
    ("sqrt(a)", {"a": -1.0}, "cannot be evaluated with a = -1: math domain error"),
    ("a * 1e300 * 1e300", {"a": 1.0}, "is not finite"),
    ("acosd(2)", {}, "math domain error"),
    # An overflow inside the expression once gave a finite, wrong value (0 here, 1 below).
    ("1 / (a * 1e300 * 1e300)", {"a": 1.0},
     "'1 / (a * 1e300 * 1e300)': its part 'a * 1e300 * 1e300' = inf is not finite with a = 1"),
    ("min(1, a * 1e300 * 1e300 - a * 1e300 * 1e300)", {"a": 1.0}, "= inf is not finite"),
])
def test_evaluation_failures_quote_the_expression_and_the_values(text, values, piece):
    with pytest.raises(ExpressionError) as error:
        compile_expression(text).evaluate(values)
    assert piece in str(error.value)


def test_names_must_be_identifiers_that_are_not_keywords_or_functions():
    assert is_valid_name("theta_1")
    assert is_valid_name("a" * 64)
    for bad in ("lambda", "sqrt", "1st", "with-dash", "", "θ", 3, "a" * 65):
        assert not is_valid_name(bad)
    assert math.isfinite(compile_expression("theta_1").evaluate({"theta_1": 1.0}))
