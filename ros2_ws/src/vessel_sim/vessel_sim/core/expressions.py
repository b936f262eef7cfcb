"""The arithmetic of scenario files: numbers, names, + - * /, parentheses, a few functions.

    expression = compile_expression("180 + theta")
    expression.names                      # frozenset({'theta'})
    expression.evaluate({"theta": 20.0})  # 200.0

The text is parsed by Python's own parser (``ast.parse`` in eval mode) and
the tree is then checked against a whitelist; nothing is ever passed to
``eval``. Allowed: int and float literals, names, binary ``+ - * /``, unary
``-`` and ``+``, parentheses, and calls of the functions in ``FUNCTIONS``
with positional arguments. Everything else (``**``, comparisons,
attributes, subscripts, strings, keywords, lambdas, ...) is refused by name.
Angles in scenario files are degrees, so the trigonometric functions take
and return degrees (``sind``, ``atan2d``, MATLAB-style names, so nobody
mistakes them for radian ``sin``).

Evaluation is in float arithmetic. Division by zero, a math domain error
and a non-finite value, of the whole or of any part (an overflow inside
``min``), raise ExpressionError, whose message quotes the expression; the
caller adds where it is.
"""
from __future__ import annotations

import ast
import keyword
import math
from dataclasses import dataclass
from typing import Callable, Mapping

#: Longest expression text accepted [characters]; long enough for any real
#: geometry, short enough that Python's parser never nests deeply.
MAX_EXPRESSION_LENGTH = 300


class ExpressionError(ValueError):
    """An expression is malformed, or evaluating it failed (division by zero, ...)."""


def _degrees_result(function: Callable[..., float]) -> Callable[..., float]:
    return lambda *args: math.degrees(function(*args))


#: name -> (function, fewest arguments, most arguments; None = no limit).
#: min and max take two or more: Python's min(x) of one number wants an iterable.
FUNCTIONS: Mapping[str, tuple[Callable[..., float], int, int | None]] = {
    "abs": (abs, 1, 1),
    "min": (min, 2, None),
    "max": (max, 2, None),
    "sqrt": (math.sqrt, 1, 1),
    "hypot": (math.hypot, 2, 2),
    "sind": (lambda x: math.sin(math.radians(x)), 1, 1),
    "cosd": (lambda x: math.cos(math.radians(x)), 1, 1),
    "tand": (lambda x: math.tan(math.radians(x)), 1, 1),
    "asind": (_degrees_result(math.asin), 1, 1),
    "acosd": (_degrees_result(math.acos), 1, 1),
    "atan2d": (_degrees_result(math.atan2), 2, 2),
}

_OPERATORS: Mapping[type, Callable[[float, float], float]] = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
}

_REFUSED = {
    ast.Pow: "the power operator ** is", ast.FloorDiv: "floor division // is",
    ast.Mod: "modulo % is", ast.Compare: "comparisons are", ast.BoolOp: "and/or are",
    ast.IfExp: "if/else is", ast.Attribute: "attribute access is", ast.Subscript: "subscripts are",
    ast.Lambda: "lambda is", ast.List: "lists are", ast.Tuple: "tuples are",
    ast.Dict: "mappings are", ast.Set: "sets are", ast.JoinedStr: "strings are",
    ast.Starred: "argument unpacking is", ast.MatMult: "the operator @ is",
    ast.LShift: "the operator << is", ast.RShift: "the operator >> is",
    ast.BitAnd: "the operator & is", ast.BitOr: "the operator | is",
    ast.BitXor: "the operator ^ is", ast.Invert: "the operator ~ is", ast.Not: "not is",
}

ALLOWED_SYNTAX = "numbers, names, + - * /, unary -, parentheses and the functions " \
                 + ", ".join(FUNCTIONS)


#: Longest name of a parameter or derived value [characters]: a message lists them all.
MAX_NAME_LENGTH = 64


def is_valid_name(name: object) -> bool:
    """True for a name an expression can refer to: an ASCII identifier of at most
    ``MAX_NAME_LENGTH`` characters that is not a Python keyword and not one of
    ``FUNCTIONS``."""
    return (isinstance(name, str) and name.isidentifier() and name.isascii()
            and len(name) <= MAX_NAME_LENGTH and not keyword.iskeyword(name)
            and name not in FUNCTIONS)


@dataclass(frozen=True, eq=False)
class Expression:
    """A checked expression. text: as written. names: the names it reads."""

    text: str
    names: frozenset[str]
    _tree: ast.expr

    def evaluate(self, values: Mapping[str, float]) -> float:
        """The value [float] with ``values`` for the names; every name in
        ``names`` must be given. Raises ExpressionError."""
        try:
            return _evaluate(self._tree, values)
        except ZeroDivisionError:
            raise ExpressionError(f"{self.text!r} divides by zero{_with(self.names, values)}") from None
        except (ValueError, OverflowError) as error:
            raise ExpressionError(
                f"{self.text!r} cannot be evaluated{_with(self.names, values)}: {error}") from None
        except _NotFinite as overflow:
            part = ast.get_source_segment(self.text.strip(), overflow.node)
            where = "" if overflow.node is self._tree or part is None else f": its part {part!r}"
            raise ExpressionError(f"{self.text!r}{where} = {overflow.value} is not finite"
                                  f"{_with(self.names, values)}") from None


def _with(names: frozenset[str], values: Mapping[str, float]) -> str:
    if not names:
        return ""
    return " with " + ", ".join(f"{name} = {values[name]:g}" for name in sorted(names))


def constant(value: float) -> Expression:
    """An expression that is just the number ``value``."""
    return Expression(repr(float(value)), frozenset(), ast.Constant(float(value)))


def compile_expression(text: str) -> Expression:
    """Parse and check ``text``; raise ExpressionError naming what is wrong."""
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise ExpressionError(f"expression of {len(text)} characters is too long; "
                              f"at most {MAX_EXPRESSION_LENGTH} are allowed")
    if not text.strip():
        raise ExpressionError("is an empty expression; write a number or an expression")
    try:
        tree = ast.parse(text.strip(), mode="eval").body
    except SyntaxError as error:
        column = f" at column {error.offset}" if error.offset else ""
        raise ExpressionError(f"{text!r} is not a valid expression ({error.msg}{column}); "
                              f"allowed: {ALLOWED_SYNTAX}") from None
    except (RecursionError, MemoryError, ValueError):
        raise ExpressionError(f"{text[:40]!r}... is not a valid expression") from None
    names: set[str] = set()
    _check(tree, text, names)
    return Expression(text, frozenset(names), tree)


def _check(node: ast.AST, text: str, names: set[str]) -> None:
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ExpressionError(f"{text!r}: {node.value!r} is not allowed; only numbers are")
        try:
            value = float(node.value)
        except OverflowError:
            raise ExpressionError(f"{text!r}: a number is too large") from None
        if not math.isfinite(value):
            raise ExpressionError(f"{text!r}: {node.value!r} is not finite")
        node.value = value  # every literal is a float, so 2 * x is exactly 2.0 * x
    elif isinstance(node, ast.Name):
        if node.id in FUNCTIONS:
            raise ExpressionError(f"{text!r}: {node.id} is a function; call it, e.g. {node.id}(x)")
        names.add(node.id)
    elif isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
        _check(node.left, text, names)
        _check(node.right, text, names)
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        _check(node.operand, text, names)
    elif isinstance(node, ast.Call):
        _check_call(node, text, names)
    else:
        kind = type(node.op) if isinstance(node, (ast.BinOp, ast.UnaryOp)) else type(node)
        what = _REFUSED.get(kind, f"{type(node).__name__} is")
        raise ExpressionError(f"{text!r}: {what} not allowed; allowed: {ALLOWED_SYNTAX}")


def _check_call(node: ast.Call, text: str, names: set[str]) -> None:
    if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
        called = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
        raise ExpressionError(f"{text!r}: unknown function {called!r}; allowed: "
                              f"{', '.join(FUNCTIONS)}")
    if node.keywords:
        raise ExpressionError(f"{text!r}: {node.func.id}() takes positional arguments only")
    for argument in node.args:
        _check(argument, text, names)
    _, fewest, most = FUNCTIONS[node.func.id]
    count = len(node.args)
    if count < fewest or (most is not None and count > most):
        wanted = f"{fewest} or more arguments" if most is None else \
            f"{fewest} argument{'s' if fewest > 1 else ''}"
        raise ExpressionError(f"{text!r}: {node.func.id}() takes {wanted}, got {count}")


class _NotFinite(Exception):
    """Internal: the value of ``node`` overflowed to inf or became NaN."""

    def __init__(self, node: ast.expr, value: float) -> None:
        super().__init__()
        self.node = node
        self.value = value


def _evaluate(node: ast.expr, values: Mapping[str, float]) -> float:
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.Name):
        return values[node.id]
    if isinstance(node, ast.BinOp):
        result = _OPERATORS[type(node.op)](_evaluate(node.left, values),
                                           _evaluate(node.right, values))
    elif isinstance(node, ast.UnaryOp):
        operand = _evaluate(node.operand, values)
        result = -operand if isinstance(node.op, ast.USub) else operand
    else:
        function, _, _ = FUNCTIONS[node.func.id]  # type: ignore[attr-defined]
        result = float(function(*(_evaluate(argument, values) for argument in node.args)))
    # Checked at every step: an overflow hidden inside min(), max() or a division
    # (1 / (x * 1e300 * 1e300) = 0) would otherwise give a finite, wrong value.
    if not math.isfinite(result):
        raise _NotFinite(node, result)
    return result
